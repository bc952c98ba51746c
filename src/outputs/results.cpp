// Result files as JSON for `sabat serve` (include/sabat/outputs/results.hpp).
#include "sabat/outputs/results.hpp"

#include <fmt/format.h>
#include <GeographicLib/AzimuthalEquidistant.hpp>
#include <GeographicLib/Geodesic.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/geo/geodesy.hpp"
#include "sabat/io/hdf5.hpp"
#include "sabat/outputs/export.hpp"

namespace sabat::serve {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// NaN and infinities are not JSON: null.
json num(double x) {
  return std::isfinite(x) ? json(x) : json(nullptr);
}

json nums(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(num(x));
  return a;
}

// A result file as the functions below read it. A window file of format 3
// keeps its candidates along a candidate dimension (/members, /landing,
// /timeseries: the candidate first); formats 1-2 in a group per candidate
// (/candidates/NNNN/...). The readers below name a candidate's datasets in
// the older form, "candidates/NNNN/<group>/<name>"; in a format-3 file such a
// name is read as row NNNN of <group>/<name> (a dimension scale, such as
// /members/member, is shared by every candidate and read whole).
class ResultFile {
 public:
  explicit ResultFile(const fs::path& file) : f_(file) {
    stacked_ = f_.has_attribute("/", "file_type") &&
               f_.string_attribute("/", "file_type") == "sabat-window" &&
               !f_.exists("candidates") && f_.exists("members/candidate");
    if (stacked_) n_candidates_ = f_.shape("members/candidate").at(0);
  }
  const fs::path& path() const { return f_.path(); }
  bool has_attribute(const std::string& o, const std::string& n) const {
    return f_.has_attribute(o, n);
  }
  std::string string_attribute(const std::string& o, const std::string& n) const {
    return f_.string_attribute(o, n);
  }
  double numeric_attribute(const std::string& o, const std::string& n) const {
    return f_.numeric_attribute(o, n);
  }
  std::vector<std::string> children(const std::string& group) const { return f_.children(group); }
  bool exists(const std::string& name) const {
    const Where w = where(name);
    return f_.exists(w.dataset);
  }
  std::vector<double> doubles(const std::string& name) const {
    const Where w = where(name);
    if (w.row < 0) return f_.doubles(w.dataset);
    return row_of(f_.doubles(w.dataset), f_.shape(w.dataset), w);
  }
  std::vector<double> doubles_2d(const std::string& name, std::size_t& rows,
                                 std::size_t& cols) const {
    const Where w = where(name);
    if (w.row < 0) return f_.doubles_2d(w.dataset, rows, cols);
    const std::vector<std::size_t> sh = f_.shape(w.dataset);
    if (sh.size() != 3)
      throw InputError(
          fmt::format("{}: '{}' is not a table per candidate", path().string(), w.dataset));
    rows = sh[1];
    cols = sh[2];
    return row_of(f_.doubles(w.dataset), sh, w);
  }
  std::vector<std::string> strings(const std::string& name) const {
    const Where w = where(name);
    if (w.row < 0) return f_.strings(w.dataset);
    return row_of(f_.strings(w.dataset), f_.shape(w.dataset), w);
  }

 private:
  struct Where {
    std::string dataset;
    long row = -1;  // the candidate's row, or -1: read whole
  };
  Where where(const std::string& name) const {
    if (!stacked_ || name.rfind("candidates/", 0) != 0) return {name, -1};
    const std::size_t slash = name.find('/', 11);
    if (slash == std::string::npos) return {name, -1};
    const long row = std::stol(name.substr(11, slash - 11));
    std::string ds = name.substr(slash + 1);
    // Format 3 names the time and percentile coordinates so.
    if (ds == "timeseries/t_s") ds = "timeseries/time";
    if (ds == "timeseries/percentiles") ds = "timeseries/percentile";
    if (!f_.exists(ds) || f_.is_dimension_scale(ds)) return {ds, -1};
    const std::vector<std::size_t> sh = f_.shape(ds);
    if (sh.empty() || sh[0] != n_candidates_) return {ds, -1};
    return {ds, row};
  }
  template <class T>
  std::vector<T> row_of(const std::vector<T>& all, const std::vector<std::size_t>& shape,
                        const Where& w) const {
    std::size_t width = 1;
    for (std::size_t k = 1; k < shape.size(); ++k) width *= shape[k];
    const auto r = static_cast<std::size_t>(w.row);
    if (r >= n_candidates_ || all.size() < (r + 1) * width)
      throw InputError(
          fmt::format("{}: no candidate {} in '{}'", path().string(), w.row, w.dataset));
    return std::vector<T>(all.begin() + static_cast<std::ptrdiff_t>(r * width),
                          all.begin() + static_cast<std::ptrdiff_t>((r + 1) * width));
  }
  io::H5InputFile f_;
  bool stacked_ = false;
  std::size_t n_candidates_ = 0;
};

std::string file_type(const ResultFile& f) {
  if (!f.has_attribute("/", "file_type"))
    throw InputError(
        fmt::format("{}: not a sabat file (no file_type attribute)", f.path().string()));
  const std::string t = f.string_attribute("/", "file_type");
  if (t != "sabat-ensemble" && t != "sabat-window")
    throw InputError(fmt::format("{}: file_type '{}', expected sabat-ensemble or sabat-window",
                                 f.path().string(), t));
  return t;
}

std::string candidate_group(int c) {
  return fmt::format("candidates/{:04d}", c);
}

// The group holding members/landing/timeseries: "" (ensemble) or candidates/NNNN/.
std::string prefix(const ResultFile& f, std::optional<int> candidate) {
  if (file_type(f) == "sabat-ensemble") return "";
  const auto n = static_cast<int>(f.numeric_attribute("/", "n_candidates"));
  int c = 0;
  if (candidate) {
    if (*candidate < 0 || *candidate >= n)
      throw InputError(
          fmt::format("candidate {}: the file has candidates 0 to {}", *candidate, n - 1));
    c = *candidate;
  } else {
    const std::vector<double> ranking = f.doubles("risks/ranking");
    if (!ranking.empty()) c = static_cast<int>(ranking.front());
  }
  return candidate_group(c) + "/";
}

json attribute_or_null(const ResultFile& f, const std::string& obj, const std::string& name,
                       bool text) {
  if (!f.has_attribute(obj, name)) return nullptr;
  if (text) return f.string_attribute(obj, name);
  return num(f.numeric_attribute(obj, name));
}

json landing_json(const ResultFile& f, const std::string& g) {
  json j;
  if (!f.exists(g + "landing/n")) return j;
  auto scalar = [&](const std::string& d) {
    const std::vector<double> v = f.doubles(g + "landing/" + d);
    return v.empty() ? json(nullptr) : num(v[0]);
  };
  j["n"] = scalar("n");
  j["mean_lat_deg"] = scalar("mean_lat_deg");
  j["mean_lon_deg"] = scalar("mean_lon_deg");
  j["cep50_km"] = scalar("cep50_km");
  j["cep90_km"] = scalar("cep90_km");
  json el = json::array();
  const std::vector<double> s = f.doubles(g + "landing/ellipse_sigma");
  const std::vector<double> a = f.doubles(g + "landing/ellipse_semi_major_km");
  const std::vector<double> b = f.doubles(g + "landing/ellipse_semi_minor_km");
  const std::vector<double> az = f.doubles(g + "landing/ellipse_azimuth_deg");
  for (std::size_t i = 0; i < s.size() && i < a.size() && i < b.size() && i < az.size(); ++i)
    el.push_back({{"sigma", num(s[i])},
                  {"semi_major_km", num(a[i])},
                  {"semi_minor_km", num(b[i])},
                  {"azimuth_deg", num(az[i])}});
  j["ellipses"] = el;
  return j;
}

json feature(json geometry, json properties) {
  return {{"type", "Feature"},
          {"geometry", std::move(geometry)},
          {"properties", std::move(properties)}};
}

json ring_json(const geo::GeoLine& ring) {
  json out = json::array();
  for (const geo::GeoLine& r : geo::split_ring_antimeridian(ring)) {
    json c = json::array();
    for (const geo::GeoVertex& v : r) c.push_back({v.lon_deg, v.lat_deg});
    out.push_back(json::array({c}));
  }
  return out;
}

json polygon(const geo::GeoLine& ring) {
  json polys = ring_json(ring);
  if (polys.size() == 1) return {{"type", "Polygon"}, {"coordinates", polys[0]}};
  return {{"type", "MultiPolygon"}, {"coordinates", polys}};
}

// The 50/90 % ellipses and the probability cells of a landing group.
void landing_features(const ResultFile& f, const std::string& g, json& features) {
  if (!f.exists(g + "landing/n") || f.doubles(g + "landing/n").at(0) < 3) return;
  const double lat0 = f.doubles(g + "landing/mean_lat_deg").at(0);
  const double lon0 = f.doubles(g + "landing/mean_lon_deg").at(0);
  if (!std::isfinite(lat0) || !std::isfinite(lon0)) return;
  const std::vector<double> s = f.doubles(g + "landing/ellipse_sigma");
  const std::vector<double> a = f.doubles(g + "landing/ellipse_semi_major_km");
  const std::vector<double> b = f.doubles(g + "landing/ellipse_semi_minor_km");
  const std::vector<double> az = f.doubles(g + "landing/ellipse_azimuth_deg");
  if (!s.empty() && s[0] > 0.0 && std::isfinite(a[0]) && std::isfinite(b[0])) {
    for (double p : {0.5, 0.9}) {
      const double k = ellipse_sigma_for(p) / s[0];
      const geo::GeoLine ring = geo::ellipse_ring(lat0, lon0, k * a[0], k * b[0], az[0], 72);
      features.push_back(
          feature(polygon(ring),
                  {{"name", fmt::format("{:.0f} % landing ellipse", 100 * p)},
                   {"kind", "ellipse"},
                   {"probability", p},
                   {"sigma", ellipse_sigma_for(p)},
                   {"description", fmt::format("{:.0f} % of the landings of a normal law with the "
                                               "landings' covariance ({:.1f} x {:.1f} km)",
                                               100 * p, k * a[0], k * b[0])}}));
    }
  }
  std::size_t rows = 0, cols = 0;
  const std::vector<double> prob = f.doubles_2d(g + "landing/probability", rows, cols);
  const std::vector<double> ee = f.doubles(g + "landing/grid_east_edges_km");
  const std::vector<double> ne = f.doubles(g + "landing/grid_north_edges_km");
  if (ee.size() != cols + 1 || ne.size() != rows + 1) return;
  const GeographicLib::AzimuthalEquidistant proj(GeographicLib::Geodesic::WGS84());
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) {
      const double p = prob[r * cols + c];
      if (!(p > 0.0)) continue;
      geo::GeoLine ring;
      const double xs[5] = {ee[c], ee[c + 1], ee[c + 1], ee[c], ee[c]};
      const double ys[5] = {ne[r], ne[r], ne[r + 1], ne[r + 1], ne[r]};
      for (int q = 0; q < 5; ++q) {
        double la = 0.0, lo = 0.0;
        proj.Reverse(lat0, lon0, 1000.0 * xs[q], 1000.0 * ys[q], la, lo);
        ring.push_back({lon0 + std::remainder(lo - lon0, 360.0), la, 0.0});
      }
      features.push_back(feature(
          polygon(ring), {{"name", fmt::format("cell {} {}", r, c)},
                          {"kind", "probability_cell"},
                          {"probability", p},
                          {"description", fmt::format("{:.1f} % of the landings", 100 * p)}}));
    }
}

// Zone files of a window (GeoJSON), each feature tagged with kind.
void zone_features(const ResultFile& f, const fs::path& data_dir, json& features) {
  for (const auto& [ds, kind] :
       {std::pair<std::string, std::string>{"mission/recovery_area_files", "recovery_area"},
        {"mission/forbidden_zone_files", "forbidden_zone"}}) {
    if (!f.exists(ds)) continue;
    for (const std::string& name : f.strings(ds)) {
      fs::path p(name);
      if (p.is_relative()) p = fs::path(f.string_attribute("/", "config_file")).parent_path() / p;
      if (!path_inside(p, data_dir)) continue;
      std::ifstream in(p);
      if (!in) continue;
      json doc = json::parse(in, nullptr, /*allow_exceptions=*/false);
      if (!doc.is_object()) continue;
      std::vector<json> items;
      if (doc.value("type", "") == "FeatureCollection" && doc.contains("features") &&
          doc["features"].is_array())
        for (json& x : doc["features"]) items.push_back(x);
      else if (doc.value("type", "") == "Feature")
        items.push_back(doc);
      for (json& x : items) {
        if (!x.is_object() || !x.contains("geometry")) continue;
        json props = {{"name", p.filename().string()},
                      {"kind", kind},
                      {"description", kind + " from " + p.filename().string()}};
        features.push_back(feature(x["geometry"], props));
      }
    }
  }
}

}  // namespace

double ellipse_sigma_for(double p) {
  return std::sqrt(-2.0 * std::log(1.0 - p));
}

bool path_inside(const fs::path& p, const fs::path& root) {
  std::error_code ec;
  const fs::path a = fs::weakly_canonical(fs::absolute(p), ec);
  if (ec) return false;
  const fs::path r = fs::weakly_canonical(fs::absolute(root), ec);
  if (ec) return false;
  auto ai = a.begin();
  for (auto ri = r.begin(); ri != r.end(); ++ri, ++ai) {
    if (ri->empty()) continue;  // a trailing separator
    if (ai == a.end() || *ai != *ri) return false;
  }
  return true;
}

int map_candidate(const fs::path& file, std::optional<int> candidate) {
  const ResultFile f(file);
  const std::string p = prefix(f, candidate);
  if (p.empty()) return -1;
  return std::stoi(p.substr(11, 4));
}

json result_summary(const fs::path& file) {
  const ResultFile f(file);
  const std::string type = file_type(f);
  json j = {{"file", file.filename().string()}, {"file_type", type}};
  for (const char* a : {"name", "sabat_version", "git_describe", "config_file", "flight_file"})
    j[a] = attribute_or_null(f, "/", a, true);
  for (const char* a : {"seed", "members", "duration_s", "n_members", "n_kept", "n_failed",
                        "n_discarded", "n_rejected", "members_per_candidate", "n_candidates"})
    if (f.has_attribute("/", a)) j[a] = num(f.numeric_attribute("/", a));
  if (f.exists("launch_site/latitude_deg")) {
    j["launch"] = {{"latitude_deg", num(f.doubles("launch_site/latitude_deg").at(0))},
                   {"longitude_deg", num(f.doubles("launch_site/longitude_deg").at(0))}};
  }
  if (type == "sabat-ensemble") {
    j["landing"] = landing_json(f, "");
    json d = json::object();
    if (f.exists("distributions"))
      for (const std::string& k : f.children("distributions")) {
        if (k == "percentiles") continue;
        const std::string g = "distributions/" + k + "/";
        if (!f.exists(g + "mean")) continue;
        d[k] = {{"n", num(f.doubles(g + "n").at(0))},
                {"mean", num(f.doubles(g + "mean").at(0))},
                {"std", num(f.doubles(g + "std").at(0))},
                {"min", num(f.doubles(g + "min").at(0))},
                {"max", num(f.doubles(g + "max").at(0))}};
      }
    j["distributions"] = d;
    return j;
  }
  // A window: the candidate table.
  const std::vector<std::string> risks = f.strings("mission/risk_names");
  const std::vector<double> threshold = f.doubles("mission/threshold");
  const std::vector<double> applicable = f.doubles("mission/applicable");
  json mission = {
      {"risks", risks}, {"threshold", nums(threshold)}, {"applicable", nums(applicable)}};
  j["mission"] = mission;
  const std::vector<std::string> time = f.strings("risks/launch_time");
  const std::vector<std::string> deciding = f.strings("risks/deciding_risk");
  const std::vector<double> go = f.doubles("risks/go");
  const std::vector<double> rank = f.doubles("risks/rank");
  const std::vector<double> fa = f.doubles("risks/float_altitude_mean_m");
  const std::vector<double> cep = f.doubles("risks/landing_cep50_km");
  std::vector<std::vector<double>> p;
  for (const std::string& r : risks) p.push_back(f.doubles("risks/p_" + r));
  json cands = json::array();
  for (std::size_t c = 0; c < time.size(); ++c) {
    json row = {{"candidate", c},
                {"launch_time", time[c]},
                {"go", c < go.size() && go[c] > 0.5},
                {"rank", c < rank.size() ? num(rank[c]) : json(nullptr)},
                {"deciding_risk", c < deciding.size() ? deciding[c] : ""},
                {"float_altitude_mean_m", c < fa.size() ? num(fa[c]) : json(nullptr)},
                {"landing_cep50_km", c < cep.size() ? num(cep[c]) : json(nullptr)}};
    json pr = json::object();
    for (std::size_t r = 0; r < risks.size(); ++r)
      pr[risks[r]] = c < p[r].size() ? num(p[r][c]) : json(nullptr);
    row["p"] = pr;
    cands.push_back(row);
  }
  j["candidates"] = cands;
  j["ranking"] = nums(f.doubles("risks/ranking"));
  return j;
}

json result_bands(const fs::path& file, std::optional<int> candidate) {
  const ResultFile f(file);
  const std::string g = prefix(f, candidate) + "timeseries/";
  json j = {{"t_s", nums(f.doubles(g + "t_s"))},
            {"percentiles", nums(f.doubles(g + "percentiles"))}};
  for (const char* q : {"altitude", "v_up"}) {
    j[std::string(q) + "_mean"] = nums(f.doubles(g + q + "_mean"));
    std::size_t rows = 0, cols = 0;
    const std::vector<double> pc = f.doubles_2d(g + q + "_percentiles", rows, cols);
    json cols_json = json::array();  // [percentile][time]
    for (std::size_t c = 0; c < cols; ++c) {
      std::vector<double> col(rows);
      for (std::size_t r = 0; r < rows; ++r) col[r] = pc[r * cols + c];
      cols_json.push_back(nums(col));
    }
    j[std::string(q) + "_percentiles"] = cols_json;
  }
  if (f.exists(g + "n_aloft")) j["n_aloft"] = nums(f.doubles(g + "n_aloft"));
  return j;
}

json result_members(const fs::path& file, std::optional<int> candidate) {
  const ResultFile f(file);
  const std::string pre = prefix(f, candidate);
  const std::string g = pre + "members/";
  const std::vector<double> id = f.doubles(g + "id");
  const std::vector<std::string> status = f.strings(g + "status");
  const std::vector<std::string> message =
      f.exists(g + "message") ? f.strings(g + "message") : std::vector<std::string>{};
  const char* fields[] = {"kept",
                          "failed",
                          "landing_lat_deg",
                          "landing_lon_deg",
                          "float_altitude_m",
                          "float_duration_s",
                          "flight_time_s",
                          "ceiling_m",
                          "landing_distance_km",
                          "free_lift"};
  std::vector<std::pair<std::string, std::vector<double>>> cols;
  for (const char* c : fields)
    if (f.exists(g + c)) cols.emplace_back(c, f.doubles(g + c));
  std::vector<std::string> names;
  std::vector<double> sampled;
  std::size_t rows = 0, ncol = 0;
  if (f.exists(g + "sampled") && f.exists(g + "parameter_names")) {
    names = f.strings(g + "parameter_names");
    sampled = f.doubles_2d(g + "sampled", rows, ncol);
  } else if (f.exists(g + "sampled") && f.exists("parameter_names")) {
    names = f.strings("parameter_names");
    sampled = f.doubles_2d(g + "sampled", rows, ncol);
  }
  json out = json::array();
  for (std::size_t i = 0; i < id.size(); ++i) {
    json m = {{"id", static_cast<std::int64_t>(id[i])},
              {"status", i < status.size() ? status[i] : ""}};
    if (i < message.size() && !message[i].empty()) m["message"] = message[i];
    for (const auto& [name, v] : cols)
      if (i < v.size()) m[name] = num(v[i]);
    if (i < rows && ncol == names.size()) {
      json s = json::object();
      for (std::size_t c = 0; c < ncol; ++c) s[names[c]] = num(sampled[i * ncol + c]);
      m["sampled"] = s;
    }
    out.push_back(m);
  }
  return {{"members", out},
          {"candidate", pre.empty() ? json(nullptr) : json(std::stoi(pre.substr(11, 4)))}};
}

json result_geojson(const fs::path& file, const fs::path& data_dir, std::optional<int> candidate,
                    std::size_t max_tracks) {
  const ResultFile f(file);
  const std::string pre = prefix(f, candidate);
  json features = json::array();
  json doc = {{"type", "FeatureCollection"}, {"name", file.filename().string()}};
  if (pre.empty()) {
    io::ExportOptions o;
    o.max_tracks = max_tracks;
    json e = json::parse(io::to_geojson(io::read_geo_export(file, o)));
    for (json& x : e["features"]) {
      const std::string name = x["properties"].value("name", "");
      if (name.rfind("member ", 0) == 0) x["properties"]["member"] = std::stoll(name.substr(7));
      features.push_back(std::move(x));
    }
    if (e.contains("description")) doc["description"] = e["description"];
  } else {
    const std::string g = pre + "members/";
    const std::vector<double> id = f.doubles(g + "id");
    const std::vector<double> la = f.doubles(g + "landing_lat_deg");
    const std::vector<double> lo = f.doubles(g + "landing_lon_deg");
    const std::vector<std::string> status = f.strings(g + "status");
    for (std::size_t i = 0; i < id.size() && i < la.size() && i < lo.size(); ++i) {
      if (!std::isfinite(la[i]) || !std::isfinite(lo[i])) continue;
      const auto m = static_cast<std::int64_t>(id[i]);
      features.push_back(feature(
          {{"type", "Point"}, {"coordinates", {geo::wrap_longitude(lo[i]), la[i], 0.0}}},
          {{"name", fmt::format("member {}", m)},
           {"kind", "landing"},
           {"member", m},
           {"description", fmt::format("member {} {}", m, i < status.size() ? status[i] : "")}}));
    }
    if (f.exists("launch_site/latitude_deg"))
      features.push_back(
          feature({{"type", "Point"},
                   {"coordinates",
                    {geo::wrap_longitude(f.doubles("launch_site/longitude_deg").at(0)),
                     f.doubles("launch_site/latitude_deg").at(0), 0.0}}},
                  {{"name", "launch"}, {"kind", "launch"}, {"description", "launch site"}}));
    zone_features(f, data_dir, features);
    doc["candidate"] = std::stoi(pre.substr(11, 4));
  }
  landing_features(f, pre, features);
  doc["features"] = std::move(features);
  return doc;
}

}  // namespace sabat::serve
