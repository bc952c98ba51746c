#include "sabat/geo/polygon.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sabat/core/error.hpp"

namespace sabat::geo {

namespace {

double wrap180(double d) {
  double r = std::fmod(d + 180.0, 360.0);
  if (r < 0.0) r += 360.0;
  return r - 180.0;
}

// Even-odd test on the planar polygon (x, y), closed implicitly.
bool planar_contains(const std::vector<double>& x, const std::vector<double>& y, double px,
                     double py) {
  bool inside = false;
  const std::size_t n = x.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    if ((y[i] > py) != (y[j] > py)) {
      const double xc = x[j] + (py - y[j]) * (x[i] - x[j]) / (y[i] - y[j]);
      if (px < xc) inside = !inside;
    }
  }
  return inside;
}

std::string short_dump(const nlohmann::json& j) {
  std::string s = j.dump();
  if (s.size() > 80) s = s.substr(0, 77) + "...";
  return s;
}

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& where, const nlohmann::json& value,
                         const std::string& what) const {
    throw InputError(fmt::format("{}: {} = {}: {}", source_, where.empty() ? "(root)" : where,
                                 short_dump(value), what));
  }

  Ring ring(const nlohmann::json& j, const std::string& where) const {
    if (!j.is_array()) fail(where, j, "a linear ring must be an array of positions");
    std::vector<std::pair<double, double>> pts;
    for (std::size_t k = 0; k < j.size(); ++k) {
      const nlohmann::json& p = j[k];
      const std::string w = fmt::format("{}[{}]", where, k);
      if (!p.is_array() || p.size() < 2 || !p[0].is_number() || !p[1].is_number())
        fail(w, p, "a position must be [longitude, latitude] (numbers, degrees)");
      const double lon = p[0].get<double>(), lat = p[1].get<double>();
      if (!std::isfinite(lon) || !std::isfinite(lat)) fail(w, p, "must be finite");
      pts.emplace_back(lon, lat);
    }
    try {
      return make_ring(pts);
    } catch (const std::invalid_argument& e) {
      fail(where, j, e.what());
    }
  }

  Polygon polygon(const nlohmann::json& coords, const std::string& where) const {
    if (!coords.is_array() || coords.empty())
      fail(where, coords, "a Polygon's coordinates must be a non-empty array of linear rings");
    Polygon p;
    p.outer = ring(coords[0], where + "[0]");
    for (std::size_t k = 1; k < coords.size(); ++k)
      p.holes.push_back(ring(coords[k], fmt::format("{}[{}]", where, k)));
    return p;
  }

  void geometry(const nlohmann::json& g, const std::string& where, Area& out) const {
    if (!g.is_object()) fail(where, g, "a geometry must be an object");
    const auto t = g.find("type");
    if (t == g.end() || !t->is_string()) fail(where + ".type", g, "missing \"type\"");
    const std::string type = t->get<std::string>();
    if (type == "GeometryCollection") {
      const auto gs = g.find("geometries");
      if (gs == g.end() || !gs->is_array())
        fail(where + ".geometries", g, "a GeometryCollection needs a \"geometries\" array");
      for (std::size_t k = 0; k < gs->size(); ++k)
        geometry((*gs)[k], fmt::format("{}.geometries[{}]", where, k), out);
      return;
    }
    const auto c = g.find("coordinates");
    if (c == g.end()) fail(where + ".coordinates", g, "missing \"coordinates\"");
    if (type == "Polygon") {
      out.polygons.push_back(polygon(*c, where + ".coordinates"));
    } else if (type == "MultiPolygon") {
      if (!c->is_array()) fail(where + ".coordinates", *c, "a MultiPolygon needs an array");
      for (std::size_t k = 0; k < c->size(); ++k)
        out.polygons.push_back(polygon((*c)[k], fmt::format("{}.coordinates[{}]", where, k)));
    } else {
      fail(where + ".type", *t, "expected Polygon, MultiPolygon or GeometryCollection");
    }
  }

  void feature(const nlohmann::json& f, const std::string& where, Area& out) const {
    const auto g = f.find("geometry");
    if (g == f.end() || g->is_null()) fail(where + ".geometry", f, "a Feature needs a geometry");
    if (out.name.empty()) {
      const auto props = f.find("properties");
      if (props != f.end() && props->is_object()) {
        const auto n = props->find("name");
        if (n != props->end() && n->is_string()) {
          // A NUL (\u0000) would cut the name short in the outputs (C strings).
          if (n->get_ref<const std::string&>().find('\0') != std::string::npos)
            fail(where.empty() ? std::string("properties.name") : where + ".properties.name", *n,
                 "a NUL character (\\u0000) in the name: names cannot hold one");
          out.name = n->get<std::string>();
        }
      }
    }
    geometry(*g, where + ".geometry", out);
  }

  Area read(const std::string& text) const {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
      throw InputError(fmt::format("{}: malformed JSON at byte {}: {}", source_, e.byte, e.what()));
    } catch (const nlohmann::json::exception& e) {
      // out_of_range (a number that overflows a double, 1E666), or any other
      // error of the JSON layer: an input error naming the file.
      throw InputError(fmt::format("{}: unreadable JSON: {}", source_, e.what()));
    }
    Area out;
    out.source = source_;
    if (!j.is_object()) fail("", j, "a GeoJSON object is expected");
    const auto t = j.find("type");
    if (t == j.end() || !t->is_string()) fail("type", j, "missing \"type\"");
    const std::string type = t->get<std::string>();
    if (type == "FeatureCollection") {
      const auto fs = j.find("features");
      if (fs == j.end() || !fs->is_array())
        fail("features", j, "a FeatureCollection needs a \"features\" array");
      for (std::size_t k = 0; k < fs->size(); ++k)
        feature((*fs)[k], fmt::format("features[{}]", k), out);
    } else if (type == "Feature") {
      feature(j, "", out);
    } else {
      geometry(j, "", out);
    }
    if (out.polygons.empty()) fail("", j, "holds no Polygon or MultiPolygon");
    if (out.name.empty()) out.name = std::filesystem::path(source_).stem().string();
    return out;
  }

 private:
  std::string source_;
};

}  // namespace

Ring make_ring(const std::vector<std::pair<double, double>>& pts) {
  if (pts.size() < 4)
    throw std::invalid_argument(
        fmt::format("a linear ring needs at least 4 positions, got {}", pts.size()));
  if (pts.front() != pts.back())
    throw std::invalid_argument(
        fmt::format("the polygon does not close: first position [{}, {}] != last [{}, {}]",
                    pts.front().first, pts.front().second, pts.back().first, pts.back().second));
  Ring r;
  double mean_lat = 0.0;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const auto [lon, lat] = pts[k];
    if (lat < -90.0 || lat > 90.0)
      throw std::invalid_argument(fmt::format("latitude {} is outside [-90, 90]", lat));
    r.lon_deg.push_back(k == 0 ? lon : r.lon_deg.back() + wrap180(lon - pts[k - 1].first));
    r.lat_deg.push_back(lat);
    if (k + 1 < pts.size()) mean_lat += lat;
  }
  mean_lat /= static_cast<double>(pts.size() - 1);
  const double turn = r.lon_deg.back() - r.lon_deg.front();
  if (std::abs(turn) > 180.0) {
    // Once around the globe: close the ring through the enclosed pole.
    r.pole = mean_lat >= 0.0 ? 1 : -1;
    const double pole_lat = 90.0 * r.pole;
    r.lon_deg.push_back(r.lon_deg.back());
    r.lat_deg.push_back(pole_lat);
    r.lon_deg.push_back(r.lon_deg.front());
    r.lat_deg.push_back(pole_lat);
  }
  r.lon_min = *std::min_element(r.lon_deg.begin(), r.lon_deg.end());
  r.lon_max = *std::max_element(r.lon_deg.begin(), r.lon_deg.end());
  return r;
}

bool ring_contains(const Ring& ring, double lat_deg, double lon_deg) {
  if (ring.pole != 0 && lat_deg == 90.0 * ring.pole) return true;
  // Every copy of the point's longitude that falls within the ring's span.
  double lon = lon_deg + 360.0 * std::floor((ring.lon_min - lon_deg) / 360.0);
  for (; lon <= ring.lon_max; lon += 360.0)
    if (lon >= ring.lon_min && planar_contains(ring.lon_deg, ring.lat_deg, lon, lat_deg))
      return true;
  return false;
}

bool Polygon::contains(double lat_deg, double lon_deg) const {
  if (!ring_contains(outer, lat_deg, lon_deg)) return false;
  for (const Ring& h : holes)
    if (ring_contains(h, lat_deg, lon_deg)) return false;
  return true;
}

bool Area::contains(double lat_deg, double lon_deg) const {
  for (const Polygon& p : polygons)
    if (p.contains(lat_deg, lon_deg)) return true;
  return false;
}

Area parse_geojson(const std::string& text, const std::string& source) {
  return Reader(source).read(text);
}

Area read_geojson_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open the GeoJSON file", path.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_geojson(ss.str(), path.string());
}

}  // namespace sabat::geo
