#include "sabat/ensemble/distribution.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "sabat/ensemble/rng.hpp"

namespace sabat::ensemble {

std::string_view to_string(DistributionKind k) {
  return enum_name(kDistributionKinds, k);
}

DistributionKind parse_distribution_kind(std::string_view s) {
  if (const auto k = parse_enum(kDistributionKinds, s)) return *k;
  throw std::invalid_argument(
      fmt::format("unknown distribution '{}': {}", s, enum_expected(kDistributionKinds)));
}

Distribution Distribution::fixed(double v) {
  Distribution d;
  d.kind = DistributionKind::Fixed;
  d.value = v;
  return d;
}
Distribution Distribution::normal(double mean, double sigma) {
  Distribution d;
  d.kind = DistributionKind::Normal;
  d.mean = mean;
  d.sigma = sigma;
  return d;
}
Distribution Distribution::truncated_normal(double mean, double sigma, double lo, double hi) {
  Distribution d;
  d.kind = DistributionKind::TruncatedNormal;
  d.mean = mean;
  d.sigma = sigma;
  d.min = lo;
  d.max = hi;
  return d;
}
Distribution Distribution::uniform(double lo, double hi) {
  Distribution d;
  d.kind = DistributionKind::Uniform;
  d.min = lo;
  d.max = hi;
  return d;
}
Distribution Distribution::lognormal(double median, double sigma_ln) {
  Distribution d;
  d.kind = DistributionKind::Lognormal;
  d.median = median;
  d.sigma_ln = sigma_ln;
  return d;
}

namespace {
// Standardised truncation bounds and the lower-tail form: returns (a, b, flip)
// with a < b and, when flip, x = -(sample of [a, b]).
struct TruncForm {
  double a, b;
  bool flip;
};
TruncForm trunc_form(const Distribution& d) {
  double a = (d.min - d.mean) / d.sigma;
  double b = (d.max - d.mean) / d.sigma;
  if (a > 0.0) return TruncForm{-b, -a, true};  // both in the upper tail: mirror
  return TruncForm{a, b, false};
}
}  // namespace

std::string Distribution::check() const {
  auto finite = [](double v) { return std::isfinite(v); };
  switch (kind) {
    case DistributionKind::Fixed:
      if (!finite(value)) return fmt::format("value = {}: must be finite", value);
      return {};
    case DistributionKind::Normal:
      if (!finite(mean)) return fmt::format("mean = {}: must be finite", mean);
      if (!finite(sigma) || sigma < 0.0) return fmt::format("sigma = {}: must be >= 0", sigma);
      return {};
    case DistributionKind::TruncatedNormal: {
      if (!finite(mean)) return fmt::format("mean = {}: must be finite", mean);
      if (!finite(sigma) || sigma <= 0.0)
        return fmt::format("sigma = {}: must be > 0 (use fixed for sigma = 0)", sigma);
      if (std::isnan(min) || std::isnan(max) || !(min < max))
        return fmt::format("min = {}, max = {}: must have min < max", min, max);
      const TruncForm t = trunc_form(*this);
      const double mass = normal_cdf(t.b) - normal_cdf(t.a);
      if (!(mass > 1e-100))
        return fmt::format(
            "[min, max] = [{}, {}] holds probability {:.3g} of normal(mean={}, "
            "sigma={}): must be > 1e-100",
            min, max, mass, mean, sigma);
      return {};
    }
    case DistributionKind::Uniform:
      if (!finite(min) || !finite(max) || !(min < max))
        return fmt::format("min = {}, max = {}: must be finite with min < max", min, max);
      // A draw is min + u (max - min): the width must be finite too (over
      // +-1e308 it overflows to inf and every draw is inf or NaN).
      if (!finite(max - min))
        return fmt::format("min = {}, max = {}: max - min overflows (must be finite)", min, max);
      return {};
    case DistributionKind::Lognormal:
      if (!finite(median) || median <= 0.0) return fmt::format("median = {}: must be > 0", median);
      if (!finite(sigma_ln) || sigma_ln < 0.0)
        return fmt::format("sigma_ln = {}: must be >= 0", sigma_ln);
      return {};
  }
  return "unknown distribution";
}

double Distribution::sample(double u) const {
  switch (kind) {
    case DistributionKind::Fixed:
      return value;
    case DistributionKind::Normal:
      return sigma == 0.0 ? mean : mean + sigma * normal_quantile(u);
    case DistributionKind::TruncatedNormal: {
      const TruncForm t = trunc_form(*this);
      const double pa = normal_cdf(t.a);
      const double pb = normal_cdf(t.b);
      double z = normal_quantile(pa + u * (pb - pa));
      // Rounding can put z a hair outside [a, b]: clamp.
      z = std::fmin(std::fmax(z, t.a), t.b);
      if (t.flip) z = -z;
      double x = mean + sigma * z;
      return std::fmin(std::fmax(x, min), max);
    }
    case DistributionKind::Uniform:
      return min + u * (max - min);
    case DistributionKind::Lognormal:
      return sigma_ln == 0.0 ? median : median * std::exp(sigma_ln * normal_quantile(u));
  }
  return std::nan("");
}

double Distribution::theoretical_mean() const {
  switch (kind) {
    case DistributionKind::Fixed:
      return value;
    case DistributionKind::Normal:
      return mean;
    case DistributionKind::TruncatedNormal: {
      const double a = (min - mean) / sigma, b = (max - mean) / sigma;
      const double phi_a = std::isfinite(a) ? std::exp(-0.5 * a * a) : 0.0;
      const double phi_b = std::isfinite(b) ? std::exp(-0.5 * b * b) : 0.0;
      const double z = normal_cdf(b) - normal_cdf(a);
      return mean + sigma * (phi_a - phi_b) / (std::sqrt(2.0 * 3.14159265358979323846) * z);
    }
    case DistributionKind::Uniform:
      return 0.5 * (min + max);
    case DistributionKind::Lognormal:
      return median * std::exp(0.5 * sigma_ln * sigma_ln);
  }
  return std::nan("");
}

double Distribution::theoretical_std() const {
  switch (kind) {
    case DistributionKind::Fixed:
      return 0.0;
    case DistributionKind::Normal:
      return sigma;
    case DistributionKind::TruncatedNormal: {
      const double a = (min - mean) / sigma, b = (max - mean) / sigma;
      const double s2pi = std::sqrt(2.0 * 3.14159265358979323846);
      const double phi_a = std::isfinite(a) ? std::exp(-0.5 * a * a) / s2pi : 0.0;
      const double phi_b = std::isfinite(b) ? std::exp(-0.5 * b * b) / s2pi : 0.0;
      const double aphi = std::isfinite(a) ? a * phi_a : 0.0;
      const double bphi = std::isfinite(b) ? b * phi_b : 0.0;
      const double z = normal_cdf(b) - normal_cdf(a);
      const double r = (phi_a - phi_b) / z;
      return sigma * std::sqrt(1.0 + (aphi - bphi) / z - r * r);
    }
    case DistributionKind::Uniform:
      return (max - min) / std::sqrt(12.0);
    case DistributionKind::Lognormal: {
      const double s2 = sigma_ln * sigma_ln;
      return median * std::sqrt((std::exp(s2) - 1.0) * std::exp(s2));
    }
  }
  return std::nan("");
}

std::string Distribution::describe() const {
  switch (kind) {
    case DistributionKind::Fixed:
      return fmt::format("fixed(value={})", value);
    case DistributionKind::Normal:
      return fmt::format("normal(mean={}, sigma={})", mean, sigma);
    case DistributionKind::TruncatedNormal:
      return fmt::format("truncated-normal(mean={}, sigma={}, min={}, max={})", mean, sigma, min,
                         max);
    case DistributionKind::Uniform:
      return fmt::format("uniform(min={}, max={})", min, max);
    case DistributionKind::Lognormal:
      return fmt::format("lognormal(median={}, sigma_ln={})", median, sigma_ln);
  }
  return "unknown";
}

}  // namespace sabat::ensemble
