#include "sabat/ensemble/runner.hpp"

#include "sabat/geo/gshhg.hpp"

#include "sabat/ensemble/sobol.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <set>
#include <stdexcept>
#include <unordered_map>

#include "sabat/atmosphere/blend.hpp"
#include "sabat/atmosphere/grid.hpp"
#include "sabat/atmosphere/readers.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/keys.hpp"
#include "sabat/core/time.hpp"
#include "sabat/ensemble/parameters.hpp"
#include "sabat/ensemble/rng.hpp"
#include "sabat/ensemble/schema.hpp"
#include "sabat/flight/sounding_checks.hpp"

namespace sabat::ensemble {

double interp_linear(const std::vector<double>& t, const std::vector<double>& y, double tq) {
  if (t.empty() || tq < t.front() || tq > t.back()) return std::numeric_limits<double>::quiet_NaN();
  auto it = std::lower_bound(t.begin(), t.end(), tq);
  const auto i = static_cast<std::size_t>(it - t.begin());
  if (t[i] == tq) return y[i];
  const double w = (tq - t[i - 1]) / (t[i] - t[i - 1]);
  return y[i - 1] + w * (y[i] - y[i - 1]);
}

namespace {
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<double> make_grid(double duration, double step) {
  std::vector<double> t;
  const auto n = static_cast<std::size_t>(std::ceil(duration / step - 1e-9));
  t.reserve(n + 1);
  for (std::size_t k = 0; k <= n; ++k) t.push_back(static_cast<double>(k) * step);
  return t;
}

double interp(const std::vector<double>& t, const std::vector<double>& y, double tq) {
  return interp_linear(t, y, tq);
}

// Offset of series s in a member record, and its length.
std::size_t series_length(const EnsembleRun& r, Series s) {
  return series_column(s).on_grid ? r.n_grid : r.n_track;
}
std::size_t series_offset(const EnsembleRun& r, Series s) {
  std::size_t offset = 0;
  for (const SeriesColumn& c : kSeriesColumns) {
    if (c.series == s) break;
    offset += series_length(r, c.series);
  }
  return offset;
}
const std::vector<float>& series_vector(const EnsembleRun& r, Series s) {
  return r.*(series_column(s).values);
}

// The one-member run of a member's record and series (what on_member gets).
EnsembleRun one_member_run(const MemberRecord& m, const float* rec, std::size_t n_grid,
                           std::size_t n_track) {
  EnsembleRun one;
  one.n_grid = n_grid;
  one.n_track = n_track;
  one.members.assign(1, m);
  for (const SeriesColumn& c : kSeriesColumns) {
    const float* first = rec + series_offset(one, c.series);
    (one.*c.values).assign(first, first + series_length(one, c.series));
  }
  return one;
}

bool on_ground(flight::FlightStatus s) {
  return s == flight::FlightStatus::Landed || s == flight::FlightStatus::CutDown;
}

// The soundings of an ensemble's source blended in time (atmosphere/blend.hpp):
// each date starts its blend, the next soundings of the whole source
// (selected or not) follow while they are within blend_max_gap_h of each
// other, up to the latest launch plus the duration. Each sounding is loaded
// once and shared by every blend that uses it.
class BlendSource {
 public:
  BlendSource(const EnsembleConfig& c, std::vector<SoundingDate> timed) : c_(c) {
    for (SoundingDate& d : timed)
      if (all_.empty() || d.time_unix != all_.back().time_unix) all_.push_back(std::move(d));
    for (const SoundingDate& d : all_) times_.push_back(d.time_unix);
    profiles_.resize(all_.size());
    // Latest launch relative to the sounding: the upper end of a sampled
    // launch.time_offset_s (its 1 - 1e-9 quantile when unbounded).
    for (const UncertainParameter& u : c.uncertain)
      if (u.name == "launch.time_offset_s") {
        const double hi = u.distribution.sample(1.0 - 1e-9);
        if (std::isfinite(hi)) max_offset_s_ = std::max(0.0, hi);
      }
  }

  std::shared_ptr<const atmosphere::Atmosphere> blend(const SoundingDate& d) {
    const auto it = std::lower_bound(times_.begin(), times_.end(), d.time_unix);
    const auto first = static_cast<std::size_t>(it - times_.begin());
    const double gap = c_.flight.atmosphere.blend_max_gap_h * 3600.0;
    atmosphere::BlendChoice ch =
        atmosphere::extend_blend(times_, first, d.time_unix + max_offset_s_ + c_.duration_s, gap);
    std::vector<std::shared_ptr<const atmosphere::SoundingProfile>> profiles;
    std::vector<std::string> notes;
    // The date itself (its failure excludes the date).
    profiles.push_back(all_[first].file == d.file ? load(first) : read(d));
    for (std::size_t i = first + 1; i <= ch.last; ++i) {
      try {
        profiles.push_back(load(i));
      } catch (const std::exception& e) {
        ch.note = fmt::format("the sounding of {} ({}) is unusable ({}): {} is held from there on",
                              iso8601(all_[i].time_unix), all_[i].file.string(), e.what(),
                              iso8601(all_[i - 1].time_unix));
        break;
      }
    }
    if (!ch.note.empty())
      notes.push_back(fmt::format("blend_in_time, date {}: {}", iso8601(d.time_unix), ch.note));
    return std::make_shared<const atmosphere::BlendedAtmosphere>(std::move(profiles), d.time_unix,
                                                                 std::move(notes));
  }

 private:
  std::shared_ptr<const atmosphere::SoundingProfile> load(std::size_t i) {
    if (!profiles_[i]) profiles_[i] = read(all_[i]);
    return profiles_[i];
  }
  // As flight::make_atmosphere: the station and gap checks, no station
  // latitude -> the launch latitude.
  std::shared_ptr<const atmosphere::SoundingProfile> read(const SoundingDate& d) const {
    return flight::make_sounding_profile(c_.flight,
                                         atmosphere::read_sounding_at(d.file, d.time_unix, 1.0));
  }

  const EnsembleConfig& c_;
  std::vector<SoundingDate> all_;
  std::vector<double> times_;
  std::vector<std::shared_ptr<const atmosphere::SoundingProfile>> profiles_;
  double max_offset_s_ = 0.0;
};
}  // namespace

namespace {

bool in_list(const std::vector<int>& list, int v) {
  return list.empty() || std::find(list.begin(), list.end(), v) != list.end();
}

std::string list_text(const std::vector<int>& v) {
  return v.empty() ? std::string("any") : fmt::format("[{}]", fmt::join(v, ", "));
}

// The draws of a flight through a gridded dataset (runner.hpp); at_time:
// launch every draw at that time instead of the selected ones.
// Long function: a linear sequence: the dataset, its draws and each launch time matched, each with
// its error.
void prepare_grid_weather(PreparedEnsemble& p, const double* at_time = nullptr) {
  const EnsembleConfig& c = p.config;
  const WeatherSelection& w = c.weather;
  const flight::AtmosphereConfig& a = c.flight.atmosphere;
  const std::string where =
      w.line ? fmt::format("{}:{}", c.source.string(), w.line) : c.source.string();
  std::vector<double> cycles = w.cycles_unix;
  if (cycles.empty()) cycles.push_back(kNaN);
  for (const double cycle : cycles) {
    atmosphere::GridOptions o;
    o.files = a.grid_files;
    o.lat_min = a.grid_region[0];
    o.lat_max = a.grid_region[1];
    o.lon_min = a.grid_region[2];
    o.lon_max = a.grid_region[3];
    o.members = w.members;
    o.cycle_unix = cycle;
    o.max_bytes = a.grid_max_bytes;
    o.window_slabs = a.grid_window_slabs;
    std::shared_ptr<const atmosphere::GridDataset> ds;
    try {
      ds = atmosphere::load_grid_cached(o);
    } catch (const InputError& e) {
      throw InputError(fmt::format(
          "{}: weather{}: {}", where,
          std::isnan(cycle) ? std::string() : fmt::format(" cycle {}", iso8601(cycle)), e.what()));
    }
    std::vector<double> times;
    if (at_time) {
      times.push_back(*at_time);
    } else if (!w.selects_times()) {
      times.push_back(c.flight.launch.time_unix);
    } else {
      std::vector<double> all;
      for (double t : ds->times_unix()) {
        const CivilTime ct = civil_time(t);
        if (in_list(w.years, ct.year) && in_list(w.months, ct.month) && in_list(w.days, ct.day) &&
            in_list(w.hours, ct.hour))
          times.push_back(t);
      }
      // Every value listed must be matched: a missing download is an error.
      const std::string selection =
          fmt::format("years {}, months {}, days {}, hours {}", list_text(w.years),
                      list_text(w.months), list_text(w.days), list_text(w.hours));
      const std::string span =
          fmt::format("the data ({}) holds {} valid times, {} .. {}", ds->files().front(),
                      ds->times_unix().size(), iso8601(ds->times_unix().front()),
                      iso8601(ds->times_unix().back()));
      if (times.empty())
        throw InputError(fmt::format("{}: weather: no valid time matches the selection ({}): {}",
                                     where, selection, span));
      auto check = [&](const std::vector<int>& list, const char* what, auto field) {
        for (int v : list) {
          const bool found = std::any_of(times.begin(), times.end(),
                                         [&](double t) { return field(civil_time(t)) == v; });
          if (!found)
            throw InputError(fmt::format(
                "{}: weather: {} {} has no valid time in the data matching the selection ({}); "
                "{}: is its file missing?",
                where, what, v, selection, span));
        }
      };
      check(w.years, "year", [](const CivilTime& ct) { return ct.year; });
      check(w.months, "month", [](const CivilTime& ct) { return ct.month; });
      check(w.days, "day", [](const CivilTime& ct) { return ct.day; });
      check(w.hours, "hour", [](const CivilTime& ct) { return ct.hour; });
    }
    for (const double t : times)
      for (const int m : ds->members()) {
        std::shared_ptr<const atmosphere::Atmosphere> atm;
        try {
          atm = std::make_shared<const atmosphere::GridAtmosphere>(
              ds, m, c.flight.launch.latitude_deg, c.flight.launch.longitude_deg, t,
              a.grid_max_time_offset_s, a.above_top);
        } catch (const InputError& e) {
          throw InputError(fmt::format("{}: weather: {}", where, e.what()));
        }
        SoundingDate d;
        d.file = ds->files().front();
        d.time_unix = t;
        d.grid_member = m;
        d.cycle_unix = cycle;
        p.dates.push_back(std::move(d));
        p.atmospheres.push_back(std::move(atm));
      }
  }
}

DrawMode draw_mode(const EnsembleConfig& c) {
  return c.flight.atmosphere.model == flight::AtmosphereModel::Grid ? c.weather.draw
                                                                    : c.soundings.draw;
}

}  // namespace

std::vector<double> grid_valid_times(const PreparedEnsemble& p) {
  std::set<double> t;
  for (const auto& a : p.atmospheres)
    if (const auto* g = dynamic_cast<const atmosphere::GridAtmosphere*>(a.get()))
      t.insert(g->data().times_unix().begin(), g->data().times_unix().end());
  return {t.begin(), t.end()};
}

PreparedEnsemble grid_ensemble_at(const PreparedEnsemble& base, double launch_time_unix) {
  PreparedEnsemble p;
  p.config = base.config;
  prepare_grid_weather(p, &launch_time_unix);
  p.grid_t_s = base.grid_t_s;
  p.track_t_s = base.track_t_s;
  return p;
}

// Long function: a linear sequence of preparation steps, each with its own input errors.
PreparedEnsemble prepare_ensemble(EnsembleConfig config) {
  PreparedEnsemble p;
  p.config = std::move(config);
  const EnsembleConfig& c = p.config;
  p.warnings = c.warnings;
  // The shoreline that judges land or sea at each landing (statistics.gshhg).
  {
    std::string file = c.statistics.gshhg;
    std::error_code ec;
    if (file == "auto")
      file = std::filesystem::exists(geo::kDefaultGshhgFile, ec) ? geo::kDefaultGshhgFile : "";
    if (!file.empty()) {
      try {
        p.shoreline = std::make_shared<const geo::Shoreline>(file);
      } catch (const InputError& e) {
        throw InputError(
            fmt::format("{}: statistics.gshhg = \"{}\": {}", c.source.string(), file, e.what()));
      }
    }
  }
  if (c.flight.atmosphere.model == flight::AtmosphereModel::Grid) {
    prepare_grid_weather(p);
    flight::FlightConfig fc = c.flight;
    fc.launch.time_unix = p.dates.front().time_unix;
    fc.atmosphere.grid_member = p.dates.front().grid_member;
    fc.validate();
    p.grid_t_s = make_grid(c.duration_s, c.statistics.grid_step_s);
    if (c.statistics.tracks) p.track_t_s = make_grid(c.duration_s, c.statistics.track_step_s);
    return p;
  }
  const bool blend = c.flight.atmosphere.blend_in_time;
  std::vector<SoundingDate> timed;
  const std::vector<SoundingDate> all =
      resolve_soundings(c.soundings, c.source.string(), p.warnings, blend ? &timed : nullptr);
  BlendSource source(c, std::move(timed));
  std::size_t n_below_min_top = 0;
  double highest_excluded_top = -std::numeric_limits<double>::infinity();
  for (const SoundingDate& d : all) {
    flight::FlightConfig fc = c.flight;
    fc.atmosphere.model = flight::AtmosphereModel::Sounding;
    fc.atmosphere.sounding_file = d.file;
    fc.atmosphere.sounding_time_unix = d.time_unix;
    fc.launch.time_unix = d.time_unix;
    try {
      std::shared_ptr<const atmosphere::Atmosphere> atm =
          blend ? source.blend(d) : flight::make_atmosphere(fc);
      // A sounding shared by several blends reports its warnings once.
      for (const std::string& w : atm->warnings())
        if (std::find(p.warnings.begin(), p.warnings.end(), w) == p.warnings.end())
          p.warnings.push_back(w);
      if (std::isfinite(c.soundings.min_top_m) && atm->top_m() < c.soundings.min_top_m) {
        const std::string why =
            fmt::format("its data end at {:.0f} m, below soundings.min_top_m = {}", atm->top_m(),
                        format_number(c.soundings.min_top_m));
        highest_excluded_top = std::max(highest_excluded_top, atm->top_m());
        p.excluded.push_back(ExcludedSounding{d, why});
        p.warnings.push_back(fmt::format("excluding the sounding of {} ({}): {}",
                                         iso8601(d.time_unix), d.file.string(), why));
        ++n_below_min_top;
        continue;
      }
      p.dates.push_back(d);
      p.atmospheres.push_back(std::move(atm));
    } catch (const std::exception& e) {
      p.excluded.push_back(ExcludedSounding{d, e.what()});
      p.warnings.push_back(fmt::format("excluding the sounding of {} ({}): {}",
                                       iso8601(d.time_unix), d.file.string(), e.what()));
    }
  }
  if (p.dates.empty() && n_below_min_top > 0)
    throw InputError(fmt::format(
        "{}: soundings: min_top_m = {} excludes every usable sounding ({} of the {} selected; "
        "the highest top is {:.0f} m): lower it or leave it out",
        c.source.string(), format_number(c.soundings.min_top_m), n_below_min_top, all.size(),
        highest_excluded_top));
  if (p.dates.empty())
    throw InputError(
        fmt::format("{}: soundings: none of the {} selected soundings is usable (first: {}: {})",
                    c.source.string(), all.size(), p.excluded.front().date.file.string(),
                    p.excluded.front().reason));
  // The base flight (first date, no sampled value) must be a valid
  // configuration: flight-level errors surface before any flight runs.
  {
    flight::FlightConfig fc = c.flight;
    fc.atmosphere.model = flight::AtmosphereModel::Sounding;
    fc.atmosphere.sounding_file = p.dates.front().file;
    fc.atmosphere.sounding_time_unix = p.dates.front().time_unix;
    fc.launch.time_unix = p.dates.front().time_unix;
    fc.validate();
  }
  p.grid_t_s = make_grid(c.duration_s, c.statistics.grid_step_s);
  if (c.statistics.tracks) p.track_t_s = make_grid(c.duration_s, c.statistics.track_step_s);
  return p;
}

flight::FlightConfig member_config(const PreparedEnsemble& p, std::int64_t member,
                                   std::int64_t* date_index, std::vector<double>* sampled) {
  const EnsembleConfig& c = p.config;
  const MemberRng rng(c.seed, static_cast<std::uint64_t>(member));
  const auto n_dates = static_cast<std::uint64_t>(p.dates.size());
  // A deviate group draws on the stream of its lowest id (config.hpp).
  std::vector<int> streams;
  for (const UncertainParameter& u : c.uncertain) {
    int stream_id = u.id;
    if (!u.deviate.empty())
      for (const UncertainParameter& o : c.uncertain)
        if (o.deviate == u.deviate) stream_id = std::min(stream_id, o.id);
    streams.push_back(stream_id);
  }
  std::uint64_t di = 0;
  std::vector<double> us(c.uncertain.size());
  if (c.sampling.method == SamplingMethod::Sobol) {
    // One scrambled Sobol' point (sobol.hpp): coordinate 0 the weather draw,
    // then one per distinct stream in file order.
    std::vector<int> distinct;
    for (int sid : streams)
      if (std::find(distinct.begin(), distinct.end(), sid) == distinct.end())
        distinct.push_back(sid);
    const auto R = static_cast<std::uint64_t>(c.sampling.replicates);
    const auto m = static_cast<std::uint64_t>(member);
    const std::vector<double> u = scrambled_sobol_point(c.seed, m % R, m / R, 1 + distinct.size());
    di = std::min(static_cast<std::uint64_t>(u[0] * static_cast<double>(n_dates)), n_dates - 1);
    for (std::size_t q = 0; q < streams.size(); ++q)
      us[q] =
          u[1 + static_cast<std::size_t>(std::find(distinct.begin(), distinct.end(), streams[q]) -
                                         distinct.begin())];
  } else {
    di = draw_mode(c) == DrawMode::Each
             ? static_cast<std::uint64_t>(member) % n_dates
             : rng.index(static_cast<std::uint64_t>(Stream::DateChoice), n_dates);
    for (std::size_t q = 0; q < streams.size(); ++q)
      us[q] = rng.uniform(static_cast<std::uint64_t>(Stream::ParameterBase) +
                          static_cast<std::uint64_t>(streams[q]));
  }
  if (date_index) *date_index = static_cast<std::int64_t>(di);
  // Every value is drawn (and recorded) before any is checked, so that a
  // member failing on one bound still reports all its sampled values.
  std::vector<double> xs;
  xs.reserve(c.uncertain.size());
  for (std::size_t q = 0; q < c.uncertain.size(); ++q)
    xs.push_back(c.uncertain[q].distribution.sample(us[q]));
  if (sampled) *sampled = xs;
  return draw_config(p, di, xs, member);
}

flight::FlightConfig draw_config(const PreparedEnsemble& p, std::size_t di,
                                 const std::vector<double>& xs, std::int64_t member) {
  const EnsembleConfig& c = p.config;
  const SoundingDate& d = p.dates.at(di);
  flight::FlightConfig fc = c.flight;
  if (fc.atmosphere.model == flight::AtmosphereModel::Grid) {
    fc.atmosphere.grid_member = d.grid_member;
  } else {
    fc.atmosphere.model = flight::AtmosphereModel::Sounding;
    fc.atmosphere.sounding_file = d.file;
    fc.atmosphere.sounding_time_unix = d.time_unix;
  }
  fc.launch.time_unix = d.time_unix;
  for (std::size_t i = 0; i < xs.size() && i < c.uncertain.size(); ++i) {
    const UncertainParameter& u = c.uncertain[i];
    const ParameterInfo* info = find_parameter(u.name);
    if (const std::string why = info->violation(xs[i]); !why.empty())
      throw InputError(
          fmt::format("member {}: sampled {} = {}: {}", member, u.name, format_number(xs[i]), why));
    info->apply(fc, xs[i]);
  }
  return fc;
}

void read_series(const EnsembleRun& r, std::size_t slot, Series s, std::size_t first, std::size_t n,
                 float* out) {
  const std::size_t len = series_length(r, s);
  if (slot >= r.members.size() || first + n > len)
    throw std::out_of_range(fmt::format("read_series: slot {} of {}, points [{}, {}) of {}", slot,
                                        r.members.size(), first, first + n, len));
  if (n == 0) return;
  if (r.scratch) {
    r.scratch->read(slot, series_offset(r, s) + first, n, out);
    return;
  }
  std::copy_n(series_vector(r, s).data() + slot * len + first, n, out);
}

std::vector<double> series_doubles(const EnsembleRun& r, Series s) {
  const std::size_t len = series_length(r, s);
  std::vector<double> out(r.members.size() * len);
  std::vector<float> one(len);
  for (std::size_t i = 0; i < r.members.size(); ++i) {
    read_series(r, i, s, 0, len, one.data());
    std::copy(one.begin(), one.end(), out.begin() + static_cast<std::ptrdiff_t>(i * len));
  }
  return out;
}

void read_member_series(const EnsembleRun& r, std::size_t slot, float* record) {
  for (const SeriesColumn& c : kSeriesColumns) {
    const std::size_t len = series_length(r, c.series);
    read_series(r, slot, c.series, 0, len, record);
    record += len;
  }
}

void write_member_series(EnsembleRun& r, std::size_t slot, const float* rec) {
  if (r.scratch) {
    r.scratch->write(slot, rec);
    return;
  }
  for (const SeriesColumn& c : kSeriesColumns) {
    const std::size_t len = series_length(r, c.series);
    if (len) std::copy_n(rec + series_offset(r, c.series), len, &(r.*c.values)[slot * len]);
  }
}

std::size_t EnsembleRun::record_floats() const {
  std::size_t n = 0;
  for (const SeriesColumn& c : kSeriesColumns) n += series_length(*this, c.series);
  return n;
}

void allocate_series(EnsembleRun& r, std::size_t members, std::size_t n_grid, std::size_t n_track,
                     std::size_t spill_above_bytes, const std::filesystem::path& scratch_dir) {
  r.n_grid = n_grid;
  r.n_track = n_track;
  r.members.resize(members);
  for (const SeriesColumn& c : kSeriesColumns) (r.*c.values).clear();
  r.scratch.reset();
  const std::size_t bytes = members * r.record_floats() * sizeof(float);
  if (spill_above_bytes == 0 || bytes > spill_above_bytes) {
    r.scratch = std::make_shared<const SeriesScratch>(
        scratch_dir.empty() ? scratch_dir_for({}) : scratch_dir, r.record_floats());
    return;
  }
  for (const SeriesColumn& c : kSeriesColumns) {
    const std::size_t len = series_length(r, c.series);
    if (len) (r.*c.values).assign(members * len, kNaNf);
  }
}

namespace {

// A flown member's distances, landing surface and whether it enters the
// statistics (failed, discarded as landed early, or rejected for an
// unphysical drag curve).
void classify_member(const PreparedEnsemble& p, const flight::FlightConfig& fc, MemberRecord& rec) {
  const EnsembleConfig& c = p.config;
  const double discard = c.discard_before_s();
  const flight::FlightStatus st = rec.summary.status;
  rec.failed =
      st == flight::FlightStatus::NumericalFailure || st == flight::FlightStatus::InputFailure;
  if (std::isfinite(rec.summary.final_lat_deg))
    rec.final_distance_km =
        geodesic_distance_km(fc.launch.latitude_deg, fc.launch.longitude_deg,
                             rec.summary.final_lat_deg, rec.summary.final_lon_deg);
  if (on_ground(st) && std::isfinite(rec.summary.landing_lat_deg))
    rec.landing_distance_km =
        geodesic_distance_km(fc.launch.latitude_deg, fc.launch.longitude_deg,
                             rec.summary.landing_lat_deg, rec.summary.landing_lon_deg);
  if (p.shoreline && on_ground(st) && std::isfinite(rec.summary.landing_lat_deg))
    rec.landing_gshhg_level =
        p.shoreline->level(rec.summary.landing_lat_deg, rec.summary.landing_lon_deg);
  // Only a balloon that came down on its own is discarded early: a member
  // ended by its own cut-down did what its flight file asked.
  rec.kept =
      !rec.failed && !(st == flight::FlightStatus::Landed && rec.summary.flight_time_s < discard);
  // An unphysical drag curve: the member flew, but its numbers are not
  // those of a balloon (statistics.launch_cd_min/max).
  if (!rec.failed && !(rec.summary.launch_cd >= c.statistics.launch_cd_min &&
                       rec.summary.launch_cd <= c.statistics.launch_cd_max)) {
    rec.rejected = true;
    rec.kept = false;
    rec.summary.message = fmt::format(
        "rejected: launch C_d = {:.3f} (terminal ascent {:.1f} m/s) is outside the physical "
        "range [{}, {}] (statistics.launch_cd_min/max)",
        rec.summary.launch_cd, rec.summary.launch_ascent_speed_mps,
        format_number(c.statistics.launch_cd_min), format_number(c.statistics.launch_cd_max));
  }
}

// Flies member rec.id into its record and its series (`series`: the
// member's record in the layout of EnsembleRun::scratch, NaN-filled by the
// caller). A failing flight is recorded in rec (status, message, failed),
// never thrown.
void fly_member(const PreparedEnsemble& p, const RunOptions& options, std::size_t n_grid,
                std::size_t n_track, MemberRecord& rec, float* series) {
  try {
    flight::FlightConfig fc = options.member_config
                                  ? options.member_config(rec.id, &rec.date_index, &rec.sampled)
                                  : member_config(p, rec.id, &rec.date_index, &rec.sampled);
    const auto di = static_cast<std::size_t>(rec.date_index);
    rec.sounding_time_unix = p.dates[di].time_unix;
    if (p.dates[di].grid_member >= 0) {
      rec.weather_member = p.dates[di].grid_member;
      rec.weather_cycle_unix = p.dates[di].cycle_unix;
    }
    rec.launch_time_unix = fc.launch.time_unix;
    for (std::int64_t f : options.inject_failure)
      if (f == rec.id) throw std::runtime_error("injected failure (test hook)");
    flight::SimulationOptions so{true, !options.full_trajectory, n_track > 0, {}};
    if (options.abandon)
      so.abandon = [&options, id = rec.id](const flight::Trajectory& tr) {
        return options.abandon(id, tr);
      };
    flight::FlightResult fr = flight::simulate_flight(fc, *p.atmospheres[di], so);
    rec.summary = std::move(fr.summary);
    const flight::Trajectory& tr = fr.trajectory;
    // Each series of the record (kSeriesColumns order): its trajectory
    // column at the grid's or the track's times.
    float* out = series;
    for (const SeriesColumn& c : kSeriesColumns) {
      const std::size_t n = c.on_grid ? n_grid : n_track;
      const std::vector<double>& times = c.on_grid ? p.grid_t_s : p.track_t_s;
      const std::vector<double>& y = tr.*c.source;
      for (std::size_t g = 0; g < n; ++g) out[g] = static_cast<float>(interp(tr.t_s, y, times[g]));
      out += n;
    }
    classify_member(p, fc, rec);
  } catch (const InputError& e) {
    rec.summary.status = flight::FlightStatus::InputFailure;
    rec.summary.message = e.what();
    rec.failed = true;
    rec.kept = false;
  } catch (const std::exception& e) {
    rec.summary.status = flight::FlightStatus::NumericalFailure;
    rec.summary.message = e.what();
    rec.failed = true;
    rec.kept = false;
  } catch (...) {
    rec.summary.status = flight::FlightStatus::NumericalFailure;
    rec.summary.message = "unknown exception";
    rec.failed = true;
    rec.kept = false;
  }
}

// The ids of the members a run flies: --member, or [first_member,
// first_member + member_count).
std::vector<std::int64_t> member_ids(const EnsembleConfig& c, const RunOptions& options) {
  std::vector<std::int64_t> ids;
  if (options.only_member) {
    if (*options.only_member < 0 || *options.only_member >= c.members)
      throw InputError(
          fmt::format("--member {}: must be in [0, {})", *options.only_member, c.members));
    ids.push_back(*options.only_member);
    return ids;
  }
  const std::int64_t first = options.first_member;
  const std::int64_t count = options.member_count < 0 ? c.members - first : options.member_count;
  if (first < 0 || first > c.members || count > c.members - first)
    throw InputError(
        fmt::format("members [{}, {}): must be within [0, {})", first, first + count, c.members));
  for (std::int64_t m = first; m < first + count; ++m) ids.push_back(m);
  return ids;
}

// A member finished by an earlier run (RunOptions::done, index `index`)
// into rec and its series.
void restore_member(const EnsembleRun& d, std::size_t index, MemberRecord& rec, float* series) {
  rec = d.members[index];
  for (const SeriesColumn& c : kSeriesColumns)
    read_series(d, index, c.series, 0, series_length(d, c.series),
                series + series_offset(d, c.series));
}

}  // namespace

EnsembleRun run_ensemble(const PreparedEnsemble& p, const RunOptions& options) {
  const EnsembleConfig& c = p.config;
  EnsembleRun r;
  const std::vector<std::int64_t> ids = member_ids(c, options);
  const auto n = static_cast<std::int64_t>(ids.size());
  allocate_series(r, ids.size(), p.grid_t_s.size(), p.track_t_s.size(), options.spill_above_bytes,
                  options.scratch_dir);
  const std::size_t n_rec = r.record_floats();
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  r.threads = threads;
  std::atomic<std::int64_t> done{0};
  const auto t0 = std::chrono::steady_clock::now();
  auto last = t0;

  // Members restored from a checkpoint, by id.
  std::unordered_map<std::int64_t, std::size_t> restored;
  if (options.done) {
    const EnsembleRun& d = *options.done;
    if (d.n_grid != r.n_grid || d.n_track != r.n_track)
      throw RunError(
          fmt::format("restored members have {} grid and {} track points, the run {} and {}",
                      d.n_grid, d.n_track, r.n_grid, r.n_track));
    for (std::size_t i = 0; i < d.members.size(); ++i) restored.emplace(d.members[i].id, i);
  }
  std::atomic<bool> stop{false};
  std::exception_ptr stop_error;

  // Each thread's member series (in the record order of EnsembleRun::scratch),
  // stored into the run once the member is done.
  std::vector<std::vector<float>> buffers(static_cast<std::size_t>(threads),
                                          std::vector<float>(n_rec));

#pragma omp parallel for schedule(dynamic) num_threads(threads)
  for (std::int64_t k = 0; k < n; ++k) {
    const auto slot = static_cast<std::size_t>(k);
    MemberRecord& rec = r.members[slot];
    rec.id = ids[slot];
    if (stop.load(std::memory_order_relaxed)) continue;
    if (options.cancel && options.cancel->load(std::memory_order_relaxed)) {
      stop.store(true);
      continue;
    }
    std::vector<float>& series = buffers[static_cast<std::size_t>(omp_get_thread_num())];
    std::fill(series.begin(), series.end(), kNaNf);
    const auto from = restored.find(rec.id);
    const bool was_restored = from != restored.end();
    if (!was_restored) fly_member(p, options, r.n_grid, r.n_track, rec, series.data());
    // Store. A full scratch disk or a failing on_member (the checkpoint)
    // stops the run.
    try {
      if (was_restored) restore_member(*options.done, from->second, rec, series.data());
      write_member_series(r, slot, series.data());
      if (!was_restored && options.on_member)
        options.on_member(one_member_run(rec, series.data(), r.n_grid, r.n_track));
    } catch (...) {
#pragma omp critical(sabat_run_stop)
      if (!stop_error) stop_error = std::current_exception();
      stop.store(true);
    }
    if (was_restored) {
      ++done;
      continue;
    }
    // Report.
    const std::int64_t d = ++done;
    if (options.progress && omp_get_thread_num() == 0) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last > std::chrono::milliseconds(500) || d == n) {
        last = now;
        options.progress(d, n);
      }
    }
  }
  if (stop_error) std::rethrow_exception(stop_error);
  if (options.cancel && options.cancel->load()) throw Cancelled("the run was cancelled");
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (options.progress) options.progress(n, n);
  return r;
}

MemberBlock member_block(std::int64_t n, int parts, int part) {
  if (parts < 1 || part < 0 || part >= parts || n < 0)
    throw std::invalid_argument(fmt::format("member_block({}, {}, {})", n, parts, part));
  const std::int64_t q = n / parts, rem = n % parts, k = part;
  return {k * q + std::min(k, rem), q + (k < rem ? 1 : 0)};
}

std::int64_t weather_draw(const MemberRecord& m) {
  return m.date_index;
}

double scalar_value(const MemberRecord& m, std::string_view key) {
  const flight::FlightSummary& s = m.summary;
  if (key == "float_altitude_m") return s.float_altitude_m;
  if (key == "float_reached_s") return s.float_reached_s;
  if (key == "max_ascent_speed_mps") return s.max_ascent_speed_mps;
  if (key == "float_duration_s") return s.float_duration_s;
  if (key == "final_altitude_m") return s.final_altitude_m;
  if (key == "landing_distance_km") return m.landing_distance_km;
  return kNaN;
}

// Long function: a linear sequence of the statistics of docs/output-ensemble.md over one set of
// kept members.
EnsembleStatistics compute_statistics(const PreparedEnsemble& p, const EnsembleRun& r,
                                      std::size_t block_bytes) {
  const EnsembleConfig& c = p.config;
  const std::vector<double>& pct = c.statistics.percentiles;
  EnsembleStatistics s;
  s.n_members = r.members.size();
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < r.members.size(); ++i) {
    const MemberRecord& m = r.members[i];
    if (m.failed)
      ++s.n_failed;
    else if (m.rejected)
      ++s.n_rejected;
    else if (!m.kept)
      ++s.n_discarded;
    if (!m.failed) {
      // Extrapolation and drag-floor disclosure over every member that flew.
      if (m.summary.max_above_data_top_m > 0.0) {
        ++s.n_above_top;
        s.above_top_max_m = std::max(s.above_top_max_m, m.summary.max_above_data_top_m);
        s.above_top_mean_m += m.summary.max_above_data_top_m;
      }
      if (m.summary.drag_floor_time_s > 0.0) {
        ++s.n_at_drag_floor;
        s.drag_floor_max_s = std::max(s.drag_floor_max_s, m.summary.drag_floor_time_s);
        s.drag_floor_mean_s += m.summary.drag_floor_time_s;
      }
      if (m.summary.outside_grid_s > 0.0) {
        ++s.n_left_grid;
        s.outside_grid_max_s = std::max(s.outside_grid_max_s, m.summary.outside_grid_s);
        s.outside_grid_mean_s += m.summary.outside_grid_s;
      }
      if (m.summary.launch_below_terrain_m > 0.0) {
        ++s.n_below_terrain;
        s.below_terrain_max_m = std::max(s.below_terrain_max_m, m.summary.launch_below_terrain_m);
      }
    }
    if (m.kept) kept.push_back(i);
  }
  s.n_kept = kept.size();
  if (s.n_above_top) s.above_top_mean_m /= static_cast<double>(s.n_above_top);
  if (s.n_at_drag_floor) s.drag_floor_mean_s /= static_cast<double>(s.n_at_drag_floor);
  if (s.n_left_grid) s.outside_grid_mean_s /= static_cast<double>(s.n_left_grid);
  // Grid statistics over the kept members, in member order, a block of
  // grid times at a time (each grid time's statistics depend on its values
  // only, so the blocks do not change them).
  for (const GridSeries& gs : kGridSeries)
    for (GridStats EnsembleStatistics::*m : gs.stats) s.*m = empty_grid_stats(r.n_grid, pct.size());
  const std::size_t width =
      std::clamp<std::size_t>(block_bytes / (sizeof(float) * std::max<std::size_t>(kept.size(), 1)),
                              1, std::max<std::size_t>(r.n_grid, 1));
  std::vector<float> block(kept.size() * width);
  for (std::size_t g0 = 0; g0 < r.n_grid; g0 += width) {
    const std::size_t w = std::min(width, r.n_grid - g0);
    for (const GridSeries& gs : kGridSeries) {
      // kGridMembers: the members aloft, then all with those on the ground held.
      static_assert(std::size(kGridMembers) == 2 && !kGridMembers[0].held && kGridMembers[1].held);
      const SeriesColumn& col = series_column(gs.series);
      for (std::size_t j = 0; j < kept.size(); ++j)
        read_series(r, kept[j], gs.series, g0, w, &block[j * w]);
      grid_stats_block(block.data(), kept.size(), w, g0, s.*(gs.stats[0]), pct, r.threads);
      // The same block with each member on the ground held there after its flight time.
      for (std::size_t j = 0; j < kept.size(); ++j) {
        const flight::FlightSummary& fs = r.members[kept[j]].summary;
        if (!on_ground(fs.status)) continue;
        const auto held = static_cast<float>(col.held_at != nullptr ? fs.*col.held_at : 0.0);
        for (std::size_t k = 0; k < w; ++k) {
          float& v = block[j * w + k];
          if (std::isnan(v) && p.grid_t_s[g0 + k] >= fs.flight_time_s) v = held;
        }
      }
      grid_stats_block(block.data(), kept.size(), w, g0, s.*(gs.stats[1]), pct, r.threads);
    }
  }
  // Monte Carlo errors: strata are the weather draws when they were assigned
  // (draw = "each"), control variates the sampled parameters (known means).
  const bool sobol = c.sampling.method == SamplingMethod::Sobol;
  const bool stratified = !sobol && draw_mode(c) == DrawMode::Each && p.dates.size() > 1;
  std::vector<double> mu;
  for (const UncertainParameter& u : c.uncertain) mu.push_back(u.distribution.theoretical_mean());
  for (const char* key : kScalarKeys) {
    std::vector<double> x, xs;
    std::vector<std::int64_t> strata, replicates;
    bool all = kept.size() == r.members.size();
    for (std::size_t i : kept) {
      const MemberRecord& m = r.members[i];
      x.push_back(scalar_value(m, key));
      all = all && std::isfinite(x.back()) && m.sampled.size() == mu.size();
      if (stratified) strata.push_back(weather_draw(m));
      if (sobol) replicates.push_back(m.id % c.sampling.replicates);
      for (std::size_t q = 0; q < mu.size(); ++q)
        xs.push_back(q < m.sampled.size() ? m.sampled[q] : kNaN);
    }
    s.scalar_names.emplace_back(key);
    s.scalars.push_back(describe(x, pct));
    s.scalar_errors.push_back(describe_errors(x, pct, strata, xs, mu, all, replicates));
  }
  // Landing zone: every non-failed member that ended on the ground.
  std::vector<double> lat, lon;
  for (const MemberRecord& m : r.members)
    if (!m.failed && on_ground(m.summary.status) && std::isfinite(m.summary.landing_lat_deg)) {
      lat.push_back(m.summary.landing_lat_deg);
      lon.push_back(m.summary.landing_lon_deg);
      if (std::isfinite(m.landing_gshhg_level)) {
        ++s.n_landings_judged;
        const auto level = static_cast<int>(m.landing_gshhg_level);
        s.n_landed_on_land += level % 2 == 1 ? 1 : 0;
        s.n_landed_at_sea += level == 0 ? 1 : 0;
      }
    }
  s.landing = landing_zone(lat, lon, c.statistics.landing_cell_km);
  s.landing_errors = landing_errors(s.landing);
  s.land_fraction = proportion_error(static_cast<std::int64_t>(s.n_landed_on_land),
                                     static_cast<std::int64_t>(s.n_landings_judged));
  // Weather vs physics split, grouped by the weather draw.
  {
    std::vector<std::int64_t> g_land;
    for (const MemberRecord& m : r.members)
      if (!m.failed && on_ground(m.summary.status) && std::isfinite(m.summary.landing_lat_deg))
        g_land.push_back(weather_draw(m));
    s.landing_split = position_split(s.landing.east_km, s.landing.north_km, g_land);
    std::vector<double> flat, flon;
    std::vector<std::int64_t> g_final;
    for (std::size_t i : kept) {
      const MemberRecord& m = r.members[i];
      if (!std::isfinite(m.summary.final_lat_deg) || !std::isfinite(m.summary.final_lon_deg))
        continue;
      flat.push_back(m.summary.final_lat_deg);
      flon.push_back(m.summary.final_lon_deg);
      g_final.push_back(weather_draw(m));
    }
    s.final_n = flat.size();
    const LandingZone fz = landing_zone(flat, flon, c.statistics.landing_cell_km);
    s.final_split = position_split(fz.east_km, fz.north_km, g_final);
    for (const char* key :
         {"float_altitude_m", "float_duration_s", "final_altitude_m", "landing_distance_km"}) {
      const bool landing = std::string_view(key) == "landing_distance_km";
      std::vector<double> y;
      std::vector<std::int64_t> g;
      for (const MemberRecord& m : r.members) {
        if (landing ? (m.failed || !std::isfinite(m.landing_distance_km)) : !m.kept) continue;
        y.push_back(scalar_value(m, key));
        g.push_back(weather_draw(m));
      }
      s.split_names.emplace_back(key);
      s.split.push_back(variance_split(y, g));
    }
  }
  // Sensitivities.
  s.sensitivity_outputs = {"float_altitude_m", "float_duration_s", "landing_distance_km"};
  for (std::size_t q = 0; q < c.uncertain.size(); ++q) {
    for (const std::string& out : s.sensitivity_outputs) {
      std::vector<double> x, y;
      const bool landing = out == "landing_distance_km";
      for (const MemberRecord& m : r.members) {
        if (landing ? (m.failed || !std::isfinite(m.landing_distance_km)) : !m.kept) continue;
        x.push_back(m.sampled.size() > q ? m.sampled[q] : kNaN);
        y.push_back(scalar_value(m, out));
      }
      std::size_t used = 0;
      s.spearman.push_back(spearman(x, y, &used));
      s.spearman_n.push_back(static_cast<std::int64_t>(used));
    }
  }
  return s;
}

}  // namespace sabat::ensemble
