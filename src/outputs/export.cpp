#include "sabat/outputs/export.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/io/hdf5.hpp"

namespace sabat::io {

namespace {

[[noreturn]] void fail(const std::filesystem::path& file, const std::string& what) {
  throw InputError(fmt::format("{}: {}", file.string(), what));
}

constexpr double kNaNd = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------- formatting

double round_to(double v, double scale) {
  return std::round(v * scale) / scale;
}

std::string kml_coord(const GeoVertex& v) {
  return fmt::format("{:.7f},{:.7f},{:.1f}", v.lon_deg, v.lat_deg, v.alt_m);
}

nlohmann::json json_coord(const GeoVertex& v) {
  return nlohmann::json::array(
      {round_to(v.lon_deg, 1e7), round_to(v.lat_deg, 1e7), round_to(v.alt_m, 1e2)});
}

std::string iso_or_empty(const H5InputFile& f, const char* name) {
  return f.has_attribute("/", name) ? f.string_attribute("/", name) : std::string();
}

// A CSV header name for dataset `name` with units `units` ("altitude", "m" -> "altitude_m").
std::string column_name(const std::string& name, const std::string& units) {
  static const std::map<std::string, std::string> known = {
      {"m/s", "mps"},
      {"kg/m^3", "kgm3"},
      {"m^3", "m3"},
      {"m^2", "m2"},
      {"km^2", "km2"},
      {"1", ""},
      {"-", ""},
      {"", ""},
      // CF spellings of format 2, with the suffixes of format 1.
      {"degrees_north", "deg"},
      {"degrees_east", "deg"},
      {"degree", "deg"}};
  std::string suffix;
  if (units.starts_with("seconds since ")) {
    suffix = "s";  // a time since an epoch (CF), seconds
  } else if (auto it = known.find(units); it != known.end()) {
    suffix = it->second;
  } else {
    for (char c : units)
      if (std::isalnum(static_cast<unsigned char>(c))) suffix += c;
  }
  if (suffix.empty() || name.ends_with("_" + suffix)) return name;
  return name + "_" + suffix;
}

std::string csv_number(double v) {
  if (!std::isfinite(v)) return "";
  return fmt::format("{:.10g}", v);
}

std::string units_of(const H5InputFile& f, const std::string& ds) {
  return f.has_attribute(ds, "units") ? f.string_attribute(ds, "units") : std::string();
}

// ---------------------------------------------------------------- readers

std::string flight_name(const H5InputFile& f) {
  return f.has_attribute("/", "name") ? f.string_attribute("/", "name") : std::string();
}

// The launch site stored as data (format 2: group /launch_site); none in older files.
std::optional<GeoVertex> launch_site(const H5InputFile& f) {
  if (!f.exists("launch_site/latitude_deg") || !f.exists("launch_site/longitude_deg"))
    return std::nullopt;
  const double la = f.doubles("launch_site/latitude_deg").at(0);
  const double lo = f.doubles("launch_site/longitude_deg").at(0);
  const double el =
      f.exists("launch_site/elevation_m") ? f.doubles("launch_site/elevation_m").at(0) : 0.0;
  if (!std::isfinite(la) || !std::isfinite(lo)) return std::nullopt;
  return GeoVertex{wrap_longitude(lo), la, std::isfinite(el) ? el : 0.0};
}

void require_group(const H5InputFile& f, const std::string& type, const std::string& group) {
  if (!f.exists(group))
    fail(f.path(), fmt::format("{} file has no group '/{}' (incomplete file, or not written by "
                               "this sabat)",
                               type, group));
}

GeoExport read_flight(const H5InputFile& f, const ExportOptions& opt) {
  for (const char* g : {"trajectory", "events", "summary"}) require_group(f, "sabat-flight", g);
  GeoExport e;
  e.file_type = "sabat-flight";
  const std::string name = flight_name(f);
  e.title = name.empty() ? f.path().filename().string() : name;
  e.description = fmt::format("sabat flight, launch {}, {}", iso_or_empty(f, "launch_time"),
                              iso_or_empty(f, "atmosphere"));
  const std::vector<double> t = f.doubles("trajectory/time");
  const std::vector<double> lat = f.doubles("trajectory/latitude");
  const std::vector<double> lon = f.doubles("trajectory/longitude");
  const std::vector<double> alt = f.doubles("trajectory/altitude");
  if (lat.size() != t.size() || lon.size() != t.size() || alt.size() != t.size())
    fail(f.path(), "/trajectory datasets differ in length");
  if (t.empty()) fail(f.path(), "/trajectory is empty");
  GeoTrack track{"flight track",
                 fmt::format("{} points, {:.2f} h", t.size(), (t.back() - t.front()) / 3600.0),
                 {},
                 {}};
  for (std::size_t i = 0; i < t.size(); ++i) track.points.push_back({lon[i], lat[i], alt[i]});
  // The launch time (format 2: /launch_site/time_unix) dates every point.
  double t0 = kNaNd;
  if (f.exists("launch_site/time_unix")) t0 = f.doubles("launch_site/time_unix").at(0);
  if (std::isfinite(t0))
    for (double ti : t) track.time_unix.push_back(t0 + ti);
  e.tracks.push_back(std::move(track));
  e.places.push_back({"launch site",
                      "launch",
                      fmt::format("launch {}", iso_or_empty(f, "launch_time")),
                      {wrap_longitude(lon[0]), lat[0], alt[0]},
                      t0});
  if (opt.events) {
    const std::vector<std::string> kind = f.strings("events/kind");
    const std::vector<double> et = f.doubles("events/time");
    const std::vector<double> ela = f.doubles("events/latitude");
    const std::vector<double> elo = f.doubles("events/longitude");
    const std::vector<double> eal = f.doubles("events/altitude");
    if (et.size() != kind.size() || ela.size() != kind.size() || elo.size() != kind.size() ||
        eal.size() != kind.size())
      fail(f.path(), "/events datasets differ in length");
    for (std::size_t i = 0; i < kind.size(); ++i) {
      if (kind[i] == "launch") continue;  // the launch site is exported above
      e.places.push_back({kind[i],
                          "event",
                          fmt::format("{} at {:.3f} h, {:.0f} m", kind[i], et[i] / 3600.0, eal[i]),
                          {wrap_longitude(elo[i]), ela[i], eal[i]},
                          t0 + et[i]});
    }
  }
  if (f.exists("summary/landing_latitude")) {
    const std::vector<double> la = f.doubles("summary/landing_latitude");
    const std::vector<double> lo = f.doubles("summary/landing_longitude");
    if (!la.empty() && !lo.empty() && std::isfinite(la[0]) && std::isfinite(lo[0]))
      e.places.push_back(
          {"landing", "landing", "landing point", {wrap_longitude(lo[0]), la[0], 0.0}});
  }
  return e;
}

// Long function: a linear sequence of the ensemble file's datasets read and checked for the export.
GeoExport read_ensemble(const H5InputFile& f, const ExportOptions& opt) {
  for (const char* g : {"members", "landing"}) require_group(f, "sabat-ensemble", g);
  GeoExport e;
  e.file_type = "sabat-ensemble";
  const std::string name = f.has_attribute("/", "name") ? f.string_attribute("/", "name") : "";
  e.title = name.empty() ? f.path().filename().string() : name;
  auto count = [&](const char* attr) {
    return f.has_attribute("/", attr) ? static_cast<long>(f.numeric_attribute("/", attr)) : -1L;
  };
  e.description =
      fmt::format("sabat ensemble: {} members, {} kept", count("n_members"), count("n_kept"));

  if (const auto site = launch_site(f))
    e.places.push_back({"launch site", "launch", "launch site", *site});

  const std::vector<double> id = f.doubles("members/id");
  const std::vector<double> kept = f.doubles("members/kept");
  const std::vector<double> la = f.doubles("members/landing_lat_deg");
  const std::vector<double> lo = f.doubles("members/landing_lon_deg");
  const std::vector<std::string> status =
      f.exists("members/status") ? f.strings("members/status") : std::vector<std::string>{};
  const std::size_t n = id.size();
  if (kept.size() != n || la.size() != n || lo.size() != n)
    fail(f.path(), "/members datasets differ in length");
  // Landing times: launch + flight time (format 2), for the KML time slider.
  std::vector<double> landed_at(n, kNaNd);
  if (f.exists("members/launch_time_unix") && f.exists("members/flight_time_s")) {
    const std::vector<double> lt = f.doubles("members/launch_time_unix");
    const std::vector<double> ft = f.doubles("members/flight_time_s");
    if (lt.size() == n && ft.size() == n)
      for (std::size_t i = 0; i < n; ++i) landed_at[i] = lt[i] + ft[i];
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(la[i]) || !std::isfinite(lo[i])) continue;
    e.places.push_back(
        {fmt::format("member {}", static_cast<long>(id[i])),
         "landing",
         fmt::format("member {} {}{}", static_cast<long>(id[i]),
                     i < status.size() ? status[i] : "landing", kept[i] > 0.5 ? "" : " (not kept)"),
         {wrap_longitude(lo[i]), la[i], 0.0},
         landed_at[i]});
  }

  const double mlat = f.doubles("landing/mean_lat_deg").at(0);
  const double mlon = f.doubles("landing/mean_lon_deg").at(0);
  if (std::isfinite(mlat) && std::isfinite(mlon)) {
    const double nl = f.doubles("landing/n").at(0);
    e.places.push_back({"mean landing point",
                        "mean_landing",
                        fmt::format("mean of {} landings", static_cast<long>(nl)),
                        {wrap_longitude(mlon), mlat, 0.0}});
    const std::vector<double> k = f.doubles("landing/ellipse_sigma");
    const std::vector<double> a = f.doubles("landing/ellipse_semi_major_km");
    const std::vector<double> b = f.doubles("landing/ellipse_semi_minor_km");
    const std::vector<double> az = f.doubles("landing/ellipse_azimuth_deg");
    if (a.size() != k.size() || b.size() != k.size() || az.size() != k.size())
      fail(f.path(), "/landing ellipse datasets differ in length");
    for (std::size_t q = 0; q < k.size(); ++q) {
      if (!std::isfinite(a[q]) || !std::isfinite(b[q]) || !std::isfinite(az[q])) continue;
      e.areas.push_back({fmt::format("{:g}-sigma landing ellipse", k[q]),
                         fmt::format("semi-axes {:.1f} km x {:.1f} km, major axis at {:.0f} deg",
                                     a[q], b[q], az[q]),
                         k[q], ellipse_ring(mlat, mlon, a[q], b[q], az[q], opt.ellipse_vertices)});
    }
  }

  // Tracks of a subset of members.
  if (!f.exists("tracks")) {
    if (!opt.members.empty())
      fail(f.path(),
           "the ensemble stores no member tracks (enable tracks in the ensemble file's "
           "output settings and run it again)");
    return e;
  }
  std::size_t rows = 0, cols = 0, r2 = 0, c2 = 0, r3 = 0, c3 = 0;
  const std::vector<double> tla = f.doubles_2d("tracks/lat_deg", rows, cols);
  const std::vector<double> tlo = f.doubles_2d("tracks/lon_deg", r2, c2);
  const std::vector<double> tal = f.doubles_2d("tracks/altitude_m", r3, c3);
  if (rows != n || r2 != rows || r3 != rows || c2 != cols || c3 != cols)
    fail(f.path(), fmt::format("/tracks has {} x {} points, /members {} members", rows, cols, n));
  std::vector<std::size_t> pick;
  if (!opt.members.empty()) {
    for (std::int64_t want : opt.members) {
      std::size_t i = 0;
      while (i < n && static_cast<std::int64_t>(id[i]) != want) ++i;
      if (i == n)
        fail(f.path(), fmt::format("member {} is not in the file (it has {} members{})", want, n,
                                   n ? fmt::format(", ids {}..{}", static_cast<long>(id.front()),
                                                   static_cast<long>(id.back()))
                                     : ""));
      pick.push_back(i);
    }
  } else {
    for (std::size_t i = 0; i < n && pick.size() < opt.max_tracks; ++i)
      if (kept[i] > 0.5) pick.push_back(i);
  }
  // The track times (seconds since each member's launch) and the launch
  // times date every point, when the file has both.
  std::vector<double> tt, launch;
  if (f.exists("tracks/t_s") && f.exists("members/launch_time_unix")) {
    tt = f.doubles("tracks/t_s");
    launch = f.doubles("members/launch_time_unix");
    if (tt.size() != cols || launch.size() != n) tt.clear();
  }
  for (std::size_t i : pick) {
    GeoTrack tr{
        fmt::format("member {}", static_cast<long>(id[i])),
        fmt::format("member {} {}", static_cast<long>(id[i]), i < status.size() ? status[i] : ""),
        {},
        {}};
    const bool dated = !tt.empty() && std::isfinite(launch[i]);
    for (std::size_t j = 0; j < cols; ++j) {
      const std::size_t k = i * cols + j;
      if (!std::isfinite(tla[k])) break;  // NaN once the member ended
      tr.points.push_back({tlo[k], tla[k], tal[k]});
      if (dated) tr.time_unix.push_back(launch[i] + tt[j]);
    }
    e.tracks.push_back(std::move(tr));
  }
  return e;
}

// ---------------------------------------------------------------- KML

// Okabe-Ito colours in KML's aabbggrr order.
constexpr const char* kKmlBlue = "b27200";        // #0072B2
constexpr const char* kKmlVermillion = "005ed5";  // #D55E00
constexpr const char* kKmlGreen = "739e00";       // #009E73
constexpr const char* kKmlOrange = "009fe6";      // #E69F00
constexpr const char* kKmlPurple = "a779cc";      // #CC79A7

std::string kml_styles() {
  std::string s;
  auto icon = [&](const char* id, const char* colour, const char* href, double scale) {
    s += fmt::format(
        "  <Style id=\"{}\"><IconStyle><color>ff{}</color><scale>{}</scale><Icon><href>{}</href>"
        "</Icon></IconStyle></Style>\n",
        id, colour, scale, href);
  };
  const char* circle = "http://maps.google.com/mapfiles/kml/shapes/placemark_circle.png";
  s += fmt::format(
      "  <Style id=\"track\"><LineStyle><color>ff{}</color><width>2</width></LineStyle></Style>\n",
      kKmlBlue);
  icon("launch", kKmlGreen, "http://maps.google.com/mapfiles/kml/shapes/triangle.png", 1.2);
  icon("landing", kKmlVermillion, circle, 0.7);
  icon("mean_landing", kKmlOrange, "http://maps.google.com/mapfiles/kml/shapes/star.png", 1.2);
  icon("event", kKmlPurple, circle, 0.8);
  const char* ring_colours[] = {kKmlVermillion, kKmlOrange, kKmlPurple};
  for (int k = 0; k < 3; ++k)
    s += fmt::format(
        "  <Style id=\"ellipse{}\"><LineStyle><color>ff{}</color><width>2</width></LineStyle>"
        "<PolyStyle><color>30{}</color></PolyStyle></Style>\n",
        k + 1, ring_colours[k], ring_colours[k]);
  return s;
}

std::string kml_coords(const GeoLine& line) {
  std::string s;
  for (const GeoVertex& v : line) {
    if (!s.empty()) s += ' ';
    s += kml_coord(v);
  }
  return s;
}

// A launch-window file: per candidate the mean landing point and 2-sigma
// ellipse (from /risks, every format version) and each member's landing point
// (format 3: /members [candidate][member]; formats 1-2: /candidates/NNNN/members).
// Long function: a linear sequence of the window file's datasets read for every format version.
GeoExport read_window(const H5InputFile& f, const ExportOptions& opt) {
  for (const char* g : {"risks", "mission"}) require_group(f, "sabat-window", g);
  GeoExport e;
  e.file_type = "sabat-window";
  const std::string name = f.has_attribute("/", "name") ? f.string_attribute("/", "name") : "";
  e.title = name.empty() ? f.path().filename().string() : name;
  const std::vector<std::string> when = f.strings("risks/launch_time");
  const std::size_t n = when.size();
  auto column = [&](const std::string& ds) {
    std::vector<double> v = f.doubles("risks/" + ds);
    if (v.size() != n)
      fail(f.path(),
           fmt::format("/risks/{} has {} values, /risks/launch_time {}", ds, v.size(), n));
    return v;
  };
  const std::vector<double> go = column("go"), la = column("landing_mean_lat_deg"),
                            lo = column("landing_mean_lon_deg"),
                            a = column("landing_ellipse2_major_km"),
                            b = column("landing_ellipse2_minor_km"),
                            az = column("landing_ellipse2_azimuth_deg"),
                            fa = column("float_altitude_mean_m");
  const std::vector<std::string> deciding = f.strings("risks/deciding_risk");
  if (deciding.size() != n) fail(f.path(), "/risks/deciding_risk differs in length");
  std::size_t n_go = 0;
  for (double g : go) n_go += g > 0.5 ? 1 : 0;
  e.description = fmt::format("sabat launch window: {} candidates, {} go", n, n_go);
  if (const auto site = launch_site(f))
    e.places.push_back({"launch site", "launch", "launch site", *site});
  auto verdict = [&](std::size_t k) {
    return fmt::format("{} {} (deciding risk {}), float {:.1f} km", when[k],
                       go[k] > 0.5 ? "GO" : "no-go", deciding[k], fa[k] / 1000.0);
  };
  // The member landing points of each candidate.
  const bool stacked =
      f.exists("members/landing_lat_deg") && f.shape("members/landing_lat_deg").size() == 2;
  std::vector<double> mla, mlo, mid;
  std::size_t nm = 0;
  if (stacked) {
    std::size_t rows = 0, r2 = 0, c2 = 0;
    mla = f.doubles_2d("members/landing_lat_deg", rows, nm);
    mlo = f.doubles_2d("members/landing_lon_deg", r2, c2);
    mid = f.doubles("members/member");
    if (rows != n || r2 != n || c2 != nm || mid.size() != nm)
      fail(f.path(),
           "/members/landing_lat_deg, landing_lon_deg and member differ in shape "
           "from /risks");
  }
  for (std::size_t k = 0; k < n; ++k) {
    std::vector<double> lat, lon, id;
    if (stacked) {
      lat.assign(mla.begin() + static_cast<std::ptrdiff_t>(k * nm),
                 mla.begin() + static_cast<std::ptrdiff_t>((k + 1) * nm));
      lon.assign(mlo.begin() + static_cast<std::ptrdiff_t>(k * nm),
                 mlo.begin() + static_cast<std::ptrdiff_t>((k + 1) * nm));
      id = mid;
    } else {
      const std::string g = fmt::format("candidates/{:04d}/members/", k);
      if (f.exists(g + "landing_lat_deg")) {
        lat = f.doubles(g + "landing_lat_deg");
        lon = f.doubles(g + "landing_lon_deg");
        id = f.doubles(g + "id");
      }
    }
    if (lon.size() != lat.size() || id.size() != lat.size())
      fail(f.path(), fmt::format("the members of candidate {} differ in length", k));
    for (std::size_t i = 0; i < lat.size(); ++i) {
      if (!std::isfinite(lat[i]) || !std::isfinite(lon[i])) continue;
      e.places.push_back({fmt::format("{} member {}", when[k], static_cast<long>(id[i])),
                          "landing",
                          fmt::format("candidate {}: {}", k, verdict(k)),
                          {wrap_longitude(lon[i]), lat[i], 0.0}});
    }
    if (!std::isfinite(la[k]) || !std::isfinite(lo[k])) continue;
    e.places.push_back({fmt::format("{} mean landing point", when[k]),
                        "mean_landing",
                        fmt::format("candidate {}: {}", k, verdict(k)),
                        {wrap_longitude(lo[k]), la[k], 0.0}});
    if (std::isfinite(a[k]) && std::isfinite(b[k]) && std::isfinite(az[k]))
      e.areas.push_back({fmt::format("{} 2-sigma landing ellipse", when[k]),
                         fmt::format("candidate {}: {}; semi-axes {:.1f} km x {:.1f} km, major "
                                     "axis at {:.0f} deg",
                                     k, verdict(k), a[k], b[k], az[k]),
                         2.0, ellipse_ring(la[k], lo[k], a[k], b[k], az[k], opt.ellipse_vertices)});
  }
  return e;
}

}  // namespace

// ---------------------------------------------------------------- public

std::string check_export_input(const H5InputFile& f) {
  const std::string expected =
      "expected file_type 'sabat-flight', 'sabat-ensemble' or 'sabat-window'";
  if (!f.has_attribute("/", "file_type"))
    fail(f.path(), fmt::format("not a sabat output (no root attribute 'file_type'; {})", expected));
  const std::string type = f.string_attribute("/", "file_type");
  std::int64_t supported = 0;
  if (type == "sabat-flight")
    supported = kExportFlightFormatVersion;
  else if (type == "sabat-ensemble")
    supported = kExportEnsembleFormatVersion;
  else if (type == "sabat-window")
    supported = kExportWindowFormatVersion;
  else
    fail(f.path(), fmt::format("file_type is '{}', {}", type, expected));
  if (!f.has_attribute("/", "format_version")) fail(f.path(), "no root attribute 'format_version'");
  const double v = f.numeric_attribute("/", "format_version");
  if (v < static_cast<double>(kExportOldestFormatVersion) || v > static_cast<double>(supported) ||
      v != std::floor(v))
    fail(f.path(),
         fmt::format("{} format version {:g} is {} than this sabat reads (versions {} to {}); "
                     "re-create the file with this sabat",
                     type, v, v < static_cast<double>(supported) ? "older" : "newer",
                     kExportOldestFormatVersion, supported));
  return type;
}

GeoExport read_geo_export(const std::filesystem::path& file, const ExportOptions& options) {
  const H5InputFile f(file);
  const std::string type = check_export_input(f);
  GeoExport e = type == "sabat-flight"     ? read_flight(f, options)
                : type == "sabat-ensemble" ? read_ensemble(f, options)
                                           : read_window(f, options);
  // A point without finite coordinates cannot be drawn: drop it and count
  // it (a track is split at such a vertex by split_antimeridian).
  std::erase_if(e.places, [&](const GeoPlace& p) {
    const bool bad = !finite(p.where);
    if (bad) ++e.skipped_points;
    return bad;
  });
  for (const GeoTrack& t : e.tracks)
    e.skipped_points += static_cast<std::size_t>(std::count_if(
        t.points.begin(), t.points.end(), [](const GeoVertex& v) { return !finite(v); }));
  return e;
}

std::string xml_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r') break;
        out += c;
    }
  }
  return out;
}

std::string csv_field(std::string_view text) {
  if (text.find_first_of(",\"\n\r") == std::string_view::npos) return std::string(text);
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

// Long function: a table: the KML document's elements in their output order.
std::string to_kml(const GeoExport& e) {
  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += "<kml xmlns=\"http://www.opengis.net/kml/2.2\" "
       "xmlns:gx=\"http://www.google.com/kml/ext/2.2\">\n<Document>\n";
  s += fmt::format("  <name>{}</name>\n  <description>{}</description>\n", xml_escape(e.title),
                   xml_escape(e.description));
  s += kml_styles();
  if (!e.tracks.empty()) {
    s += "  <Folder><name>Tracks</name>\n";
    for (const GeoTrack& t : e.tracks) {
      // A dated track: a gx:Track, one <when> per point (Google Earth's time
      // slider), the points without finite coordinates left out.
      if (!t.time_unix.empty() && t.time_unix.size() == t.points.size()) {
        std::string whens, coords;
        for (std::size_t i = 0; i < t.points.size(); ++i) {
          if (!finite(t.points[i]) || !std::isfinite(t.time_unix[i])) continue;
          whens += fmt::format("        <when>{}</when>\n", iso8601(t.time_unix[i]));
          coords += fmt::format("        <gx:coord>{:.7f} {:.7f} {:.1f}</gx:coord>\n",
                                wrap_longitude(t.points[i].lon_deg), t.points[i].lat_deg,
                                t.points[i].alt_m);
        }
        if (whens.empty()) continue;
        s += fmt::format(
            "    <Placemark><name>{}</name><description>{}</description>"
            "<styleUrl>#track</styleUrl>\n      <gx:Track><altitudeMode>absolute</altitudeMode>\n"
            "{}{}      </gx:Track></Placemark>\n",
            xml_escape(t.name), xml_escape(t.description), whens, coords);
        continue;
      }
      const std::vector<GeoLine> pieces = split_antimeridian(t.points);
      if (pieces.empty()) continue;
      s += fmt::format(
          "    <Placemark><name>{}</name><description>{}</description>"
          "<styleUrl>#track</styleUrl><MultiGeometry>\n",
          xml_escape(t.name), xml_escape(t.description));
      for (const GeoLine& p : pieces)
        s += fmt::format(
            "      <LineString><altitudeMode>absolute</altitudeMode><coordinates>{}"
            "</coordinates></LineString>\n",
            kml_coords(p));
      s += "    </MultiGeometry></Placemark>\n";
    }
    s += "  </Folder>\n";
  }
  if (!e.places.empty()) {
    s += "  <Folder><name>Points</name>\n";
    for (const GeoPlace& p : e.places) {
      const bool ground = p.kind == "landing" || p.kind == "mean_landing" || p.kind == "launch";
      s += fmt::format(
          "    <Placemark><name>{}</name><description>{}</description>{}"
          "<styleUrl>#{}</styleUrl><Point><altitudeMode>{}</altitudeMode>"
          "<coordinates>{}</coordinates></Point></Placemark>\n",
          xml_escape(p.name), xml_escape(p.description),
          std::isfinite(p.time_unix)
              ? fmt::format("<TimeStamp><when>{}</when></TimeStamp>", iso8601(p.time_unix))
              : std::string(),
          p.kind == "event" ? "event" : xml_escape(p.kind), ground ? "clampToGround" : "absolute",
          kml_coord(p.where));
    }
    s += "  </Folder>\n";
  }
  if (!e.areas.empty()) {
    s += "  <Folder><name>Landing ellipses</name>\n";
    for (const GeoArea& a : e.areas) {
      const int k = std::clamp(static_cast<int>(std::lround(a.sigma)), 1, 3);
      s += fmt::format(
          "    <Placemark><name>{}</name><description>{}</description>"
          "<styleUrl>#ellipse{}</styleUrl><MultiGeometry>\n",
          xml_escape(a.name), xml_escape(a.description), k);
      for (const GeoLine& r : split_ring_antimeridian(a.ring))
        s += fmt::format(
            "      <Polygon><tessellate>1</tessellate><altitudeMode>clampToGround"
            "</altitudeMode><outerBoundaryIs><LinearRing><coordinates>{}"
            "</coordinates></LinearRing></outerBoundaryIs></Polygon>\n",
            kml_coords(r));
      s += "    </MultiGeometry></Placemark>\n";
    }
    s += "  </Folder>\n";
  }
  s += "</Document>\n</kml>\n";
  return s;
}

std::string to_geojson(const GeoExport& e) {
  nlohmann::json features = nlohmann::json::array();
  auto feature = [](nlohmann::json geometry, const std::string& name, const std::string& kind,
                    const std::string& description) {
    return nlohmann::json{
        {"type", "Feature"},
        {"geometry", std::move(geometry)},
        {"properties", {{"name", name}, {"kind", kind}, {"description", description}}}};
  };
  for (const GeoTrack& t : e.tracks) {
    const std::vector<GeoLine> pieces = split_antimeridian(t.points);
    if (pieces.empty()) continue;
    nlohmann::json lines = nlohmann::json::array();
    for (const GeoLine& p : pieces) {
      nlohmann::json line = nlohmann::json::array();
      for (const GeoVertex& v : p) line.push_back(json_coord(v));
      lines.push_back(std::move(line));
    }
    nlohmann::json g = lines.size() == 1
                           ? nlohmann::json{{"type", "LineString"}, {"coordinates", lines[0]}}
                           : nlohmann::json{{"type", "MultiLineString"}, {"coordinates", lines}};
    features.push_back(feature(std::move(g), t.name, "track", t.description));
  }
  for (const GeoPlace& p : e.places)
    features.push_back(feature({{"type", "Point"}, {"coordinates", json_coord(p.where)}}, p.name,
                               p.kind, p.description));
  for (const GeoArea& a : e.areas) {
    nlohmann::json polys = nlohmann::json::array();
    for (const GeoLine& r : split_ring_antimeridian(a.ring)) {
      nlohmann::json ring = nlohmann::json::array();
      for (const GeoVertex& v : r) {
        nlohmann::json c = json_coord(v);
        c.erase(2);  // 2-D polygons
        ring.push_back(std::move(c));
      }
      polys.push_back(nlohmann::json::array({std::move(ring)}));
    }
    if (polys.empty()) continue;
    nlohmann::json g = polys.size() == 1
                           ? nlohmann::json{{"type", "Polygon"}, {"coordinates", polys[0]}}
                           : nlohmann::json{{"type", "MultiPolygon"}, {"coordinates", polys}};
    nlohmann::json f = feature(std::move(g), a.name, "ellipse", a.description);
    f["properties"]["sigma"] = a.sigma;
    features.push_back(std::move(f));
  }
  const nlohmann::json doc{{"type", "FeatureCollection"},
                           {"name", e.title},
                           {"description", e.description},
                           {"features", std::move(features)}};
  return doc.dump() + "\n";
}

// Long function: one pass choosing and ordering the columns of every format version's groups.
std::string table_csv(const std::filesystem::path& file) {
  const H5InputFile f(file);
  const std::string type = check_export_input(f);
  const std::string group = type == "sabat-flight"     ? "trajectory"
                            : type == "sabat-ensemble" ? "members"
                                                       : "risks";
  require_group(f, type, group);
  // Columns: the group's 1-D datasets of the common length, time / id / launch time first.
  const std::string first = type == "sabat-flight"     ? "time"
                            : type == "sabat-ensemble" ? "id"
                                                       : "launch_time";
  const std::size_t n = f.shape(group + "/" + first).empty() ? 0 : f.shape(group + "/" + first)[0];
  std::vector<std::string> names = f.children(group);
  // Known columns in a fixed order (as `sabat fly --csv`), any others after them.
  static const std::vector<std::string> order = {"time",
                                                 "id",
                                                 "launch_time",
                                                 "rank",
                                                 "go",
                                                 "deciding_risk",
                                                 "latitude",
                                                 "longitude",
                                                 "altitude",
                                                 "v_east",
                                                 "v_north",
                                                 "v_up",
                                                 "gas_mass",
                                                 "gas_temperature",
                                                 "film_temperature",
                                                 "air_temperature",
                                                 "air_pressure",
                                                 "air_density",
                                                 "volume",
                                                 "cd",
                                                 "ballast",
                                                 "vented_gas",
                                                 "sun_elevation",
                                                 "status"};
  auto rank = [&](const std::string& s) {
    return static_cast<std::size_t>(std::find(order.begin(), order.end(), s) - order.begin());
  };
  std::stable_sort(names.begin(), names.end(),
                   [&](const std::string& x, const std::string& y) { return rank(x) < rank(y); });
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> cols;
  for (const std::string& name : names) {
    const std::string ds = group + "/" + name;
    if (name.starts_with("parameter_")) continue;  // per-parameter lists, not per-member
    // A dimension (format 2), or a coordinate variable other than the first column (format 3:
    // members/member repeats id, risks/candidate is the row number); risks/ranking is a
    // permutation of the rows, not a value per row.
    if (f.is_bare_dimension(ds) || (name != first && f.is_dimension_scale(ds))) continue;
    if (type == "sabat-window" && name == "ranking") continue;
    std::vector<std::size_t> dims;
    try {
      dims = f.shape(ds);
    } catch (const InputError&) {
      continue;  // a subgroup
    }
    if (dims.size() == 2 && name == "sampled" && dims[0] == n) {
      const std::vector<std::string> pn = f.strings(group + "/parameter_names");
      std::vector<std::string> pu = f.exists(group + "/parameter_units")
                                        ? f.strings(group + "/parameter_units")
                                        : std::vector<std::string>{};
      std::size_t rows = 0, ncols = 0;
      const std::vector<double> v = f.doubles_2d(ds, rows, ncols);
      for (std::size_t q = 0; q < ncols; ++q) {
        header.push_back("sampled." + column_name(q < pn.size() ? pn[q] : fmt::format("p{}", q),
                                                  q < pu.size() ? pu[q] : ""));
        std::vector<std::string> c;
        for (std::size_t i = 0; i < rows; ++i) c.push_back(csv_number(v[i * ncols + q]));
        cols.push_back(std::move(c));
      }
      continue;
    }
    if (dims.size() == 2 && name == "sampled")
      fail(f.path(), fmt::format("/{} has {} rows, expected {} (the length of /{}/{})", ds, dims[0],
                                 n, group, first));
    if (dims.size() != 1) continue;
    if (dims[0] != n)
      fail(f.path(), fmt::format("/{} has {} values, expected {} (the length of /{}/{})", ds,
                                 dims[0], n, group, first));
    std::vector<std::string> c;
    bool is_string = false;
    try {
      for (double x : f.doubles(ds)) c.push_back(csv_number(x));
    } catch (const InputError&) {
      is_string = true;
    }
    if (is_string) {
      c.clear();
      for (const std::string& s : f.strings(ds)) c.push_back(csv_field(s));
    }
    header.push_back(is_string ? name : column_name(name, units_of(f, ds)));
    cols.push_back(std::move(c));
  }
  std::string out;
  for (std::size_t k = 0; k < header.size(); ++k) out += (k ? "," : "") + csv_field(header[k]);
  out += '\n';
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < cols.size(); ++k) {
      if (k) out += ',';
      out += cols[k][i];
    }
    out += '\n';
  }
  return out;
}

}  // namespace sabat::io
