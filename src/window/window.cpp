#include "sabat/window/window.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/ensemble/parameters.hpp"

namespace sabat::window {

namespace {

// Candidates through a gridded dataset: each flies every (cycle, forecast
// member) of [weather] launched at its time; a time outside the data is
// skipped with a warning.
void prepare_grid_candidates(PreparedWindow& w) {
  Candidates& c = w.config.candidates;
  const ensemble::WeatherSelection& ws = w.config.ensemble.weather;
  const std::string where = fmt::format("{}:{}", w.config.source, c.line);
  if (c.valid_times) {
    if (ws.selects_times()) {
      std::set<double> t;
      for (const ensemble::SoundingDate& d : w.base.dates) t.insert(d.time_unix);
      c.times_unix.assign(t.begin(), t.end());
    } else {
      c.times_unix = ensemble::grid_valid_times(w.base);
    }
  } else if (ws.selects_times()) {
    throw InputError(fmt::format(
        "{}: {}: the ensemble's [weather] selects valid times (years, months, days, hours): in a "
        "window the candidates are the launch times; give [candidates] valid_times = true to "
        "launch at the selected valid times",
        where, c.description));
  }
  std::string first_reason;
  for (double t : c.times_unix) {
    try {
      w.grid_candidates.push_back(ensemble::grid_ensemble_at(w.base, t));
      w.launch_time_unix.push_back(t);
      w.date_index.push_back(0);
    } catch (const InputError& e) {
      w.skipped_time_unix.push_back(t);
      if (first_reason.empty()) first_reason = e.what();
    }
  }
  if (w.launch_time_unix.empty())
    throw InputError(
        fmt::format("{}: {}: none of the {} candidate launch times is within the "
                    "gridded data (first: {})",
                    where, c.description, c.times_unix.size(), first_reason));
  if (!w.skipped_time_unix.empty())
    w.warnings.push_back(fmt::format(
        "{} of {} candidate launch times are outside the gridded data and are skipped (first {}: "
        "{})",
        w.skipped_time_unix.size(), c.times_unix.size(), iso8601(w.skipped_time_unix.front()),
        first_reason));
}

}  // namespace

PreparedWindow prepare_window(WindowConfig config) {
  PreparedWindow w;
  w.config = std::move(config);
  w.base = ensemble::prepare_ensemble(w.config.ensemble);
  w.warnings = w.base.warnings;
  if (w.config.ensemble.flight.atmosphere.model == flight::AtmosphereModel::Grid) {
    prepare_grid_candidates(w);
    return w;
  }
  const Candidates& c = w.config.candidates;
  if (c.valid_times)
    throw InputError(fmt::format(
        "{}:{}: candidates.valid_times = true needs a flight through a gridded dataset "
        "([atmosphere] model = \"grid\"); through soundings give times, from/to or month",
        w.config.source, c.line));
  const std::vector<ensemble::SoundingDate>& dates = w.base.dates;
  for (double t : c.times_unix) {
    auto it =
        std::lower_bound(dates.begin(), dates.end(), t,
                         [](const ensemble::SoundingDate& d, double x) { return d.time_unix < x; });
    std::size_t best = dates.size();
    double best_dt = c.sounding_tolerance_s;
    for (auto j : {it - 1, it}) {
      if (j < dates.begin() || j >= dates.end()) continue;
      const double dt = std::abs(j->time_unix - t);
      if (dt <= best_dt && (best == dates.size() || dt < best_dt)) {
        best = static_cast<std::size_t>(j - dates.begin());
        best_dt = dt;
      }
    }
    if (best == dates.size()) {
      w.skipped_time_unix.push_back(t);
    } else {
      w.launch_time_unix.push_back(t);
      w.date_index.push_back(best);
    }
  }
  const std::string where = fmt::format("{}:{}", w.config.source, c.line);
  if (w.launch_time_unix.empty())
    throw InputError(fmt::format(
        "{}: {}: none of the {} candidate launch times ({} ... {}) has a sounding within {} h; "
        "the archive holds {} usable soundings from {} to {}",
        where, c.description, c.times_unix.size(), iso8601(c.times_unix.front()),
        iso8601(c.times_unix.back()), c.sounding_tolerance_s / 3600.0, dates.size(),
        iso8601(dates.front().time_unix), iso8601(dates.back().time_unix)));
  if (!w.skipped_time_unix.empty())
    w.warnings.push_back(fmt::format(
        "{} of {} candidate launch times have no sounding within {} h and are skipped "
        "(first {}, last {})",
        w.skipped_time_unix.size(), c.times_unix.size(), c.sounding_tolerance_s / 3600.0,
        iso8601(w.skipped_time_unix.front()), iso8601(w.skipped_time_unix.back())));
  // A candidate launch time other than the sounding's is a shift of
  // launch.time_offset_s: check now that it can be applied.
  for (std::size_t k = 0; k < w.launch_time_unix.size(); ++k) {
    const double dt = w.launch_time_unix[k] - dates[w.date_index[k]].time_unix;
    if (dt == 0.0) continue;
    for (const ensemble::UncertainParameter& u : w.config.ensemble.uncertain)
      if (u.name == "launch.time_offset_s" &&
          u.distribution.kind == ensemble::DistributionKind::Lognormal)
        throw InputError(fmt::format(
            "{}: {}: the launch at {} is {} s from its sounding, which cannot shift a lognormal "
            "launch.time_offset_s",
            where, c.description, iso8601(w.launch_time_unix[k]), dt));
  }
  return w;
}

ensemble::PreparedEnsemble candidate_ensemble(const PreparedWindow& w, std::size_t c) {
  if (!w.grid_candidates.empty()) return w.grid_candidates[c];
  ensemble::PreparedEnsemble p;
  p.config = w.base.config;
  const std::size_t di = w.date_index[c];
  p.dates = {w.base.dates[di]};
  p.atmospheres = {w.base.atmospheres[di]};
  p.grid_t_s = w.base.grid_t_s;
  p.track_t_s = w.base.track_t_s;
  const double dt = w.launch_time_unix[c] - w.base.dates[di].time_unix;
  if (dt != 0.0) {
    bool found = false;
    for (ensemble::UncertainParameter& u : p.config.uncertain) {
      if (u.name != "launch.time_offset_s") continue;
      found = true;
      ensemble::Distribution& d = u.distribution;
      d.value += dt;
      d.mean += dt;
      d.min += dt;
      d.max += dt;
    }
    if (!found) {
      ensemble::UncertainParameter u;
      const ensemble::ParameterInfo* info = ensemble::find_parameter("launch.time_offset_s");
      u.name = std::string(info->name);
      u.id = info->id;
      u.unit = std::string(info->unit);
      u.distribution = ensemble::Distribution::fixed(dt);
      p.config.uncertain.push_back(u);
    }
  }
  return p;
}

namespace {

// The members of r in these slots, with their series (the nominal draws of
// an importance-sampled candidate, for its statistics).
ensemble::EnsembleRun subset_run(const ensemble::EnsembleRun& r,
                                 const std::vector<std::size_t>& slots,
                                 const WindowOptions& options) {
  ensemble::EnsembleRun s;
  s.threads = r.threads;
  s.wall_s = r.wall_s;
  ensemble::allocate_series(s, slots.size(), r.n_grid, r.n_track, options.spill_above_bytes,
                            options.scratch_dir);
  std::vector<float> rec(r.record_floats());
  for (std::size_t i = 0; i < slots.size(); ++i) {
    s.members[i] = r.members[slots[i]];  // allocate_series sized the members
    ensemble::read_member_series(r, slots[i], rec.data());
    ensemble::write_member_series(s, i, rec.data());
  }
  return s;
}

// The proposal of an unsettled candidate after its pilot: for its unsettled
// applicable risks with a threshold <= kRareThreshold, smallest threshold
// first, the first whose surrogate fit finds a failure region.
Proposal fit_candidate(const ensemble::PreparedEnsemble& p, const StreamLayout& layout,
                       const CandidateResult& r, const Mission& mission) {
  std::vector<std::size_t> order;
  for (std::size_t k = 0; k < kNumRisks; ++k) {
    const RiskEstimate& e = r.risks.risk[k];
    const double th = mission.threshold[k];
    if (e.applicable && th <= kRareThreshold && !(e.ci.lo > th) && !(e.ci.hi < th))
      order.push_back(k);
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return mission.threshold[a] < mission.threshold[b];
  });
  Proposal none;
  if (order.empty()) return none;
  std::vector<std::vector<double>> z;
  std::vector<std::array<double, kSurrogateOutputs>> y;
  for (const ensemble::MemberRecord& m : r.run.members) {
    z.push_back(proposal_draw(p.config, layout, none, m.id).z);
    y.push_back(surrogate_outputs(m));
  }
  for (std::size_t k : order) {
    Proposal q = fit_proposal(
        z, y, layout.random,
        [&](const std::array<double, kSurrogateOutputs>& yy) {
          return judge_member(surrogate_member(yy), mission).fails[k];
        },
        p.config.seed, k);
    if (q.active()) return q;
  }
  return none;
}

// The options importance sampling needs (its pilot is the first batch; it
// shifts the members' Philox draws).
void check_options(const PreparedWindow& w, const WindowOptions& options) {
  if (options.importance && options.batch <= 0)
    throw InputError(
        "importance sampling needs the adaptive allocation (--batch N): its first batch is the "
        "pilot that fits the proposal");
  if (options.importance && w.config.ensemble.sampling.method == ensemble::SamplingMethod::Sobol)
    throw InputError(fmt::format(
        "{}: importance sampling needs [sampling] method = \"random\" (its proposal shifts the "
        "members' Philox draws; sobol points are not independent members)",
        w.config.source));
}

// The members' outcomes and the candidate's risks: weighted over the members
// after the pilot under a proposal, plain otherwise.
void judge_batch(const ensemble::PreparedEnsemble& p, const StreamLayout& layout,
                 const Mission& mission, CandidateResult& r) {
  r.outcomes.clear();
  r.outcomes.reserve(r.run.members.size());
  for (const ensemble::MemberRecord& m : r.run.members)
    r.outcomes.push_back(judge_member(m, mission));
  if (!r.proposal.active()) {
    r.risks = assess(r.outcomes, mission);
    return;
  }
  r.weight.assign(r.run.members.size(), 1.0);
  r.shifted.assign(r.run.members.size(), false);
  std::vector<MemberOutcome> drawn;
  std::vector<double> wd;
  for (std::size_t i = 0; i < r.run.members.size(); ++i) {
    const std::int64_t id = r.run.members[i].id;
    if (id < r.pilot) continue;
    const Draw d = proposal_draw(p.config, layout, r.proposal, id);
    r.weight[i] = d.weight;
    r.shifted[i] = d.shifted;
    drawn.push_back(r.outcomes[i]);
    wd.push_back(d.weight);
  }
  r.risks = assess_weighted(drawn, wd, mission, r.proposal.defensive);
}

// After the pilot (`flown` members): the proposal of the candidate, and when
// one is found, the draws of the members after the pilot from it.
void start_importance(const ensemble::PreparedEnsemble& p, const StreamLayout& layout,
                      const Mission& mission, std::int64_t flown, CandidateResult& r,
                      ensemble::RunOptions& ro) {
  r.proposal = fit_candidate(p, layout, r, mission);
  if (!r.proposal.active()) return;
  r.pilot = flown;
  ro.member_config = [&p, layout, q = r.proposal, pilot = r.pilot](
                         std::int64_t id, std::int64_t* di, std::vector<double>* sampled) {
    return id < pilot ? ensemble::member_config(p, id, di, sampled)
                      : proposal_member_config(p, layout, q, id, di, sampled);
  };
}

// The candidate's statistics (float, landing zone): under a proposal over
// the nominal draws only (the pilot and the mixture's nominal component).
void summarise(const ensemble::PreparedEnsemble& p, const WindowOptions& options,
               CandidateResult& r) {
  if (r.proposal.active()) {
    std::vector<std::size_t> slots;
    for (std::size_t i = 0; i < r.run.members.size(); ++i)
      if (!r.shifted[i]) slots.push_back(i);
    r.statistics = ensemble::compute_statistics(p, subset_run(r.run, slots, options));
  } else {
    r.statistics = ensemble::compute_statistics(p, r.run);
  }
  // The per-member time series are summarised by the statistics: drop them.
  r.run.altitude_m = {};
  r.run.v_up_mps = {};
}

// One candidate: its members in batches (all at once without --batch) until
// its verdict is settled or the member cap is reached.
void fly_candidate(const PreparedWindow& w, std::size_t c, const WindowOptions& options,
                   CandidateResult& r) {
  ensemble::PreparedEnsemble p = candidate_ensemble(w, c);
  ensemble::RunOptions ro;
  ro.threads = options.threads;
  ro.scratch_dir = options.scratch_dir;
  ro.spill_above_bytes = options.spill_above_bytes;
  ro.cancel = options.cancel;
  ensemble::EnsembleRun restored;
  if (options.checkpoint) {
    restored = options.checkpoint->restored(c, p.grid_t_s.size(), p.track_t_s.size());
    ro.done = &restored;
    ro.on_member = [&options, c](const ensemble::EnsembleRun& one) {
      options.checkpoint->record(c, one);
    };
  }
  r.launch_time_unix = w.launch_time_unix[c];
  r.sounding = p.dates.front();
  const std::int64_t cap = p.config.members;
  std::int64_t flown = options.batch > 0 ? std::min(options.batch, cap) : cap;
  const StreamLayout layout = stream_layout(p.config);
  bool fitted = false;
  for (;;) {
    p.config.members = flown;
    r.run = options.run_members ? options.run_members(p, ro) : ensemble::run_ensemble(p, ro);
    judge_batch(p, layout, w.config.mission, r);
    if (flown >= cap || verdict_settled(r.risks, w.config.mission)) break;
    if (options.importance && !fitted) {
      fitted = true;
      start_importance(p, layout, w.config.mission, flown, r, ro);
    }
    // The next batch: the members flown so far are kept (by id), the
    // next ones flown.
    restored = std::move(r.run);
    ro.done = &restored;
    flown = std::min(flown + options.batch, cap);
  }
  summarise(p, options, r);
}

}  // namespace

WindowResult run_window(const PreparedWindow& w, const WindowOptions& options) {
  check_options(w, options);
  WindowResult out;
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t n = w.launch_time_unix.size();
  out.candidates.resize(n);
  std::vector<CandidateRisks> risks;
  for (std::size_t c = 0; c < n; ++c) {
    CandidateResult& r = out.candidates[c];
    fly_candidate(w, c, options, r);
    out.threads = r.run.threads;
    out.flights += static_cast<std::int64_t>(r.run.members.size());
    risks.push_back(r.risks);
    if (options.progress) options.progress(c + 1, n);
  }
  out.ranking = rank(risks, w.launch_time_unix);
  out.batch = options.batch;
  out.importance = options.importance;
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

ensemble::RunFingerprint fingerprint(const PreparedWindow& w, std::int64_t importance_batch) {
  std::string t = ensemble::canonical_text(w.base);
  // Importance sampling draws the members after the pilot from a proposal:
  // not the members of a plain run, nor of another pilot size.
  if (importance_batch > 0) t += fmt::format("[importance pilot {}]\n", importance_batch);
  t += fmt::format("[window {}]\n{}\n", w.config.source, w.config.text);
  for (std::size_t c = 0; c < w.launch_time_unix.size(); ++c)
    t += fmt::format("candidate {:a} {}\n", w.launch_time_unix[c], w.date_index[c]);
  return ensemble::make_fingerprint(
      t, fmt::format("window {}, {} candidates x {} members, seed {}", w.config.source,
                     w.launch_time_unix.size(), w.base.config.members, w.base.config.seed));
}

}  // namespace sabat::window
