#include "sabat/geo/gshhg.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "sabat/core/error.hpp"
#include "sabat/io/hdf5.hpp"

namespace sabat::geo {

namespace {

constexpr double kMaxDelta = 65535.0;  // relative coordinates span [0, 65535] across a bin

std::uint16_t as_u16(double v) {
  // The relative coordinates are stored as signed 16-bit integers holding
  // unsigned values: -1 is 65535.
  long long i = std::llround(v);
  if (i < 0) i += 65536;
  return static_cast<std::uint16_t>(i);
}

int clean_level(int level) {
  // Antarctica's ice front (5) is the coast; grounding lines (6) are skipped by the caller.
  return level == 5 ? 1 : level;
}

// Orientation of c relative to the directed line a -> b (twice the signed area).
double orient(double ax, double ay, double bx, double by, double cx, double cy) {
  return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
}

}  // namespace

namespace {

//! A stored index or count: a whole number in [0, limit]. InputError otherwise.
std::uint32_t whole(double v, double limit, const std::string& file, const char* what,
                    std::size_t i) {
  if (!(v >= 0.0 && v <= limit) || v != std::floor(v))
    throw InputError(
        fmt::format("{}: {}[{}] = {} is not a whole number in [0, {}]", file, what, i, v, limit));
  return static_cast<std::uint32_t>(v);
}

}  // namespace

Shoreline::Shoreline(std::filesystem::path file) : file_(std::move(file)) {
  const std::string name = file_.filename().string();
  if (name.size() > 4 && name.rfind("binned_GSHHS_", 0) == 0) resolution_ = name.substr(13, 1);
  try {
    io::H5InputFile f(file_);
    auto one = [&](const char* var) {
      const std::vector<double> v = f.doubles(var);
      if (v.empty()) throw InputError(fmt::format("{}: {} is empty", file_.string(), var));
      return v.front();
    };
    BinnedShorelineArrays a;
    a.bin_size_minutes = one("Bin_size_in_minutes");
    a.n_bins_lon = one("N_bins_in_360_longitude_range");
    a.n_bins_lat = one("N_bins_in_180_degree_latitude_range");
    a.node_levels = f.doubles("Embedded_node_levels_in_a_bin");
    a.first_segment = f.doubles("Id_of_first_segment_in_a_bin");
    a.n_segments = f.doubles("N_segments_in_a_bin");
    a.segment_info = f.doubles("Embedded_npts_levels_exit_entry_for_a_segment");
    a.segment_start = f.doubles("Id_of_first_point_in_a_segment");
    a.dx = f.doubles("Relative_longitude_from_SW_corner_of_bin");
    a.dy = f.doubles("Relative_latitude_from_SW_corner_of_bin");
    build(a);
    for (const char* at : {"title", "source", "version"})
      if (f.has_attribute("/", at)) {
        if (!description_.empty()) description_ += "; ";
        description_ += at + std::string(": ") + f.string_attribute("/", at);
      }
  } catch (const InputError& e) {
    const std::string what = e.what();
    if (what.find(file_.string()) != std::string::npos) throw;
    throw InputError(fmt::format("{}: not a readable binned GSHHS file: {}", file_.string(), what));
  }
}

Shoreline::Shoreline(const BinnedShorelineArrays& a, std::filesystem::path file)
    : file_(std::move(file)) {
  build(a);
}

void Shoreline::build(const BinnedShorelineArrays& a) {
  const std::string file = file_.string();
  // The finest GSHHG bins are 1 minute: 21600 x 10800 bins at most.
  constexpr double kMaxBinsLon = 21600.0, kMaxBinsLat = 10800.0;
  bin_deg_ = a.bin_size_minutes / 60.0;
  if (!(bin_deg_ > 0.0) || !(a.n_bins_lon >= 1.0 && a.n_bins_lon <= kMaxBinsLon) ||
      !(a.n_bins_lat >= 1.0 && a.n_bins_lat <= kMaxBinsLat) ||
      a.n_bins_lon != std::floor(a.n_bins_lon) || a.n_bins_lat != std::floor(a.n_bins_lat) ||
      std::abs(a.n_bins_lon * bin_deg_ - 360.0) > 1e-6 ||
      std::abs(a.n_bins_lat * bin_deg_ - 180.0) > 1e-6)
    throw InputError(fmt::format("{}: inconsistent bin layout ({} minutes, {} x {} bins)", file,
                                 a.bin_size_minutes, a.n_bins_lon, a.n_bins_lat));
  nx_ = static_cast<std::int64_t>(a.n_bins_lon);
  ny_ = static_cast<std::int64_t>(a.n_bins_lat);
  const auto n_bins = static_cast<std::size_t>(nx_ * ny_);
  if (a.node_levels.size() != n_bins || a.first_segment.size() != n_bins ||
      a.n_segments.size() != n_bins)
    throw InputError(fmt::format("{}: bin arrays do not hold {} bins", file, n_bins));
  if (a.segment_info.size() != a.segment_start.size())
    throw InputError(fmt::format("{}: segment arrays differ in length", file));
  if (a.dx.size() != a.dy.size())
    throw InputError(fmt::format("{}: point arrays differ in length", file));
  constexpr double kU32 = 4294967295.0;
  node_levels_.resize(n_bins);
  first_segment_.resize(n_bins);
  n_segments_.resize(n_bins);
  for (std::size_t b = 0; b < n_bins; ++b) {
    // Node levels: 12 bits, stored as a signed 16-bit value.
    node_levels_[b] = as_u16(static_cast<double>(
        whole(a.node_levels[b] < 0.0 ? a.node_levels[b] + 65536.0 : a.node_levels[b], 65535.0, file,
              "Embedded_node_levels_in_a_bin", b)));
    first_segment_[b] = whole(a.first_segment[b], kU32, file, "Id_of_first_segment_in_a_bin", b);
    n_segments_[b] = whole(a.n_segments[b], kU32, file, "N_segments_in_a_bin", b);
  }
  segments_.resize(a.segment_info.size());
  for (std::size_t s = 0; s < a.segment_info.size(); ++s) {
    const std::uint32_t v =
        whole(a.segment_info[s], kU32, file, "Embedded_npts_levels_exit_entry_for_a_segment", s);
    Segment& g = segments_[s];
    g.n = v >> 9;
    g.level = static_cast<int>((v >> 6) & 7u);
    // GSHHG shoreline levels are 1 (coast) to 6 (grounding line); 0 and 7
    // bound nothing and would walk a point to level -1 or 7.
    if (g.level < 1 || g.level > 6)
      throw InputError(
          fmt::format("{}: segment {} has level {} (expected 1 to 6)", file, s, g.level));
    g.closed = ((v >> 3) & 7u) == 4u;
    g.first_point = whole(a.segment_start[s], kU32, file, "Id_of_first_point_in_a_segment", s);
    if (static_cast<std::size_t>(g.first_point) + g.n > a.dx.size())
      throw InputError(fmt::format("{}: segment {} points past the end", file, s));
  }
  for (std::size_t b = 0; b < n_bins; ++b)
    if (static_cast<std::size_t>(first_segment_[b]) + n_segments_[b] > segments_.size())
      throw InputError(fmt::format("{}: bin {} lists segments past the end", file, b));
  x_.resize(a.dx.size());
  y_.resize(a.dy.size());
  for (std::size_t i = 0; i < a.dx.size(); ++i) {
    // Relative coordinates: signed 16-bit values holding [0, 65535].
    if (!(a.dx[i] >= -32768.0 && a.dx[i] <= 65535.0) ||
        !(a.dy[i] >= -32768.0 && a.dy[i] <= 65535.0))
      throw InputError(
          fmt::format("{}: point {} = ({}, {}) is outside the bin", file, i, a.dx[i], a.dy[i]));
    x_[i] = as_u16(a.dx[i]);
    y_[i] = as_u16(a.dy[i]);
  }
}

int Shoreline::level_from_corner(std::size_t bin, int corner, double px, double py) const {
  const int shift = 9 - 3 * corner;  // SW, SE, NE, NW
  int level = clean_level((node_levels_[bin] >> shift) & 7);
  if (level == 6) level = 1;
  const double cx = (corner == 1 || corner == 2) ? kMaxDelta : 0.0;
  const double cy = (corner >= 2) ? kMaxDelta : 0.0;
  std::vector<std::pair<double, int>> crossings;
  const std::uint32_t s0 = first_segment_[bin];
  for (std::uint32_t s = s0; s < s0 + n_segments_[bin]; ++s) {
    const Segment& g = segments_[s];
    if (g.level == 6 || g.n < 2) continue;
    const int sl = clean_level(g.level);
    const std::uint32_t n_edges = g.closed ? g.n : g.n - 1;
    for (std::uint32_t k = 0; k < n_edges; ++k) {
      const std::uint32_t i = g.first_point + k;
      const std::uint32_t j = g.first_point + (k + 1) % g.n;
      const double ax = x_[i], ay = y_[i], bx = x_[j], by = y_[j];
      // Vertices on the walk's line count as being on its left.
      const bool a_left = orient(cx, cy, px, py, ax, ay) >= 0.0;
      const bool b_left = orient(cx, cy, px, py, bx, by) >= 0.0;
      if (a_left == b_left) continue;
      const double oc = orient(ax, ay, bx, by, cx, cy);
      const double op = orient(ax, ay, bx, by, px, py);
      if ((oc > 0.0) == (op > 0.0) || oc == 0.0) continue;
      crossings.emplace_back(oc / (oc - op), sl);
    }
  }
  std::sort(crossings.begin(), crossings.end());
  for (const auto& [t, s] : crossings) level = level >= s ? s - 1 : s;
  return level;
}

int Shoreline::level(double lat_deg, double lon_deg) const {
  double lon = std::fmod(lon_deg, 360.0);
  if (lon < 0.0) lon += 360.0;
  const double lat = std::clamp(lat_deg, -90.0, 90.0);
  const auto col =
      std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(lon / bin_deg_)), 0, nx_ - 1);
  const auto row = std::clamp<std::int64_t>(
      static_cast<std::int64_t>(std::floor((90.0 - lat) / bin_deg_)), 0, ny_ - 1);
  const auto bin = static_cast<std::size_t>(row * nx_ + col);
  const double lon_sw = static_cast<double>(col) * bin_deg_;
  const double lat_sw = 90.0 - static_cast<double>(row + 1) * bin_deg_;
  const double px = std::clamp((lon - lon_sw) / bin_deg_, 0.0, 1.0) * kMaxDelta;
  const double py = std::clamp((lat - lat_sw) / bin_deg_, 0.0, 1.0) * kMaxDelta;
  if (n_segments_[bin] == 0) {
    const int l = clean_level((node_levels_[bin] >> 9) & 7);
    return l == 6 ? 1 : l;
  }
  std::array<int, 4> votes{};
  std::array<int, 8> count{};
  for (int c = 0; c < 4; ++c) {
    votes[static_cast<std::size_t>(c)] = level_from_corner(bin, c, px, py);
    ++count[static_cast<std::size_t>(std::clamp(votes[static_cast<std::size_t>(c)], 0, 7))];
  }
  int best = votes[0];
  for (int c = 1; c < 4; ++c) {
    const int v = votes[static_cast<std::size_t>(c)];
    if (count[static_cast<std::size_t>(std::clamp(v, 0, 7))] >
        count[static_cast<std::size_t>(std::clamp(best, 0, 7))])
      best = v;
  }
  return best;
}

std::vector<Shoreline::Piece> Shoreline::pieces(double lat_min, double lat_max, double lon_min,
                                                double lon_max, std::size_t max_points,
                                                bool* truncated) const {
  std::vector<Piece> out;
  if (truncated) *truncated = false;
  std::size_t total = 0;
  const double scale = bin_deg_ / kMaxDelta;
  for (std::int64_t row = 0; row < ny_; ++row) {
    const double lat_sw = 90.0 - static_cast<double>(row + 1) * bin_deg_;
    if (lat_sw >= lat_max || lat_sw + bin_deg_ <= lat_min) continue;
    for (std::int64_t col = 0; col < nx_; ++col) {
      double lon_sw = static_cast<double>(col) * bin_deg_;
      if (lon_sw >= 180.0) lon_sw -= 360.0;  // bins are aligned with 180 deg
      if (lon_sw >= lon_max || lon_sw + bin_deg_ <= lon_min) continue;
      const auto bin = static_cast<std::size_t>(row * nx_ + col);
      for (std::uint32_t k = 0; k < n_segments_[bin]; ++k) {
        const Segment& sg = segments_[first_segment_[bin] + k];
        if (total + sg.n > max_points) {
          if (truncated) *truncated = true;
          return out;
        }
        Piece p;
        p.level = sg.level;
        p.closed = sg.closed;
        p.lon_lat.reserve(sg.n);
        for (std::uint32_t q = 0; q < sg.n; ++q) {
          const std::size_t pt = sg.first_point + q;
          p.lon_lat.push_back({lon_sw + static_cast<double>(x_[pt]) * scale,
                               lat_sw + static_cast<double>(y_[pt]) * scale});
        }
        total += sg.n;
        out.push_back(std::move(p));
      }
    }
  }
  return out;
}

}  // namespace sabat::geo
