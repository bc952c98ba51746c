// One zero-pressure balloon flight. See include/sabat/flight/flight.hpp and
// docs/physics.md for the model. The pieces:
//   dynamics.hpp    the equations of motion (BalloonRhs: state -> derivative,
//                   plus the diagnostics that the trajectory records)
//   integrator.hpp  DP5(4) with error control, RK4, cubic Hermite dense
//                   output, Illinois root finding: generic, no balloon in it
//   events.hpp      the event functions and the schedule of timed actions
//   state.hpp       FlightState: everything that changes during the flight
//   this file       the loop over steps (FlightRunner::run) and its named
//                   pieces: launch, advance, locate_events, record,
//                   note_markers, commit, apply_actions, summarize
#include "sabat/flight/flight.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "sabat/atmosphere/blend.hpp"
#include "sabat/atmosphere/grid.hpp"
#include "sabat/atmosphere/profile.hpp"
#include "sabat/atmosphere/readers.hpp"
#include "sabat/atmosphere/station.hpp"
#include "sabat/atmosphere/us76.hpp"
#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/flight/dynamics.hpp"
#include "sabat/flight/events.hpp"
#include "sabat/flight/integrator.hpp"
#include "sabat/flight/sounding_checks.hpp"
#include "sabat/flight/state.hpp"
#include "sabat/flight/stepper.hpp"
#include "sabat/physics/drag.hpp"
#include "sabat/physics/geometry.hpp"
#include "sabat/physics/properties.hpp"

namespace sabat::flight {

namespace c = sabat::constants;

std::string_view to_string(FlightStatus s) {
  return enum_name(kFlightStatuses, s);
}

std::string_view to_string(FlightEventKind k) {
  return enum_name(kFlightEventKinds, k);
}

std::unique_ptr<atmosphere::Atmosphere> make_blended_atmosphere(const FlightConfig& config) {
  const AtmosphereConfig& a = config.atmosphere;
  // Every timed sounding of the files, in time order; one per nominal time
  // (the first file that has it: sounding_file, then blend_files in order).
  std::vector<atmosphere::SoundingIndexEntry> all;
  std::vector<std::filesystem::path> files{a.sounding_file};
  files.insert(files.end(), a.blend_files.begin(), a.blend_files.end());
  for (const auto& f : files)
    for (auto& e : atmosphere::index_sounding_file(f))
      if (std::isfinite(e.time_unix)) all.push_back(std::move(e));
  std::stable_sort(all.begin(), all.end(),
                   [](const auto& x, const auto& y) { return x.time_unix < y.time_unix; });
  all.erase(std::unique(all.begin(), all.end(),
                        [](const auto& x, const auto& y) { return x.time_unix == y.time_unix; }),
            all.end());
  std::vector<double> times;
  for (const auto& e : all) times.push_back(e.time_unix);
  const double gap = a.blend_max_gap_h * 3600.0;
  const double t_end = config.launch.time_unix + config.termination.max_flight_time_s;
  const std::string what = fmt::format("[atmosphere] blend_in_time ({})", a.sounding_file.string());
  atmosphere::BlendChoice c;
  if (std::isfinite(a.sounding_time_unix)) {
    // The named sounding starts the blend (nearest within 12 h, as without blending).
    const atmosphere::Sounding s =
        atmosphere::read_sounding_at(a.sounding_file, a.sounding_time_unix, 12.0 * 3600.0);
    const auto it = std::lower_bound(times.begin(), times.end(), s.time_unix);
    if (it == times.end() || *it != s.time_unix)
      throw InputError(
          fmt::format("{}: the sounding of {} has no nominal time in the index", what, s.source));
    c = atmosphere::extend_blend(times, static_cast<std::size_t>(it - times.begin()), t_end, gap);
  } else {
    c = atmosphere::choose_blend(times, config.launch.time_unix, t_end, gap, what);
  }
  std::vector<std::shared_ptr<const atmosphere::SoundingProfile>> profiles;
  for (std::size_t i = c.first; i <= c.last; ++i) {
    profiles.push_back(make_sounding_profile(
        config, atmosphere::read_sounding_at(all[i].file, all[i].time_unix, 1.0)));
  }
  std::vector<std::string> notes;
  if (!c.note.empty()) notes.push_back(c.note);
  return std::make_unique<atmosphere::BlendedAtmosphere>(std::move(profiles),
                                                         config.launch.time_unix, std::move(notes));
}

std::unique_ptr<atmosphere::Atmosphere> make_atmosphere(const FlightConfig& config) {
  if (config.atmosphere.model == AtmosphereModel::Grid) {
    const AtmosphereConfig& a = config.atmosphere;
    atmosphere::GridOptions o;
    o.files = a.grid_files;
    o.lat_min = a.grid_region[0];
    o.lat_max = a.grid_region[1];
    o.lon_min = a.grid_region[2];
    o.lon_max = a.grid_region[3];
    o.max_bytes = a.grid_max_bytes;
    o.window_slabs = a.grid_window_slabs;
    return std::make_unique<atmosphere::GridAtmosphere>(
        atmosphere::load_grid_cached(o), a.grid_member, config.launch.latitude_deg,
        config.launch.longitude_deg, config.launch.time_unix, a.grid_max_time_offset_s,
        a.above_top);
  }
  if (config.atmosphere.model == AtmosphereModel::US76) {
    return std::make_unique<atmosphere::StandardAtmosphere>(config.atmosphere.wind_e_mps,
                                                            config.atmosphere.wind_n_mps);
  }
  const double t = std::isfinite(config.atmosphere.sounding_time_unix)
                       ? config.atmosphere.sounding_time_unix
                       : config.launch.time_unix;
  if (config.atmosphere.blend_in_time) return make_blended_atmosphere(config);
  return make_sounding_profile(
      config, atmosphere::read_sounding_at(config.atmosphere.sounding_file, t, 12.0 * 3600.0));
}

namespace {

using State = FlightVector;

//! One step of the loop: the integrator's step with its dense output, the
//! part of it that is kept (up to the first action event) and the events
//! found in it.
struct Step {
  double h_try = 0.0;     //!< [s] the integrator's step
  StepResult<State> sr;   //!< its end point and error
  DenseStep<State> full;  //!< dense output over [t, t + h_try] (markers are located on it)
  int rejected = 0;       //!< attempts rejected before h_try was accepted
  double t1 = 0.0;        //!< [s] end of the kept part
  State y1, f1;           //!< state and derivative at t1
  Diagnostics d1;         //!< diagnostics at t1
  EventList armed;        //!< the events armed during the step
  int action = -1;        //!< index in armed of the earliest action event, or -1
  double t_action = std::numeric_limits<double>::infinity();
  std::array<std::pair<double, int>, 4> markers{};  //!< (time, index in armed)
  std::size_t n_markers = 0;
};

class FlightRunner {
 public:
  FlightRunner(const FlightConfig& cfg, const atmosphere::Atmosphere& atm,
               const SimulationOptions& opt)
      : cfg_(cfg),
        atm_(atm),
        opt_(opt),
        ic_(cfg.integrator),
        stepper_(cfg.integrator),
        step_angles_(std::isfinite(cfg.termination.cutdown_distance_km)) {}

  FlightResult run();

 private:
  //! The gas at launch and the balloon's geometry it fills.
  struct LaunchGas {
    double m_gas = 0.0;  //!< [kg]
    double T_gas = 0.0;  //!< [K]
    physics::Geometry geometry;
  };
  FlightState launch();
  void check_launch_site(FlightState& s, double h0, double t_launch, const std::string& src) const;
  LaunchGas launch_gas(FlightState& s, const atmosphere::AirState& air0,
                       const std::string& src) const;
  void set_error_norm();
  bool advance(FlightState& s, Step& step);
  void locate_events(FlightState& s, Step& step);
  void record(FlightState& s, const Step& step);
  void note_markers(FlightState& s, const Step& step);
  void commit(FlightState& s, const Step& step);
  void apply_actions(FlightState& s, const Step& step);
  bool apply_event(FlightState& s, const Step& step, bool& cut);
  bool apply_schedule(FlightState& s, bool& cut);
  bool apply_unlock(FlightState& s);
  void cut_down(FlightState& s);
  FlightResult summarize(FlightState& s);

  void fail(FlightState& s, const std::string& why) const;
  void sample(FlightState& s, double t, const State& y) const;
  void add_event(FlightState& s, FlightEventKind kind, double t, const State& y,
                 double value = 0.0) const;
  Diagnostics diagnose(const FlightState& s, double t, const State& y) const {
    Diagnostics d;
    (void)(*rhs_)(t, y, s.modes, &d);
    return d;
  }
  bool adaptive() const { return stepper_.adaptive(); }

  const FlightConfig& cfg_;
  const atmosphere::Atmosphere& atm_;
  const SimulationOptions& opt_;
  const IntegratorConfig& ic_;
  Stepper stepper_;  //!< the step control (stepper.hpp)
  // The step-end diagnostics (s.d, Step::d1) carry latitude and longitude
  // only for the event that reads them (the cut-down distance); their two
  // atan2 calls on every step are saved otherwise. Samples, events and the
  // summary convert the position themselves.
  const bool step_angles_;
  std::unique_ptr<BalloonRhs> rhs_;
  std::vector<ScheduledAction> schedule_;
  ErrorNorm<State> norm_;
  double t_end_ = 0.0;
};

// The flight: launch, then steps until the flight ends, then the summary.
FlightResult FlightRunner::run() {
  FlightState s = launch();
  while (!s.ended) {
    Step step;
    try {
      if (!advance(s, step)) break;  // one accepted step of the integrator, or a failure
      locate_events(s, step);        // crossings inside it; truncated at the first action event
      record(s, step);               // trajectory samples and running statistics over the step
      note_markers(s, step);         // ceiling, float end: reported, the state does not change
      commit(s, step);               // the flight moves to the end of the step
      apply_actions(s, step);        // the action event, the schedule, cut-down, time limit
      if (opt_.abandon && opt_.record_trajectory && !s.ended &&
          s.result.trajectory.size() != s.abandon_checked) {
        s.abandon_checked = s.result.trajectory.size();
        if (opt_.abandon(s.result.trajectory)) s.ended = true;  // the caller needs no more
      }
    } catch (const NumericalError& e) {
      // A non-finite trial state met the atmosphere (a NaN position or
      // time): the flight ends here as a numerical failure, as a non-finite
      // step result does.
      fail(s, e.what());
      break;
    }
  }
  return summarize(s);
}

// Validates the configuration, builds the right-hand side, the initial state
// at the launch site and the schedule.
FlightState FlightRunner::launch() {
  cfg_.validate();
  FlightState s;
  const double t_launch = cfg_.launch.time_unix;
  s.lat0_deg = cfg_.launch.latitude_deg;
  s.lon0_deg = cfg_.launch.longitude_deg;
  s.ground_m = std::isfinite(cfg_.launch.ground_elevation_m) ? cfg_.launch.ground_elevation_m
                                                             : cfg_.launch.elevation_m;
  const double h0 = cfg_.launch.elevation_m;
  const std::string src = cfg_.source.empty() ? std::string("flight") : cfg_.source.string();
  check_launch_site(s, h0, t_launch, src);
  const atmosphere::AirState air0 =
      atm_.at(h0, s.lat0_deg * c::kDegToRad, s.lon0_deg * c::kDegToRad, t_launch);
  const LaunchGas gas = launch_gas(s, air0, src);
  const double T_ground = std::isfinite(cfg_.thermal.ground_temperature)
                              ? cfg_.thermal.ground_temperature
                              : atm_.surface_temperature();
  rhs_ = std::make_unique<BalloonRhs>(cfg_, atm_, t_launch, gas.geometry.A_top, T_ground,
                                      cfg_.termination.descent_mass_kg);

  // Initial state: at the launch site, moving with the surface wind.
  Eigen::Matrix3d M0;
  s.y = State::Zero();
  s.y.segment<3>(kRx) = rhs_->geo().forward(s.lat0_deg, s.lon0_deg, h0, &M0);
  s.y.segment<3>(kVx) = M0 * Eigen::Vector3d(air0.wind_e, air0.wind_n, 0.0);
  s.y[kGas] = gas.m_gas;
  s.y[kTgas] = gas.T_gas;
  s.y[kTfilm] = air0.T + cfg_.gas.film_temperature_offset_K;
  s.y[kBallast] = cfg_.ballast.mass_kg;
  if (cfg_.ballast.rules.size() > s.modes.ballast_active.size())
    throw InputError(
        fmt::format("{}: at most {} ballast rules", src, s.modes.ballast_active.size()));

  schedule_ = make_schedule(cfg_);
  t_end_ = cfg_.termination.max_flight_time_s;
  set_error_norm();
  if (opt_.record_trajectory)
    s.result.trajectory.reserve(static_cast<std::size_t>(t_end_ / ic_.output_interval_s) + 8);

  add_event(s, FlightEventKind::Launch, 0.0, s.y);
  s.t = 0.0;
  s.f = (*rhs_)(s.t, s.y, s.modes);
  s.ceiling_state = s.y;
  s.d = diagnose(s, s.t, s.y);
  return s;
}

// The launch site against the ground and the weather model's terrain.
void FlightRunner::check_launch_site(FlightState& s, double h0, double t_launch,
                                     const std::string& src) const {
  // The ground is one flat level for the whole flight, the launch site's
  // included: a launch site below it would start the flight underground, so
  // that the balloon would never cross the ground from above before it rose
  // through it (with a cut-down before that, it would never land).
  if (h0 < s.ground_m) {
    throw InputError(fmt::format(
        "{}: launch.elevation_m = {} is below launch.ground_elevation_m = {}: the launch site "
        "must be on or above the ground used for landing detection (leave ground_elevation_m "
        "unset for the launch elevation)",
        src, h0, s.ground_m));
  }
  // The weather model's terrain at the launch site (gridded weather with an
  // orography). A launch site far below it is a wrong file, region or site;
  // a little below it is the model's smoothed terrain (a cell's mean over a
  // valley and its ridges): the flight starts where the balloon really is
  // and lands on the model terrain once it has risen above it.
  if (atm_.has_surface_fields()) {
    const double terrain =
        atm_.surface_at(s.lat0_deg * c::kDegToRad, s.lon0_deg * c::kDegToRad, t_launch).ground_m;
    if (std::isfinite(terrain) && h0 < terrain) {
      const double below = terrain - h0;
      if (below > cfg_.atmosphere.max_below_terrain_m)
        throw InputError(fmt::format(
            "{}: launch.elevation_m = {:g} is {:.0f} m below the weather model's terrain at the "
            "launch site ({:.0f} m, from {}): beyond atmosphere.max_below_terrain_m = {:g} "
            "(expected a launch site near the model terrain: is it the right weather file, "
            "region and launch site?)",
            src, h0, below, terrain, atm_.describe(), cfg_.atmosphere.max_below_terrain_m));
      s.result.summary.launch_below_terrain_m = below;
      s.above_terrain = false;
    }
  }
}

// The gas at launch (it must not overfill the balloon and must lift it) and
// the launch drag, into the summary.
FlightRunner::LaunchGas FlightRunner::launch_gas(FlightState& s, const atmosphere::AirState& air0,
                                                 const std::string& src) const {
  FlightSummary& sum = s.result.summary;
  LaunchGas gas;
  gas.m_gas = cfg_.launch_gas_mass_kg(air0.T, air0.p);
  gas.T_gas = air0.T + cfg_.gas.temperature_offset_K;
  const double V0 = gas.m_gas * c::kRHelium * gas.T_gas / air0.p;
  if (V0 >= cfg_.balloon.volume_m3) {
    throw InputError(fmt::format(
        "{}: the launch gas ({:.1f} kg, {:.0f} m^3 at the ground) overfills balloon.volume_m3 = {}",
        src, gas.m_gas, V0, cfg_.balloon.volume_m3));
  }
  const double m_gross0 = cfg_.gross_mass_kg();
  const double free_lift_kg = air0.rho * V0 - gas.m_gas - m_gross0;
  if (!(free_lift_kg > 0.0)) {
    throw InputError(fmt::format(
        "{}: free lift at launch is {:.1f} kg (gas {:.1f} kg, gross {:.1f} kg): must be > 0", src,
        free_lift_kg, gas.m_gas, m_gross0));
  }
  sum.launch_gas_mass_kg = gas.m_gas;
  sum.free_lift = free_lift_kg / m_gross0;
  gas.geometry = physics::balloon_geometry(V0, cfg_.balloon.geometry);
  const physics::LaunchDrag ld = physics::launch_drag(cfg_.drag, free_lift_kg * air0.g, air0.rho,
                                                      physics::air_properties(air0.T).mu, air0.g,
                                                      gas.geometry.A_top, gas.geometry.d);
  sum.launch_cd = ld.cd;
  sum.launch_ascent_speed_mps = ld.u_mps;
  return gas;
}

// Absolute tolerance per component (see docs/flight-file.md); the ECEF
// position has an absolute error only (|r| ~ 6.4e6 m).
void FlightRunner::set_error_norm() {
  norm_.atol = state_scale() * ic_.atol_scale;
  norm_.components = kStateSize - 1;  // the sink filter's atol is infinite: left out
  norm_.rtol.setConstant(ic_.rtol);
  norm_.rtol.segment<3>(kRx).setZero();
}

void FlightRunner::fail(FlightState& s, const std::string& why) const {
  s.result.summary.status = FlightStatus::NumericalFailure;
  s.result.summary.message = fmt::format("at t = {:.1f} s: {}", s.t, why);
  s.ended = true;
}

// One accepted step from s.t towards the next hard stop (a scheduled action
// or the end): DP5 with error control, or RK4 on its grid t = grid_t0 + n dt.
// False (and the flight ended as a numerical failure) when no step could be
// made.
bool FlightRunner::advance(FlightState& s, Step& step) {
  if (s.result.summary.steps >= ic_.max_steps) {
    fail(s, fmt::format("more than integrator.max_steps = {} steps", ic_.max_steps));
    return false;
  }
  double t_stop = t_end_;
  if (s.next_scheduled < schedule_.size())
    t_stop = std::min(t_stop, schedule_[s.next_scheduled].t_s);
  for (const double u : s.ballast_unlock_s)  // a stopped sink-rate rule is free again
    if (u > s.t) t_stop = std::min(t_stop, u);
  double h_try = stepper_.trial_step(s.t, t_stop);

  const Modes& modes = s.modes;
  auto stage = [&](double t, const State& y) { return (*rhs_)(t, y, modes); };
  auto last = [&](double t, const State& y) {
    return (*rhs_)(t, y, modes, &step.d1, step_angles_);
  };
  if (h_try > 0.0) {
    if (adaptive()) {
      const AdaptiveStep<State> a =
          dp5_adaptive_step(stage, last, s.t, s.y, s.f, h_try, norm_, stepper_.control());
      if (!a.accepted) {
        fail(s, "step size underflow");
        return false;
      }
      step.sr = a.step;
      step.rejected = a.rejected;
      h_try = a.h;
    } else {
      step.sr = rk4_step(stage, last, s.t, s.y, s.f, h_try);
    }
    if (!step.sr.y1.allFinite()) {
      fail(s, "non-finite state");
      return false;
    }
  } else {  // a zero-length step onto a hard stop
    step.sr.y1 = s.y;
    step.sr.f1 = s.f;
    step.sr.err = 0.0;
    step.d1 = s.d;
  }
  step.h_try = h_try;
  step.full = {s.t, h_try, s.y, s.f, step.sr.y1, step.sr.f1};
  step.t1 = s.t + h_try;
  step.y1 = step.sr.y1;
  step.f1 = step.sr.f1;
  return true;
}

// The earliest crossing of each armed event function inside the step,
// located on the dense output to 1 ms. The step is truncated at the
// earliest action event; markers are kept for note_markers.
void FlightRunner::locate_events(FlightState& s, Step& step) {
  step.armed = armed_events(cfg_, s);
  const DenseStep<State>& ds = step.full;
  for (std::size_t k = 0; k < step.armed.size(); ++k) {
    const EventFn& e = step.armed[k];
    const double g0 = event_value(e, cfg_, s, s.y, s.d);
    const double g1 = event_value(e, cfg_, s, step.y1, step.d1);
    if (!(g0 > 0.0 && g1 <= 0.0)) continue;
    // The event functions read position, velocity and V_free only.
    const bool volume = e.kind == EventKind::FullInflation;
    auto g = [&](double theta) {
      const State ym = ds.at(theta);
      return event_value(e, cfg_, s, ym, rhs_->kinematics(s.t + theta * ds.h, ym, s.modes, volume));
    };
    const double te = s.t + locate_crossing(g, g0, g1, ds.h, 1e-3) * ds.h;
    if (e.action) {
      if (te < step.t_action) {
        step.t_action = te;
        step.action = static_cast<int>(k);
      }
    } else if (step.n_markers < step.markers.size()) {
      step.markers[step.n_markers++] = {te, static_cast<int>(k)};
    }
  }
  if (step.action >= 0 && step.t_action < step.t1) {
    const double theta = (step.t_action - s.t) / ds.h;
    step.y1 = ds.at(theta);
    step.t1 = step.t_action;
    step.f1 = (*rhs_)(step.t1, step.y1, s.modes, &step.d1, step_angles_);
  }
}

// Trajectory samples at t = n output_interval_s inside the kept step, and
// the running statistics (ceiling, ascent speed, float altitude) over it.
void FlightRunner::record(FlightState& s, const Step& step) {
  FlightSummary& sum = s.result.summary;
  const double hs = step.t1 - s.t;
  while (opt_.record_trajectory && s.next_output <= step.t1 + 1e-9) {
    const double theta = hs > 0 ? std::clamp((s.next_output - s.t) / hs, 0.0, 1.0) : 1.0;
    sample(s, s.next_output, hermite(s.y, s.f, step.y1, step.f1, hs, theta));
    ++s.output_index;
    s.next_output = static_cast<double>(s.output_index) * ic_.output_interval_s;
  }
  // Midpoint: position and velocity only (no atmosphere, no thermal model).
  const State ym = hermite(s.y, s.f, step.y1, step.f1, hs, 0.5);
  Diagnostics dm = step.d1;
  if (hs > 0) {
    const Geo gm = rhs_->geo()(ym.segment<3>(kRx), false);  // height and frame only
    dm.h = gm.h;
    dm.v_enu = gm.M.transpose() * ym.segment<3>(kVx);
  }
  if (!s.modes.parachute && !s.full_reached)
    s.max_ascent = std::max({s.max_ascent, dm.v_enu.z(), step.d1.v_enu.z()});
  for (const Diagnostics* dd : std::array<const Diagnostics*, 2>{&dm, &step.d1}) {
    if (dd->h > s.ceiling) {
      s.ceiling = dd->h;
      s.ceiling_t = (dd == &dm) ? s.t + 0.5 * hs : step.t1;
      s.ceiling_state = (dd == &dm) ? ym : step.y1;
    }
    sum.max_above_data_top_m = std::max(sum.max_above_data_top_m, dd->h - atm_.top_m());
    sum.max_below_data_bottom_m = std::max(sum.max_below_data_bottom_m, atm_.bottom_m() - dd->h);
  }
  // Time outside the grid (edge values held; the step's end stands for it).
  if (step.d1.air.outside_grid && hs > 0) {
    if (std::isnan(sum.left_grid_s)) sum.left_grid_s = step.t1;
    sum.outside_grid_s += hs;
  }
  // Time at the drag floor (the end state of the step stands for the step).
  if (cfg_.drag.model == physics::DragModel::Variable && !s.modes.parachute && hs > 0) {
    const Diagnostics& d1 = step.d1;
    const Eigen::Vector3d v_rel = d1.v_enu - Eigen::Vector3d(d1.air.wind_e, d1.air.wind_n, 0.0);
    if (v_rel.norm() < cfg_.drag.u_floor) sum.drag_floor_time_s += hs;
  }
  if ((s.full_reached || s.levelled) && !s.float_ended) {
    // Simpson's rule on the float altitude.
    s.float_integral += hs / 6.0 * (s.d.h + 4.0 * dm.h + step.d1.h);
    s.float_time += hs;
  }
}

// Markers inside the kept step: the ceiling (a turning point of the
// altitude) and the end of the float phase.
void FlightRunner::note_markers(FlightState& s, const Step& step) {
  for (std::size_t im = 0; im < step.n_markers; ++im) {
    const auto& [te, k] = step.markers[im];
    if (te > step.t1) continue;
    const EventFn& e = step.armed[static_cast<std::size_t>(k)];
    const State ye = step.full.at(std::clamp((te - s.t) / step.h_try, 0.0, 1.0));
    if (e.kind == EventKind::Ceiling) {
      const Diagnostics de = rhs_->kinematics(te, ye, s.modes, false);
      if (de.h > s.ceiling) {
        s.ceiling = de.h;
        s.ceiling_t = te;
        s.ceiling_state = ye;
      }
      // The first turning point of a balloon that has not filled: it has
      // levelled off (under its data top in the paper mode, or slack) and
      // floats there, as the SABAT paper counts its float altitude.
      if (!s.full_reached && !s.levelled && !s.modes.parachute) {
        s.levelled = true;
        s.h_full = de.h;
        s.result.summary.float_reached_s = te;
        add_event(s, FlightEventKind::LevelOff, te, ye);
      }
    } else if (e.kind == EventKind::FloatEnd) {
      s.float_ended = true;
      s.result.summary.float_duration_s = te - s.result.summary.float_reached_s;
      add_event(s, FlightEventKind::FloatEnd, te, ye);
    }
  }
}

void FlightRunner::commit(FlightState& s, const Step& step) {
  ++s.result.summary.steps;
  s.t = step.t1;
  s.y = step.y1;
  s.f = step.f1;
  s.d = step.d1;
  // Risen above the model terrain (a launch below it): from now on it lands there.
  if (!s.above_terrain && !(s.d.h < s.d.ground_m)) s.above_terrain = true;
  stepper_.committed(s.t);
}

// The action event at the end of the step, the scheduled actions due now,
// a cut-down, the time limit; then the integration restarts (modes or state
// changed) or the step size grows.
void FlightRunner::apply_actions(FlightState& s, const Step& step) {
  bool cut = false;
  bool restart = apply_event(s, step, cut);
  restart = apply_schedule(s, cut) || restart;
  restart = apply_unlock(s) || restart;
  if (cut && !s.modes.parachute) {
    cut_down(s);
    restart = true;
  }
  if (!s.ended && s.t >= t_end_ - 1e-9) {
    s.ended = true;
    s.result.summary.status = FlightStatus::TimeLimit;
    add_event(s, FlightEventKind::TimeLimit, s.t, s.y);
  }
  if (restart && !s.ended) {
    s.f = (*rhs_)(s.t, s.y, s.modes, &s.d, step_angles_);
    stepper_.restarted(s.t);
  } else if (!restart) {
    stepper_.accepted(step.sr.err, step.h_try, step.rejected);
  }
}

// The action event located at the end of the step, if any. True when it
// changed the modes or the state.
bool FlightRunner::apply_event(FlightState& s, const Step& step, bool& cut) {
  if (step.action < 0 || !(std::fabs(s.t - step.t_action) < 1e-12)) return false;
  FlightSummary& sum = s.result.summary;
  const EventFn& e = step.armed[static_cast<std::size_t>(step.action)];
  switch (e.kind) {
    case EventKind::FullInflation:
      s.full_reached = true;
      sum.float_reached_s = s.t;
      s.h_full = s.d.h;
      if (s.levelled) {  // a float begun by a level-off begins anew at full inflation
        s.float_ended = false;
        s.float_integral = 0.0;
        s.float_time = 0.0;
        sum.float_duration_s = kUnset;
      }
      add_event(s, FlightEventKind::FullInflation, s.t, s.y);
      break;
    case EventKind::BallastStart:
      s.modes.ballast_active[static_cast<std::size_t>(e.rule)] = true;
      add_event(s, FlightEventKind::BallastStart, s.t, s.y, static_cast<double>(e.rule));
      break;
    case EventKind::BallastStop:
      s.modes.ballast_active[static_cast<std::size_t>(e.rule)] = false;
      if (cfg_.ballast.min_interval_s > 0.0 &&
          cfg_.ballast.rules[static_cast<std::size_t>(e.rule)].kind == BallastRuleKind::SinkRate)
        s.ballast_unlock_s[static_cast<std::size_t>(e.rule)] = s.t + cfg_.ballast.min_interval_s;
      add_event(s, FlightEventKind::BallastStop, s.t, s.y, static_cast<double>(e.rule));
      break;
    case EventKind::BallastExhausted:
      s.y[kBallast] = cfg_.ballast.reserve_kg;
      s.modes.ballast_active.fill(false);
      add_event(s, FlightEventKind::BallastExhausted, s.t, s.y);
      break;
    case EventKind::CutdownAltitude:
    case EventKind::CutdownDistance:
      cut = true;
      break;
    case EventKind::Landing:
      s.ended = true;
      add_event(s, FlightEventKind::Landing, s.t, s.y);
      sum.status = s.modes.parachute ? FlightStatus::CutDown : FlightStatus::Landed;
      {  // s.d may lack the angles (step_angles_): the same conversion here
        const Geo g = rhs_->geo()(s.y.segment<3>(kRx));
        sum.landing_lat_deg = g.lat_deg;
        sum.landing_lon_deg = g.lon_deg;
      }
      break;
    default:
      break;
  }
  return true;
}

// The scheduled actions due at s.t. True when there was one.
bool FlightRunner::apply_schedule(FlightState& s, bool& cut) {
  using K = ScheduledAction::Kind;
  bool any = false;
  while (!s.ended && s.next_scheduled < schedule_.size() &&
         schedule_[s.next_scheduled].t_s <= s.t + 1e-9) {
    const ScheduledAction& a = schedule_[s.next_scheduled++];
    any = true;
    switch (a.kind) {
      case K::BallastDrop: {
        const double avail = std::max(0.0, s.y[kBallast] - cfg_.ballast.reserve_kg);
        const double dm = std::min(avail, cfg_.ballast.drops[a.index].mass_kg);
        s.y[kBallast] -= dm;
        add_event(s, FlightEventKind::BallastDrop, s.t, s.y, dm);
        break;
      }
      case K::ValveOpen:
        ++s.valve_depth;
        s.modes.valve_open = true;
        add_event(s, FlightEventKind::ValveOpen, s.t, s.y);
        break;
      case K::ValveClose:
        s.valve_depth = std::max(0, s.valve_depth - 1);
        s.modes.valve_open = s.valve_depth > 0;
        add_event(s, FlightEventKind::ValveClose, s.t, s.y);
        break;
      case K::CutDown:
        cut = true;
        break;
    }
  }
  return any;
}

// A sink-rate rule whose minimum interval ends now starts at once if the
// balloon already sinks faster than its threshold (no crossing would be seen).
bool FlightRunner::apply_unlock(FlightState& s) {
  bool any = false;
  for (std::size_t i = 0; i < cfg_.ballast.rules.size() && i < s.ballast_unlock_s.size(); ++i) {
    double& u = s.ballast_unlock_s[i];
    if (!std::isfinite(u) || s.t < u - 1e-9) continue;
    u = -std::numeric_limits<double>::infinity();
    const BallastRule& r = cfg_.ballast.rules[i];
    if (s.modes.parachute || s.modes.ballast_active[i] || (r.after_float_only && !s.full_reached) ||
        !(s.y[kBallast] > cfg_.ballast.reserve_kg))
      continue;
    const EventFn start{EventKind::BallastStart, static_cast<int>(i), true};
    if (event_value(start, cfg_, s, s.y, s.d) <= 0.0) {
      s.modes.ballast_active[i] = true;
      add_event(s, FlightEventKind::BallastStart, s.t, s.y, static_cast<double>(i));
      any = true;
    }
  }
  return any;
}

// The balloon is released: the payload falls under the parachute.
void FlightRunner::cut_down(FlightState& s) {
  if ((s.full_reached || s.levelled) && !s.float_ended) {  // the float phase ends with the balloon
    s.float_ended = true;
    s.result.summary.float_duration_s = s.t - s.result.summary.float_reached_s;
  }
  s.modes.parachute = true;
  s.modes.ballast_active.fill(false);
  s.modes.valve_open = false;
  add_event(s, FlightEventKind::CutDown, s.t, s.y);
}

// The final point, the summary scalars and the ceiling event.
FlightResult FlightRunner::summarize(FlightState& s) {
  FlightSummary& sum = s.result.summary;
  const double t = s.t;
  const State& y = s.y;
  // The final point is always recorded.
  if (opt_.record_trajectory &&
      (s.result.trajectory.t_s.empty() || s.result.trajectory.t_s.back() < t - 1e-9))
    sample(s, t, y);
  const Diagnostics df = diagnose(s, t, y);
  sum.flight_time_s = t;
  sum.final_altitude_m = df.h;
  sum.final_lat_deg = df.lat_deg;
  sum.final_lon_deg = df.lon_deg;
  if (std::isfinite(s.ceiling)) {
    sum.ceiling_m = s.ceiling;
    sum.ceiling_s = s.ceiling_t;
    // One "ceiling" event: the highest point of the flight, located by the
    // vertical-speed root when it is a turning point.
    add_event(s, FlightEventKind::Ceiling, s.ceiling_t, s.ceiling_state);
    std::stable_sort(s.result.events.begin(), s.result.events.end(),
                     [](const FlightEvent& a, const FlightEvent& b) { return a.t_s < b.t_s; });
  }
  if (std::isfinite(s.max_ascent)) sum.max_ascent_speed_mps = s.max_ascent;
  if (s.full_reached || s.levelled) {
    if (!s.float_ended) sum.float_duration_s = t - sum.float_reached_s;
    if (s.float_time > 0.0)
      sum.float_altitude_m = s.float_integral / s.float_time;
    else
      sum.float_altitude_m = s.h_full;
  }
  sum.vented_gas_kg = y[kVented];
  sum.valved_gas_kg = y[kValved];
  sum.ballast_dropped_kg = cfg_.ballast.mass_kg - y[kBallast];
  sum.rhs_evaluations = rhs_->evaluations();
  if (sum.message.empty()) sum.message = std::string(to_string(sum.status));
  return std::move(s.result);
}

void FlightRunner::add_event(FlightState& s, FlightEventKind kind, double t, const State& y,
                             double value) const {
  const Diagnostics d = diagnose(s, t, y);
  FlightEvent e;
  e.kind = kind;
  e.t_s = t;
  e.lat_deg = d.lat_deg;
  e.lon_deg = d.lon_deg;
  e.altitude_m = d.h;
  e.value = value;
  s.result.events.push_back(e);
}

void FlightRunner::sample(FlightState& s, double t, const State& y) const {
  if (!opt_.record_trajectory) return;
  const Diagnostics d = opt_.kinematic_trajectory
                            ? rhs_->kinematics(t, y, s.modes, false, opt_.trajectory_position)
                            : diagnose(s, t, y);
  Trajectory& tr = s.result.trajectory;
  tr.t_s.push_back(t);
  tr.lat_deg.push_back(d.lat_deg);
  tr.lon_deg.push_back(d.lon_deg);
  tr.altitude_m.push_back(d.h);
  tr.v_east_mps.push_back(d.v_enu.x());
  tr.v_north_mps.push_back(d.v_enu.y());
  tr.v_up_mps.push_back(d.v_enu.z());
  if (opt_.kinematic_trajectory) return;
  tr.gas_mass_kg.push_back(s.modes.parachute ? 0.0 : y[kGas]);
  tr.gas_temperature_K.push_back(cfg_.thermal_mode == ThermalMode::Isothermal ? d.air.T : y[kTgas]);
  tr.film_temperature_K.push_back(y[kTfilm]);
  tr.air_temperature_K.push_back(d.air.T);
  tr.air_pressure_Pa.push_back(d.air.p);
  tr.air_density_kgm3.push_back(d.air.rho);
  tr.volume_m3.push_back(d.V);
  tr.cd.push_back(d.cd);
  tr.ballast_kg.push_back(y[kBallast]);
  tr.vented_kg.push_back(y[kVented]);
  tr.sun_elevation_deg.push_back(std::asin(std::clamp(d.sin_el, -1.0, 1.0)) * c::kRadToDeg);
}

}  // namespace

FlightResult simulate_flight(const FlightConfig& config, const atmosphere::Atmosphere& atmosphere,
                             const SimulationOptions& options) {
  FlightRunner runner(config, atmosphere, options);
  return runner.run();
}

}  // namespace sabat::flight
