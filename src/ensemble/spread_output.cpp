#include "spread_output.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "sabat/atmosphere/blend.hpp"

namespace sabat::ensemble {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string units_of(const std::string& key) {
  if (key.ends_with("_m")) return "m^2";
  if (key.ends_with("_s")) return "s^2";
  if (key.ends_with("_km")) return "km^2";
  return "1";
}

void write_split(const io::H5Location& g, const VarianceSplit& v, const std::string& u) {
  g.write_scalar("n", static_cast<double>(v.n), "1", "members with a value");
  g.write_scalar("groups", static_cast<double>(v.groups), "1", "weather draws among them");
  g.write_scalar("min_group_size", static_cast<double>(v.min_group), "1",
                 "fewest members of one weather draw");
  g.write_scalar("max_group_size", static_cast<double>(v.max_group), "1",
                 "most members of one weather draw");
  g.write_scalar("total_variance", v.total, u, "sample variance (divisor n - 1)");
  g.write_scalar("weather_variance", v.weather, u,
                 "between weather draws, unbiased (MS_b - MS_w) / n0; may be < 0");
  g.write_scalar("physics_variance", v.physics, u,
                 "within weather draws, unbiased pooled SS_w / (n - groups)");
  g.write_scalar("weather_fraction", v.weather_fraction, "1",
                 "max(weather, 0) / (max(weather, 0) + physics)");
  g.write_scalar("between_plain", v.between_plain, u,
                 "SS_b / n (law of total variance on the sample; holds the physics noise of the "
                 "draw means)");
  g.write_scalar("within_plain", v.within_plain, u,
                 "SS_w / n; between_plain + within_plain = (n - 1) / n total_variance");
  g.write_scalar("weather_relative_se", v.weather_relative_se, "1",
                 "about sqrt(2 / (groups - 1)): relative standard error of weather_variance");
  g.attribute("caveat", split_caveat(v));
}

void write_position(const io::H5Location& g, const PositionSplit& p) {
  g.write_scalar("n", static_cast<double>(p.east.n), "1", "members with a position");
  g.write_scalar("groups", static_cast<double>(p.east.groups), "1", "weather draws among them");
  g.write_scalar("total_km2", p.total_km2, "km^2",
                 "mean squared distance from the mean point (divisor n - 1)");
  g.write_scalar("weather_km2", p.weather_km2, "km^2", "weather part (east + north, unbiased)");
  g.write_scalar("physics_km2", p.physics_km2, "km^2", "physics part (east + north, unbiased)");
  g.write_scalar("weather_fraction", p.weather_fraction, "1",
                 "max(weather, 0) / (max(weather, 0) + physics)");
  g.write_scalar("ellipse_area_km2", p.ellipse_area_km2, "km^2",
                 "1-sigma ellipse area pi sqrt(det C), everything sampled (k sigma: k^2 times)");
  g.write_scalar("ellipse_area_weather_fixed_km2", p.ellipse_area_weather_fixed_km2, "km^2",
                 "1-sigma ellipse area of the pooled within-draw covariance (the weather fixed)");
  write_split(g.group("east"), p.east, "km^2");
  write_split(g.group("north"), p.north, "km^2");
  g.attribute("caveat", split_caveat(p.east));
}

std::string pct(double f) {
  return std::isfinite(f) ? fmt::format("{:.0f} %", 100.0 * f) : std::string("-");
}
}  // namespace

namespace {
struct Blends {
  std::vector<const atmosphere::BlendedAtmosphere*> of_date;
  std::size_t kmax = 1;
};
Blends blends_of(const PreparedEnsemble& p) {
  Blends b;
  for (const auto& a : p.atmospheres) {
    b.of_date.push_back(dynamic_cast<const atmosphere::BlendedAtmosphere*>(a.get()));
    if (b.of_date.back()) b.kmax = std::max(b.kmax, b.of_date.back()->size());
  }
  return b;
}
}  // namespace

void write_blend_dates(const io::H5Location& soundings, const PreparedEnsemble& p) {
  if (!p.config.flight.atmosphere.blend_in_time) return;
  const Blends bl = blends_of(p);
  const auto& blends = bl.of_date;
  const std::size_t kmax = bl.kmax;
  std::vector<std::int64_t> count;
  std::vector<double> times;
  std::vector<std::string> files, notes;
  for (const auto* b : blends) {
    const std::vector<atmosphere::SoundingUse> u =
        b ? b->soundings() : std::vector<atmosphere::SoundingUse>{};
    count.push_back(static_cast<std::int64_t>(u.size()));
    for (std::size_t k = 0; k < kmax; ++k) {
      times.push_back(k < u.size() ? u[k].time_unix : kNaN);
      files.push_back(k < u.size() ? u[k].file : std::string());
    }
    std::string n;
    if (b)
      for (const std::string& x : b->notes()) n += (n.empty() ? "" : "; ") + x;
    notes.push_back(n);
  }
  soundings.write("blend_count", count, "1", "soundings each date blends in time (1: held alone)",
                  {"date"});
  soundings.write_2d(
      "blend_time_unix", times, blends.size(), kmax, "seconds since 1970-01-01T00:00:00Z",
      "nominal time (UTC) of each blended sounding [date][blend], NaN padded", {"date", "blend"});
  soundings.write("blend_file", files,
                  "file of each blended sounding, row-major [date][blend] (blend_count per "
                  "date), empty padded",
                  {"date_blend"});
  soundings.write("blend_note", notes, "why a date's blend ends early (a gap, a missing file)",
                  {"date"});
}

void write_blend_weights(const io::H5Location& members, const PreparedEnsemble& p,
                         const EnsembleRun& r) {
  if (!p.config.flight.atmosphere.blend_in_time) return;
  const Blends bl = blends_of(p);
  const auto& blends = bl.of_date;
  const std::size_t kmax = bl.kmax;
  std::vector<double> w;
  for (const MemberRecord& m : r.members) {
    const auto* b = m.date_index >= 0 && static_cast<std::size_t>(m.date_index) < blends.size()
                        ? blends[static_cast<std::size_t>(m.date_index)]
                        : nullptr;
    const std::vector<double> x = b && std::isfinite(m.launch_time_unix)
                                      ? b->weights(m.launch_time_unix)
                                      : std::vector<double>{};
    for (std::size_t k = 0; k < kmax; ++k) w.push_back(k < x.size() ? x[k] : kNaN);
  }
  members.write_2d("sounding_weights_at_launch", w, r.members.size(), kmax, "1",
                   "weight of each of the date's blended soundings (/soundings/blend_*) at the "
                   "member's launch [member][blend]; linear in time along the flight",
                   {"member", "blend"});
}

void write_spread_split(const io::H5Location& file, const EnsembleStatistics& s) {
  const io::H5Group g = file.group("spread_split");
  g.attribute("grouped_by",
              std::string("the weather draw: the sounding date (members/sounding_index)"));
  g.attribute("method", std::string("law of total variance, one-way random-effects estimators "
                                    "(docs/output-ensemble.md, spread_split.hpp)"));
  g.write("quantities", s.split_names, "the scalar outputs split (subgroups of the same name)",
          {"quantity"});
  for (std::size_t k = 0; k < s.split_names.size(); ++k)
    write_split(g.group(s.split_names[k]), s.split[k], units_of(s.split_names[k]));
  write_position(g.group("landing_position"), s.landing_split);
  write_position(g.group("final_position"), s.final_split);
}

std::string spread_split_report(const EnsembleStatistics& s) {
  std::string out;
  const std::size_t G = s.landing_split.east.groups > 0 ? s.landing_split.east.groups
                                                        : (s.split.empty() ? 0 : s.split[0].groups);
  out += fmt::format(
      "spread from the weather (between {} sounding date(s)) vs the physics (within), unbiased:\n",
      G);
  out += fmt::format("  {:<26} {:>14} {:>14} {:>14} {:>8}\n", "quantity", "total sigma",
                     "weather sigma", "physics sigma", "weather");
  auto sd = [](double v, double scale, const char* unit) {
    if (!std::isfinite(v)) return std::string("-");
    return fmt::format("{:.2f} {}", std::copysign(std::sqrt(std::abs(v)), v) / scale, unit);
  };
  for (std::size_t k = 0; k < s.split_names.size(); ++k) {
    const VarianceSplit& v = s.split[k];
    const std::string& key = s.split_names[k];
    const double sc = key.ends_with("_s") ? 3600.0 : key.ends_with("_m") ? 1000.0 : 1.0;
    const char* unit = key.ends_with("_s") ? "h" : "km";
    out += fmt::format("  {:<26} {:>14} {:>14} {:>14} {:>8}\n", key, sd(v.total, sc, unit),
                       sd(v.weather, sc, unit), sd(v.physics, sc, unit), pct(v.weather_fraction));
  }
  for (const auto& [name, p] :
       {std::pair<const char*, const PositionSplit&>{"landing position", s.landing_split},
        {"final position", s.final_split}}) {
    if (p.east.n < 2) continue;
    out += fmt::format("  {:<26} {:>14} {:>14} {:>14} {:>8}\n", name, sd(p.total_km2, 1.0, "km"),
                       sd(p.weather_km2, 1.0, "km"), sd(p.physics_km2, 1.0, "km"),
                       pct(p.weather_fraction));
    out += fmt::format(
        "    1-sigma ellipse {:.0f} km^2 with everything sampled, {:.0f} km^2 with "
        "the weather fixed\n",
        p.ellipse_area_km2, p.ellipse_area_weather_fixed_km2);
  }
  out +=
      "  (position sigma: root mean squared distance from the mean point; a negative weather\n"
      "   variance prints as a negative sigma)\n";
  const VarianceSplit& ref = s.split.empty() ? s.landing_split.east : s.split[0];
  const std::string cav = split_caveat(ref);
  if (!cav.empty()) out += "  caveat: " + cav + "\n";
  return out;
}

}  // namespace sabat::ensemble
