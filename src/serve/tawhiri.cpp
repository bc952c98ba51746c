// The Tawhiri-compatible prediction (include/sabat/serve/tawhiri.hpp).
#include "sabat/serve/tawhiri.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <numbers>
#include <set>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"

namespace sabat::serve {

namespace {

constexpr double kRadius_m = 6371009.0;  // Tawhiri's Earth radius (mean radius, IUGG)
constexpr double kRho0 = 1.225;          // [kg/m^3] sea-level density of the ISA
constexpr double kStep_s = 60.0;         // Tawhiri's solver step
constexpr double kDeg = std::numbers::pi / 180.0;

TawhiriError request_error(const std::string& text) {
  return TawhiriError("RequestException", 400, text);
}

const std::string* find(const std::map<std::string, std::string>& p, const std::string& name) {
  const auto it = p.find(name);
  return it == p.end() ? nullptr : &it->second;
}

double number(const std::map<std::string, std::string>& p, const std::string& name) {
  const std::string* v = find(p, name);
  if (!v) throw request_error(fmt::format("Parameter '{}' not provided in request.", name));
  const char* b = v->c_str();
  char* end = nullptr;
  const double x = std::strtod(b, &end);
  if (v->empty() || end != b + v->size() || !std::isfinite(x))
    throw request_error(fmt::format("Could not parse parameter '{}': '{}' is not a number.", name,
                                    quote_input(*v)));
  return x;
}

double time_param(const std::map<std::string, std::string>& p, const std::string& name) {
  const std::string* v = find(p, name);
  if (!v) throw request_error(fmt::format("Parameter '{}' not provided in request.", name));
  try {
    return parse_rfc3339(*v);
  } catch (const std::invalid_argument& e) {
    throw request_error(fmt::format("Could not parse parameter '{}': {}", name, e.what()));
  }
}

void check(bool ok, const std::string& name, double value, const std::string& bound) {
  if (!ok)
    throw request_error(fmt::format("Invalid value {} for parameter '{}': must be {}.",
                                    fmt::format("{}", value), name, bound));
}

struct State {
  double lat, lon, h;  // [deg] [deg] [m]
};

}  // namespace

double parse_rfc3339(const std::string& text) {
  // The offset (+HH:MM / -HH:MM) is split off; the rest is the UTC form
  // core/time.hpp reads.
  std::string s = text;
  double offset_s = 0.0;
  if (s.size() > 6) {
    const std::size_t k = s.size() - 6;
    const char c = s[k];
    if ((c == '+' || c == '-') && s[k + 3] == ':' && s.find('T') != std::string::npos) {
      const int hh = std::atoi(s.substr(k + 1, 2).c_str());
      const int mm = std::atoi(s.substr(k + 4, 2).c_str());
      if (hh > 23 || mm > 59)
        throw std::invalid_argument(fmt::format("'{}': bad UTC offset", quote_input(text)));
      offset_s = (c == '+' ? 1.0 : -1.0) * (hh * 3600.0 + mm * 60.0);
      s.resize(k);
    }
  }
  if (s.size() >= 11 && s[10] != 'T' && s[10] != 't')
    throw std::invalid_argument(
        fmt::format("'{}' is not an RFC 3339 date-time (YYYY-MM-DDTHH:MM:SS[.s](Z|+HH:MM))",
                    quote_input(text)));
  if (s.size() < 16)
    throw std::invalid_argument(
        fmt::format("'{}' is not an RFC 3339 date-time (YYYY-MM-DDTHH:MM:SS[.s](Z|+HH:MM))",
                    quote_input(text)));
  return parse_iso8601(s) - offset_s;
}

std::string format_rfc3339(double t_unix) {
  const double whole = std::floor(t_unix);
  const CivilTime c = civil_time(whole);
  const double frac = t_unix - whole;
  std::string out = fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:02d}", c.year, c.month, c.day,
                                c.hour, c.minute, static_cast<int>(std::lround(c.second)));
  const long us = std::lround(frac * 1e6);
  if (us > 0 && us < 1000000) {
    std::string f = fmt::format("{:06d}", us);
    while (!f.empty() && f.back() == '0') f.pop_back();
    out += "." + f;
  }
  return out + "Z";
}

TawhiriRequest parse_tawhiri_request(const std::map<std::string, std::string>& p,
                                     const TawhiriLimits& limits) {
  TawhiriRequest r;
  if (const std::string* v = find(p, "profile")) r.profile = *v;
  if (r.profile != "standard_profile" && r.profile != "float_profile" &&
      r.profile != "sabat_zero_pressure")
    throw request_error(fmt::format(
        "Unknown profile '{}': expected standard_profile, float_profile or sabat_zero_pressure.",
        quote_input(r.profile)));
  if (const std::string* v = find(p, "dataset")) {
    try {
      parse_rfc3339(*v);
    } catch (const std::invalid_argument& e) {
      throw request_error(fmt::format("Could not parse parameter 'dataset': {}", e.what()));
    }
    r.dataset = *v;
  }
  r.launch_latitude = number(p, "launch_latitude");
  check(r.launch_latitude >= -90.0 && r.launch_latitude <= 90.0, "launch_latitude",
        r.launch_latitude, "between -90.0 and 90.0");
  r.launch_longitude = number(p, "launch_longitude");
  check(r.launch_longitude >= -180.0 && r.launch_longitude < 360.0, "launch_longitude",
        r.launch_longitude, "between 0.0 and 360.0 (or -180.0 and 180.0)");
  if (r.launch_longitude < 0.0) r.launch_longitude += 360.0;
  r.launch_time_unix = time_param(p, "launch_datetime");
  if (find(p, "launch_altitude")) {
    r.launch_altitude = number(p, "launch_altitude");
    check(*r.launch_altitude >= -500.0 && *r.launch_altitude <= 10000.0, "launch_altitude",
          *r.launch_altitude, "between -500 and 10000 m");
  }
  const double h0 = r.launch_altitude.value_or(0.0);
  if (r.profile == "sabat_zero_pressure") {
    if (const std::string* v = find(p, "ensemble")) r.ensemble = *v;
    if (find(p, "members")) {
      const double m = number(p, "members");
      check(m >= 1 && m <= static_cast<double>(limits.max_members) && m == std::floor(m), "members",
            m, fmt::format("a whole number in [1, {}]", limits.max_members));
      r.members = static_cast<std::int64_t>(m);
    }
    return r;
  }
  r.ascent_rate = number(p, "ascent_rate");
  check(r.ascent_rate > 0.0 && r.ascent_rate <= 100.0, "ascent_rate", r.ascent_rate,
        "greater than 0.0 (and at most 100 m/s)");
  if (r.profile == "standard_profile") {
    r.burst_altitude = number(p, "burst_altitude");
    check(r.burst_altitude > h0 && r.burst_altitude <= 60000.0, "burst_altitude", r.burst_altitude,
          fmt::format("greater than the launch altitude {} m (and at most 60000 m)", h0));
    r.descent_rate = number(p, "descent_rate");
    check(r.descent_rate > 0.0 && r.descent_rate <= 100.0, "descent_rate", r.descent_rate,
          "greater than 0.0 (and at most 100 m/s)");
  } else {
    r.float_altitude = number(p, "float_altitude");
    check(r.float_altitude > h0 && r.float_altitude <= 60000.0, "float_altitude", r.float_altitude,
          fmt::format("greater than the launch altitude {} m (and at most 60000 m)", h0));
    r.stop_time_unix = time_param(p, "stop_datetime");
    if (!(r.stop_time_unix > r.launch_time_unix))
      throw request_error(
          "Invalid value for parameter 'stop_datetime': must be after the launch datetime.");
    if (r.stop_time_unix - r.launch_time_unix > limits.max_duration_s)
      throw request_error(fmt::format(
          "Invalid value for parameter 'stop_datetime': at most {} h after the launch datetime.",
          limits.max_duration_s / 3600.0));
  }
  return r;
}

// Long function: the stage integrator and its stop conditions, local lambdas over one request.
std::vector<TawhiriStage> predict_kinematic(const TawhiriRequest& r,
                                            std::shared_ptr<const atmosphere::GridDataset> grid,
                                            double max_time_offset_s, int member_number) {
  std::unique_ptr<atmosphere::GridAtmosphere> atm;
  try {
    atm = std::make_unique<atmosphere::GridAtmosphere>(std::move(grid), member_number,
                                                       r.launch_latitude, r.launch_longitude,
                                                       r.launch_time_unix, max_time_offset_s);
  } catch (const InputError& e) {
    throw request_error(fmt::format("The weather data does not cover this launch: {}", e.what()));
  }
  auto ground = [&](double lat, double lon, double t) {
    const double g = atm->surface_at(lat * kDeg, lon * kDeg, t).ground_m;
    return std::isfinite(g) ? g : 0.0;
  };
  // Derivatives of (lat, lon, h) for a vertical speed law.
  using VSpeed = std::function<double(double h, double rho)>;
  auto rate = [&](double t, const State& s, const VSpeed& vz) {
    const atmosphere::AirState a = atm->at(s.h, s.lat * kDeg, s.lon * kDeg, t);
    const double rr = kRadius_m + s.h;
    const double coslat = std::max(std::cos(s.lat * kDeg), 1e-6);
    return std::array<double, 3>{a.wind_n / rr / kDeg, a.wind_e / (rr * coslat) / kDeg,
                                 vz(s.h, a.rho)};
  };
  auto rk4 = [&](double t, const State& s, double dt, const VSpeed& vz) {
    auto add = [](const State& a, const std::array<double, 3>& k, double f) {
      return State{a.lat + f * k[0], a.lon + f * k[1], a.h + f * k[2]};
    };
    const auto k1 = rate(t, s, vz);
    const auto k2 = rate(t + dt / 2, add(s, k1, dt / 2), vz);
    const auto k3 = rate(t + dt / 2, add(s, k2, dt / 2), vz);
    const auto k4 = rate(t + dt, add(s, k3, dt), vz);
    State o{s.lat + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
            s.lon + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]),
            s.h + dt / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])};
    if (o.lat > 90.0) {  // over the pole
      o.lat = 180.0 - o.lat;
      o.lon += 180.0;
    } else if (o.lat < -90.0) {
      o.lat = -180.0 - o.lat;
      o.lon += 180.0;
    }
    o.lon = std::fmod(o.lon, 360.0);
    if (o.lon < 0.0) o.lon += 360.0;
    return o;
  };
  // One stage: steps of kStep_s until end(t, s) <= 0; the last step is cut
  // by the secant method on end() so that the stage ends on it.
  using End = std::function<double(double t, const State& s)>;
  const double max_t = r.launch_time_unix + 10.0 * 86400.0;
  auto stage = [&](const std::string& name, double& t, State& s, const VSpeed& vz, const End& end) {
    TawhiriStage st;
    st.stage = name;
    st.trajectory.push_back({t, s.lat, s.lon, s.h});
    double f0 = end(t, s);
    while (f0 > 0.0) {
      if (t > max_t)
        throw TawhiriError("PredictionException", 500,
                           fmt::format("The {} did not end within 10 days of the launch.", name));
      State n = rk4(t, s, kStep_s, vz);
      double f1 = end(t + kStep_s, n);
      double dt = kStep_s;
      if (f1 <= 0.0) {
        double lo = 0.0, flo = f0, hi = kStep_s, fhi = f1;
        for (int it = 0; it < 30 && hi - lo > 1e-3; ++it) {
          const double tm = std::clamp(lo + (hi - lo) * flo / (flo - fhi), lo + 1e-4 * (hi - lo),
                                       hi - 1e-4 * (hi - lo));
          const State m = rk4(t, s, tm, vz);
          const double fm = end(t + tm, m);
          if (fm > 0.0) {
            lo = tm;
            flo = fm;
          } else {
            hi = tm;
            fhi = fm;
          }
        }
        dt = hi;
        n = rk4(t, s, dt, vz);
      }
      t += dt;
      s = n;
      f0 = f1 <= 0.0 ? 0.0 : f1;
      st.trajectory.push_back({t, s.lat, s.lon, s.h});
    }
    return st;
  };

  double t = r.launch_time_unix;
  State s{r.launch_latitude, r.launch_longitude,
          r.launch_altitude.value_or(ground(r.launch_latitude, r.launch_longitude, t))};
  std::vector<TawhiriStage> out;
  const double up = r.ascent_rate;
  const VSpeed ascent = [up](double, double) { return up; };
  if (r.profile == "standard_profile") {
    const double burst = r.burst_altitude;
    if (!(burst > s.h))
      throw request_error(
          fmt::format("Invalid value {} for parameter 'burst_altitude': must be greater than the "
                      "launch altitude {} m.",
                      burst, s.h));
    out.push_back(
        stage("ascent", t, s, ascent, [burst](double, const State& q) { return burst - q.h; }));
    const double down = r.descent_rate;
    const VSpeed descent = [down](double, double rho) {
      return -down * std::sqrt(kRho0 / std::max(rho, 1e-6));
    };
    out.push_back(stage("descent", t, s, descent,
                        [&](double tq, const State& q) { return q.h - ground(q.lat, q.lon, tq); }));
  } else {
    const double top = r.float_altitude;
    if (!(top > s.h))
      throw request_error(
          fmt::format("Invalid value {} for parameter 'float_altitude': must be greater than the "
                      "launch altitude {} m.",
                      top, s.h));
    out.push_back(
        stage("ascent", t, s, ascent, [top](double, const State& q) { return top - q.h; }));
    const double stop = r.stop_time_unix;
    out.push_back(stage(
        "float", t, s, [](double, double) { return 0.0; },
        [stop](double tq, const State&) { return stop - tq; }));
  }
  return out;
}

nlohmann::json tawhiri_request_json(const TawhiriRequest& r, const std::string& dataset) {
  nlohmann::json j = {{"profile", r.profile},
                      {"dataset", dataset},
                      {"launch_latitude", r.launch_latitude},
                      {"launch_longitude", r.launch_longitude},
                      {"launch_datetime", format_rfc3339(r.launch_time_unix)},
                      {"version", 1}};
  if (r.launch_altitude) j["launch_altitude"] = *r.launch_altitude;
  if (r.profile == "standard_profile") {
    j["ascent_rate"] = r.ascent_rate;
    j["burst_altitude"] = r.burst_altitude;
    j["descent_rate"] = r.descent_rate;
  } else if (r.profile == "float_profile") {
    j["ascent_rate"] = r.ascent_rate;
    j["float_altitude"] = r.float_altitude;
    j["stop_datetime"] = format_rfc3339(r.stop_time_unix);
  } else {
    j["ensemble"] = r.ensemble;
    if (r.members > 0) j["members"] = r.members;
  }
  return j;
}

nlohmann::json tawhiri_prediction_json(const std::vector<TawhiriStage>& stages) {
  nlohmann::json out = nlohmann::json::array();
  for (const TawhiriStage& s : stages) {
    nlohmann::json tr = nlohmann::json::array();
    for (const TawhiriPoint& p : s.trajectory)
      tr.push_back({{"altitude", p.altitude},
                    {"datetime", format_rfc3339(p.t_unix)},
                    {"latitude", p.latitude},
                    {"longitude", p.longitude}});
    out.push_back({{"stage", s.stage}, {"trajectory", std::move(tr)}});
  }
  return out;
}

nlohmann::json tawhiri_metadata_json(double start_unix, double complete_unix) {
  return {{"start_datetime", format_rfc3339(start_unix)},
          {"complete_datetime", format_rfc3339(complete_unix)}};
}

nlohmann::json tawhiri_error_json(const TawhiriError& e, double start_unix, double complete_unix) {
  return {{"error", {{"type", e.type()}, {"description", e.what()}}},
          {"metadata", tawhiri_metadata_json(start_unix, complete_unix)}};
}

}  // namespace sabat::serve
