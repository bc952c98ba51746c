#include "sabat/ensemble/run_buffer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>

#include "sabat/core/error.hpp"
#include "sabat/ensemble/schema.hpp"

namespace sabat::ensemble {

namespace {

constexpr std::uint64_t kMagic = 0x6e75722d74616273ULL;  // "sbat-run", little-endian
constexpr std::uint32_t kLayout =
    5;  // 2: doubles in member field table order; 3: weather member and cycle; 4: rejected flag;
        // 5: launch below terrain, time outside the grid

using flight::FlightSummary;

// The doubles of the summary and of the record are packed in the order of
// the member field table (schema.hpp). A field added to FlightSummary or
// MemberRecord must be added to the table or packed here: the size checks
// below fail until it is.
constexpr std::size_t kNumSummaryDoubles = summary_field_count();

static_assert(sizeof(FlightSummary) ==
                  8 + sizeof(std::string) + kNumSummaryDoubles * 8 + 2 * sizeof(long),
              "FlightSummary changed: add its new fields to kMemberFields (schema.hpp)");
static_assert(sizeof(MemberRecord) == 2 * 8 + (kNumMemberFields - kNumSummaryDoubles) * 8 +
                                          sizeof(FlightSummary) + 8 + sizeof(std::vector<double>),
              "MemberRecord changed: add its new fields to kMemberFields or pack them here");

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* b = reinterpret_cast<const std::byte*>(&v);
    out_.insert(out_.end(), b, b + sizeof(T));
  }
  template <class T>
  void put_array(const std::vector<T>& v) {
    const auto* b = reinterpret_cast<const std::byte*>(v.data());
    out_.insert(out_.end(), b, b + v.size() * sizeof(T));
  }
  void put_string(const std::string& s) {
    put(static_cast<std::uint64_t>(s.size()));
    const auto* b = reinterpret_cast<const std::byte*>(s.data());
    out_.insert(out_.end(), b, b + s.size());
  }
  void put_raw(const float* v, std::size_t n) {
    const auto* b = reinterpret_cast<const std::byte*>(v);
    out_.insert(out_.end(), b, b + n * sizeof(float));
  }
  void reserve(std::size_t n) { out_.reserve(n); }
  std::vector<std::byte> take() { return std::move(out_); }

 private:
  std::vector<std::byte> out_;
};

class Reader {
 public:
  explicit Reader(std::span<const std::byte> in) : in_(in) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v;
    std::memcpy(&v, take(sizeof(T)), sizeof(T));
    return v;
  }
  // Appends n values of T.
  template <class T>
  void get_array(std::vector<T>& v, std::size_t n) {
    if (n > (in_.size() - pos_) / sizeof(T)) fail("array past the end");
    const std::size_t old = v.size();
    v.resize(old + n);
    if (n) std::memcpy(v.data() + old, take(n * sizeof(T)), n * sizeof(T));
  }
  std::string get_string() {
    const auto n = get<std::uint64_t>();
    if (n > in_.size() - pos_) fail("string past the end");
    const auto* p = reinterpret_cast<const char*>(take(static_cast<std::size_t>(n)));
    return std::string(p, static_cast<std::size_t>(n));
  }
  // The next n values of T, in place.
  template <class T>
  const std::byte* get_raw(std::size_t n) {
    if (n > (in_.size() - pos_) / sizeof(T)) fail("array past the end");
    return take(n * sizeof(T));
  }
  bool at_end() const { return pos_ == in_.size(); }
  [[noreturn]] void fail(const char* what) const {
    throw RunError(
        fmt::format("packed ensemble members: {} (byte {} of {})", what, pos_, in_.size()));
  }

 private:
  const std::byte* take(std::size_t n) {
    if (n > in_.size() - pos_) fail("truncated");
    const std::byte* p = in_.data() + pos_;
    pos_ += n;
    return p;
  }
  std::span<const std::byte> in_;
  std::size_t pos_ = 0;
};

}  // namespace

std::vector<std::byte> pack_members(const EnsembleRun& r) {
  const std::size_t n = r.members.size();
  if (!r.scratch &&
      (r.altitude_m.size() != n * r.n_grid || r.v_up_mps.size() != n * r.n_grid ||
       r.track_lat_deg.size() != n * r.n_track || r.track_lon_deg.size() != n * r.n_track ||
       r.track_alt_m.size() != n * r.n_track))
    throw RunError("pack_members: the run's arrays do not match its member count");
  Writer w;
  w.reserve(64 + n * (300 + 8 * (r.n_grid + r.n_track * 3 / 2)));
  w.put(kMagic);
  w.put(kLayout);
  w.put(static_cast<std::uint64_t>(n));
  w.put(static_cast<std::uint64_t>(r.n_grid));
  w.put(static_cast<std::uint64_t>(r.n_track));
  for (const MemberRecord& m : r.members) {
    w.put(m.id);
    w.put(m.date_index);
    w.put(static_cast<std::uint8_t>(m.failed ? 1 : 0));
    w.put(static_cast<std::uint8_t>(m.kept ? 1 : 0));
    w.put(static_cast<std::uint8_t>(m.rejected ? 1 : 0));
    w.put(static_cast<std::uint64_t>(m.sampled.size()));
    w.put_array(m.sampled);
    const FlightSummary& s = m.summary;
    w.put(static_cast<std::int32_t>(s.status));
    w.put_string(s.message);
    for (const MemberField& f : kMemberFields) w.put(field_value(f, m));
    w.put(static_cast<std::int64_t>(s.steps));
    w.put(static_cast<std::int64_t>(s.rhs_evaluations));
  }
  std::vector<float> one(std::max(r.n_grid, r.n_track));
  for (const SeriesColumn& c : kSeriesColumns) {
    const std::size_t len = c.on_grid ? r.n_grid : r.n_track;
    if (len == 0) continue;
    for (std::size_t i = 0; i < n; ++i) {
      read_series(r, i, c.series, 0, len, one.data());
      w.put_raw(one.data(), len);
    }
  }
  return w.take();
}

void append_packed_members(std::span<const std::byte> image, EnsembleRun& r) {
  Reader in(image);
  if (in.get<std::uint64_t>() != kMagic) in.fail("not a packed member image");
  if (in.get<std::uint32_t>() != kLayout) in.fail("unknown layout version");
  const auto n = static_cast<std::size_t>(in.get<std::uint64_t>());
  const auto n_grid = static_cast<std::size_t>(in.get<std::uint64_t>());
  const auto n_track = static_cast<std::size_t>(in.get<std::uint64_t>());
  if (n_grid != r.n_grid || n_track != r.n_track)
    throw RunError(
        fmt::format("packed ensemble members: {} grid and {} track points, the run has {} and {}",
                    n_grid, n_track, r.n_grid, r.n_track));
  if (n > image.size()) in.fail("member count larger than the image");
  const std::size_t first = r.members.size();
  r.members.reserve(first + n);
  for (std::size_t k = 0; k < n; ++k) {
    MemberRecord m;
    m.id = in.get<std::int64_t>();
    m.date_index = in.get<std::int64_t>();
    m.failed = in.get<std::uint8_t>() != 0;
    m.kept = in.get<std::uint8_t>() != 0;
    m.rejected = in.get<std::uint8_t>() != 0;
    in.get_array(m.sampled, static_cast<std::size_t>(in.get<std::uint64_t>()));
    FlightSummary& s = m.summary;
    const auto status = in.get<std::int32_t>();
    if (status < 0 || status > static_cast<std::int32_t>(flight::FlightStatus::InputFailure))
      in.fail("bad flight status");
    s.status = static_cast<flight::FlightStatus>(status);
    s.message = in.get_string();
    for (const MemberField& f : kMemberFields) field_ref(f, m) = in.get<double>();
    s.steps = static_cast<long>(in.get<std::int64_t>());
    s.rhs_evaluations = static_cast<long>(in.get<std::int64_t>());
    r.members.push_back(std::move(m));
  }
  if (!r.scratch) {
    for (const SeriesColumn& c : kSeriesColumns)
      in.get_array(r.*c.values, n * (c.on_grid ? n_grid : n_track));
  } else {
    // Into the scratch file, one member record at a time.
    std::vector<const std::byte*> arrays;
    std::vector<std::size_t> lens;
    for (const SeriesColumn& c : kSeriesColumns) {
      lens.push_back(c.on_grid ? n_grid : n_track);
      arrays.push_back(in.get_raw<float>(n * lens.back()));
    }
    std::vector<float> rec(r.record_floats());
    for (std::size_t k = 0; k < n; ++k) {
      std::size_t off = 0;
      for (std::size_t q = 0; q < lens.size(); ++q) {
        if (lens[q])
          std::memcpy(rec.data() + off, arrays[q] + k * lens[q] * sizeof(float),
                      lens[q] * sizeof(float));
        off += lens[q];
      }
      write_member_series(r, first + k, rec.data());
    }
  }
  if (!in.at_end()) in.fail("trailing bytes");
}

}  // namespace sabat::ensemble
