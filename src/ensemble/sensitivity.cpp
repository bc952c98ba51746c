#include "sabat/ensemble/sensitivity.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "sabat/core/error.hpp"
#include "sabat/ensemble/rng.hpp"
#include "sabat/ensemble/sobol.hpp"
#include "sabat/io/hdf5.hpp"

namespace sabat::ensemble {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The estimators on the rows `rows` (indices into the n rows, repeats allowed).
struct Raw {
  std::vector<double> s1, st;
  double variance = kNaN;
};
Raw estimate(std::span<const double> fA, std::span<const double> fB, std::span<const double> fAB,
             std::size_t k, std::size_t n, const std::vector<std::size_t>& rows) {
  Raw r;
  r.s1.assign(k, kNaN);
  r.st.assign(k, kNaN);
  const auto m = static_cast<double>(rows.size());
  if (rows.size() < 2) return r;
  double mean = 0.0;
  for (std::size_t j : rows) mean += fA[j] + fB[j];
  mean /= 2.0 * m;
  double ss = 0.0;
  for (std::size_t j : rows)
    ss += (fA[j] - mean) * (fA[j] - mean) + (fB[j] - mean) * (fB[j] - mean);
  r.variance = ss / (2.0 * m - 1.0);
  if (!(r.variance > 0.0)) return r;
  for (std::size_t i = 0; i < k; ++i) {
    const double* ab = fAB.data() + i * n;
    double v1 = 0.0, vt = 0.0;
    for (std::size_t j : rows) {
      v1 += (fB[j] - mean) * (ab[j] - fA[j]);
      vt += (fA[j] - ab[j]) * (fA[j] - ab[j]);
    }
    r.s1[i] = v1 / m / r.variance;
    r.st[i] = vt / (2.0 * m) / r.variance;
  }
  return r;
}

double sd(const std::vector<double>& v) {
  if (v.size() < 2) return kNaN;
  double mean = 0.0;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  double ss = 0.0;
  for (double x : v) ss += (x - mean) * (x - mean);
  return std::sqrt(ss / static_cast<double>(v.size() - 1));
}

bool on_ground(flight::FlightStatus s) {
  return s == flight::FlightStatus::Landed || s == flight::FlightStatus::CutDown;
}

double output_value(const MemberRecord& m, std::string_view key) {
  if (key == "final_distance_km") return m.final_distance_km;
  if (key == "landing_distance_km")
    return on_ground(m.summary.status) ? m.landing_distance_km : kNaN;
  return scalar_value(m, key);
}

std::string method_name(SamplingMethod m) {
  return m == SamplingMethod::Sobol ? "sobol" : "random";
}
}  // namespace

SobolIndices sobol_indices(std::span<const double> fA, std::span<const double> fB,
                           std::span<const double> fAB, std::size_t k, std::uint64_t seed,
                           std::size_t resamples) {
  const std::size_t n = fA.size();
  if (fB.size() != n || fAB.size() != k * n)
    throw std::invalid_argument(
        fmt::format("sobol_indices: f(A) has {} rows, f(B) {}, f(A_B) {} values (expected {} x {})",
                    n, fB.size(), fAB.size(), k, n));
  std::vector<std::size_t> all(n);
  for (std::size_t j = 0; j < n; ++j) all[j] = j;
  const Raw point = estimate(fA, fB, fAB, k, n, all);
  SobolIndices out;
  out.n = n;
  out.variance = point.variance;
  out.s1 = point.s1;
  out.st = point.st;
  out.sum_s1 = 0.0;
  for (double v : point.s1) out.sum_s1 += v;
  if (k == 0) out.sum_s1 = kNaN;
  out.s1_se.assign(k, kNaN);
  out.st_se.assign(k, kNaN);
  out.sum_s1_se = kNaN;
  if (n < 2 || !(point.variance > 0.0) || resamples < 2) return out;
  // Bootstrap: resample b draws n row indices from its own Philox counters.
  std::vector<std::vector<double>> bs1(k), bst(k);
  std::vector<double> bsum;
  std::vector<std::size_t> rows(n);
  const std::uint64_t key[2] = {seed, 0};
  for (std::size_t b = 0; b < resamples; ++b) {
    for (std::size_t j = 0; j < n; j += 4) {
      const std::uint64_t counter[4] = {kSensitivityBootstrapStream, b, j / 4, 0};
      const PhiloxBlock w = philox4x64_10(counter, key);
      for (std::size_t q = 0; q < 4 && j + q < n; ++q)
        rows[j + q] = std::min(
            static_cast<std::size_t>(uniform_from_bits(w.w[q]) * static_cast<double>(n)), n - 1);
    }
    const Raw r = estimate(fA, fB, fAB, k, n, rows);
    if (!(r.variance > 0.0)) continue;
    double sum = 0.0;
    for (std::size_t i = 0; i < k; ++i) {
      bs1[i].push_back(r.s1[i]);
      bst[i].push_back(r.st[i]);
      sum += r.s1[i];
    }
    bsum.push_back(sum);
  }
  for (std::size_t i = 0; i < k; ++i) {
    out.s1_se[i] = sd(bs1[i]);
    out.st_se[i] = sd(bst[i]);
  }
  out.sum_s1_se = sd(bsum);
  return out;
}

std::vector<double> base_point(SamplingMethod method, std::uint64_t seed,
                               const std::vector<std::uint64_t>& streams, std::uint64_t j,
                               int matrix) {
  const std::size_t k = streams.size();
  std::vector<double> u(k);
  if (method == SamplingMethod::Sobol) {
    const std::vector<double> x = scrambled_sobol_point(seed, 0, j, 2 * k);
    std::copy_n(x.begin() + static_cast<std::ptrdiff_t>(matrix == 0 ? 0 : k), k, u.begin());
    return u;
  }
  const MemberRng rng(seed, j);
  for (std::size_t i = 0; i < k; ++i)
    u[i] = rng.uniform(streams[i], static_cast<std::uint64_t>(matrix == 0 ? 0 : 1));
  return u;
}

SensitivityDesign make_sensitivity_design(const PreparedEnsemble& p, std::int64_t base_points) {
  const EnsembleConfig& c = p.config;
  if (base_points < 2)
    throw InputError(fmt::format("--sensitivity {}: needs at least 2 base points", base_points));
  SensitivityDesign d;
  d.base_points = base_points;
  if (p.dates.size() > 1) {
    d.weather_factor = true;
    d.factors.emplace_back("weather");
    d.factor_parameters.emplace_back(
        c.flight.atmosphere.model == flight::AtmosphereModel::Grid
            ? fmt::format("{} (cycle, valid time, forecast member) draws", p.dates.size())
            : fmt::format("{} sounding dates", p.dates.size()));
    d.streams.push_back(static_cast<std::uint64_t>(Stream::DateChoice));
  }
  // One factor per distinct stream: a deviate group draws on its lowest id's.
  for (const UncertainParameter& u : c.uncertain) {
    int stream_id = u.id;
    if (!u.deviate.empty())
      for (const UncertainParameter& o : c.uncertain)
        if (o.deviate == u.deviate) stream_id = std::min(stream_id, o.id);
    const std::uint64_t stream =
        static_cast<std::uint64_t>(Stream::ParameterBase) + static_cast<std::uint64_t>(stream_id);
    const auto it = std::find(d.streams.begin(), d.streams.end(), stream);
    if (it != d.streams.end()) {
      const auto f = static_cast<std::size_t>(it - d.streams.begin());
      d.factor_parameters[f] += ", " + u.name;
      d.factor_of_parameter.push_back(f);
      continue;
    }
    d.factor_of_parameter.push_back(d.factors.size());
    d.factors.push_back(u.deviate.empty() ? u.name : u.deviate);
    d.factor_parameters.push_back(u.name);
    d.streams.push_back(stream);
  }
  if (d.factors.empty())
    throw InputError(fmt::format(
        "{}: --sensitivity: the ensemble has no factor (one weather draw and no uncertain "
        "parameter)",
        c.source.string()));
  return d;
}

flight::FlightConfig design_member_config(const PreparedEnsemble& p, const SensitivityDesign& d,
                                          std::int64_t id, std::int64_t* date_index,
                                          std::vector<double>* sampled) {
  const EnsembleConfig& c = p.config;
  const std::size_t k = d.k();
  const auto row = static_cast<std::uint64_t>(id) / (k + 2);
  const auto col = static_cast<std::size_t>(static_cast<std::uint64_t>(id) % (k + 2));
  std::vector<double> u = base_point(c.sampling.method, c.seed, d.streams, row, col == 1 ? 1 : 0);
  if (col >= 2) {
    const std::vector<double> b = base_point(c.sampling.method, c.seed, d.streams, row, 1);
    u[col - 2] = b[col - 2];
  }
  std::size_t di = 0;
  if (d.weather_factor) {
    const auto n = static_cast<double>(p.dates.size());
    di = std::min(static_cast<std::size_t>(u[0] * n), p.dates.size() - 1);
  }
  if (date_index) *date_index = static_cast<std::int64_t>(di);
  std::vector<double> xs;
  for (std::size_t q = 0; q < c.uncertain.size(); ++q)
    xs.push_back(c.uncertain[q].distribution.sample(u[d.factor_of_parameter[q]]));
  if (sampled) *sampled = xs;
  return draw_config(p, di, xs, id);
}

SensitivityResult compute_sensitivity(const PreparedEnsemble& p, const SensitivityDesign& d,
                                      const EnsembleRun& r) {
  SensitivityResult s;
  s.design = d;
  s.method = p.config.sampling.method;
  s.seed = p.config.seed;
  const std::size_t k = d.k(), N = static_cast<std::size_t>(d.base_points);
  if (r.members.size() != N * (k + 2))
    throw std::invalid_argument(fmt::format("compute_sensitivity: {} flights, the design has {}",
                                            r.members.size(), N * (k + 2)));
  auto rec = [&](std::size_t j, std::size_t col) -> const MemberRecord& {
    return r.members[j * (k + 2) + col];
  };
  for (std::size_t j = 0; j < N; ++j)
    for (std::size_t col = 0; col < k + 2; ++col)
      if (!rec(j, col).kept) {
        ++s.rows_with_unkept;
        break;
      }
  for (const char* key : kSensitivityOutputs) {
    std::vector<double> fA, fB;
    std::vector<std::vector<double>> ab(k);
    for (std::size_t j = 0; j < N; ++j) {
      bool ok = true;
      for (std::size_t col = 0; col < k + 2 && ok; ++col)
        ok = rec(j, col).kept && std::isfinite(output_value(rec(j, col), key));
      if (!ok) continue;
      fA.push_back(output_value(rec(j, 0), key));
      fB.push_back(output_value(rec(j, 1), key));
      for (std::size_t i = 0; i < k; ++i) ab[i].push_back(output_value(rec(j, 2 + i), key));
    }
    if (fA.size() < 2) continue;
    std::vector<double> fab;
    for (const auto& v : ab) fab.insert(fab.end(), v.begin(), v.end());
    s.outputs.emplace_back(key);
    s.indices.push_back(sobol_indices(fA, fB, fab, k, p.config.seed));
  }
  return s;
}

void write_sensitivity(const io::H5Location& root, const SensitivityResult& s) {
  io::H5Group g = root.group("sensitivity").group("sobol");
  const std::size_t k = s.design.k(), no = s.outputs.size();
  g.write("factors", s.design.factors, "rows: factors (weather draw, parameters, deviate groups)",
          {"factor"});
  g.write("factor_parameters", s.design.factor_parameters,
          "what each factor draws: the parameters of its uniform, or the weather draws",
          {"factor"});
  g.write("outputs", s.outputs, "columns: outputs", {"output"});
  std::vector<double> s1, s1e, st, ste, n, var, sum, sume;
  for (std::size_t i = 0; i < k; ++i)
    for (std::size_t o = 0; o < no; ++o) {
      s1.push_back(s.indices[o].s1[i]);
      s1e.push_back(s.indices[o].s1_se[i]);
      st.push_back(s.indices[o].st[i]);
      ste.push_back(s.indices[o].st_se[i]);
    }
  for (const SobolIndices& x : s.indices) {
    n.push_back(static_cast<double>(x.n));
    var.push_back(x.variance);
    sum.push_back(x.sum_s1);
    sume.push_back(x.sum_s1_se);
  }
  g.write_2d("S1", s1, k, no, "1", "first-order Sobol' index [factor][output]",
             {"factor", "output"});
  g.write_2d("S1_mcse", s1e, k, no, "1", "its Monte Carlo error (bootstrap, one sigma)",
             {"factor", "output"});
  g.write_2d("ST", st, k, no, "1", "total-effect Sobol' index [factor][output]",
             {"factor", "output"});
  g.write_2d("ST_mcse", ste, k, no, "1", "its Monte Carlo error (bootstrap, one sigma)",
             {"factor", "output"});
  g.write("S1_sum", sum, "1", "sum of the first-order indices per output", {"output"});
  g.write("S1_sum_mcse", sume, "1", "its Monte Carlo error (bootstrap, one sigma)", {"output"});
  g.write("n", n, "1", "base rows used per output (all k + 2 flights kept, with a value)",
          {"output"});
  g.write("variance", var, "see output",
          "V: sample variance of f(A) and f(B) over the rows used (output units squared)",
          {"output"});
  g.attribute("base_points", static_cast<std::int64_t>(s.design.base_points));
  g.attribute("factors_k", static_cast<std::int64_t>(k));
  g.attribute("flights", static_cast<std::int64_t>(s.design.flights()));
  g.attribute("rows_with_unkept_flight", static_cast<std::int64_t>(s.rows_with_unkept));
  g.attribute("design",
              "Saltelli 2002/2010 radial (pick-freeze): A, B and A_B^(i) (A with column i of B); "
              "flight id m is row m div (k + 2) of matrix m mod (k + 2) (0 A, 1 B, 2 + i A_B^(i))");
  g.attribute("base_point_method",
              s.method == SamplingMethod::Sobol
                  ? std::string("sobol: one scrambled Sobol' sequence of dimension 2k (replicate "
                                "0), A the first k coordinates, B the next k")
                  : std::string("random: Philox key (seed, row), each factor's stream, draw 0 for "
                                "A and 1 for B"));
  g.attribute("sampling_method", method_name(s.method));
  g.attribute("seed", static_cast<std::int64_t>(s.seed));
  g.attribute("estimator_first_order", kFirstOrderEstimator);
  g.attribute("estimator_total", kTotalEstimator);
  g.attribute("error_method", kSensitivityErrorMethod);
  g.attribute("bootstrap_resamples", static_cast<std::int64_t>(kBootstrapResamples));
  g.attribute("failed_rows",
              "a row enters an output only when all its k + 2 flights are kept and have a "
              "value; other rows are dropped whole (n counts the rows used)");
}

nlohmann::json sensitivity_json(const SensitivityResult& s) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json outs = nlohmann::json::object();
  for (std::size_t o = 0; o < s.outputs.size(); ++o) {
    const SobolIndices& x = s.indices[o];
    nlohmann::json f = nlohmann::json::object();
    for (std::size_t i = 0; i < s.design.k(); ++i)
      f[s.design.factors[i]] = {{"S1", num(x.s1[i])},
                                {"S1_mcse", num(x.s1_se[i])},
                                {"ST", num(x.st[i])},
                                {"ST_mcse", num(x.st_se[i])}};
    outs[s.outputs[o]] = {{"n", x.n},
                          {"variance", num(x.variance)},
                          {"S1_sum", num(x.sum_s1)},
                          {"S1_sum_mcse", num(x.sum_s1_se)},
                          {"factors", f}};
  }
  return {{"base_points", s.design.base_points},
          {"flights", s.design.flights()},
          {"factors", s.design.factors},
          {"factor_parameters", s.design.factor_parameters},
          {"rows_with_unkept_flight", s.rows_with_unkept},
          {"sampling_method", method_name(s.method)},
          {"estimator_first_order", kFirstOrderEstimator},
          {"estimator_total", kTotalEstimator},
          {"error_method", kSensitivityErrorMethod},
          {"outputs", outs}};
}

std::string sensitivity_report(const SensitivityResult& s) {
  const std::size_t k = s.design.k();
  std::string out = fmt::format(
      "Sobol' sensitivity: {} base points x (k = {} factors + 2) = {} flights ({} base points), "
      "{} row(s) with a flight not kept (dropped)\n",
      s.design.base_points, k, s.design.flights(), method_name(s.method), s.rows_with_unkept);
  out += "  S1 first order (Saltelli 2010), ST total (Jansen 1999), +- bootstrap one sigma\n";
  std::size_t w = 8;
  for (const std::string& f : s.design.factors) w = std::max(w, f.size());
  auto cell = [](double v, double e) {
    if (!std::isfinite(v)) return std::string("-");
    return fmt::format("{:.2f}+-{:.2f}", v, e);
  };
  for (std::size_t o = 0; o < s.outputs.size(); ++o) {
    const SobolIndices& x = s.indices[o];
    out += fmt::format("  {} ({} rows; sum S1 = {}):\n", s.outputs[o], x.n,
                       cell(x.sum_s1, x.sum_s1_se));
    for (std::size_t i = 0; i < k; ++i)
      out += fmt::format("    {:<{}}  S1 {:>11}  ST {:>11}\n", s.design.factors[i], w,
                         cell(x.s1[i], x.s1_se[i]), cell(x.st[i], x.st_se[i]));
  }
  out +=
      "  (the statistics above are over every design flight: each is distributed as a member, "
      "but they are not independent, so their Monte Carlo errors are not valid)\n";
  return out;
}

}  // namespace sabat::ensemble
