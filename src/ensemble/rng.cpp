#include "sabat/ensemble/rng.hpp"

#include <Random123/philox.h>

#include <cmath>
#include <limits>

namespace sabat::ensemble {

PhiloxBlock philox4x64_10(const std::uint64_t counter[4], const std::uint64_t key[2]) {
  using Gen = r123::Philox4x64_R<10>;
  Gen gen;
  Gen::ctr_type c = {{counter[0], counter[1], counter[2], counter[3]}};
  Gen::key_type k = {{key[0], key[1]}};
  const Gen::ctr_type r = gen(c, k);
  return PhiloxBlock{{r[0], r[1], r[2], r[3]}};
}

double uniform_from_bits(std::uint64_t x) {
  return (static_cast<double>(x >> 12) + 0.5) * 0x1.0p-52;
}

double MemberRng::uniform(std::uint64_t stream, std::uint64_t draw) const {
  const std::uint64_t ctr[4] = {stream, draw, 0, 0};
  const std::uint64_t key[2] = {seed_, member_};
  return uniform_from_bits(philox4x64_10(ctr, key).w[0]);
}

double MemberRng::normal(std::uint64_t stream, std::uint64_t draw) const {
  return normal_quantile(uniform(stream, draw));
}

std::uint64_t MemberRng::index(std::uint64_t stream, std::uint64_t n, std::uint64_t draw) const {
  if (n <= 1) return 0;
  const double u = uniform(stream, draw);
  auto i = static_cast<std::uint64_t>(u * static_cast<double>(n));
  return i < n ? i : n - 1;
}

double normal_cdf(double x) {
  return 0.5 * std::erfc(-x / std::sqrt(2.0));
}
double normal_sf(double x) {
  return 0.5 * std::erfc(x / std::sqrt(2.0));
}

double normal_quantile(double p) {
  if (std::isnan(p) || p < 0.0 || p > 1.0) return std::numeric_limits<double>::quiet_NaN();
  if (p == 0.0) return -std::numeric_limits<double>::infinity();
  if (p == 1.0) return std::numeric_limits<double>::infinity();
  // Acklam's rational approximation (P. J. Acklam, "An algorithm for
  // computing the inverse normal cumulative distribution function", 2003).
  static constexpr double a[6] = {-3.969683028665376e+01, 2.209460984245205e+02,
                                  -2.759285104469687e+02, 1.383577518672690e+02,
                                  -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[5] = {-5.447609879822406e+01, 1.615858368580409e+02,
                                  -1.556989798598866e+02, 6.680131188771972e+01,
                                  -1.328068155288572e+01};
  static constexpr double c[6] = {-7.784894002430293e-03, -3.223964580411365e-01,
                                  -2.400758277161838e+00, -2.549732539343734e+00,
                                  4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[4] = {7.784695709041462e-03, 3.224671290700398e-01,
                                  2.445134137142996e+00, 3.754408661907416e+00};
  constexpr double p_low = 0.02425;
  double x = 0.0;
  // Work with the smaller tail probability for accuracy in the upper tail.
  const bool upper = p > 0.5;
  const double q_tail = upper ? 1.0 - p : p;  // exact for p > 0.5 (Sterbenz)
  if (q_tail < p_low) {
    const double q = std::sqrt(-2.0 * std::log(q_tail));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
    // x is the lower-tail quantile of q_tail here.
  } else {
    const double q = q_tail - 0.5;
    const double r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  }
  // x approximates Phi^-1(q_tail) (<= 0). One Halley step on the lower tail.
  const double e = normal_cdf(x) - q_tail;
  const double u = e * std::sqrt(2.0 * 3.14159265358979323846) * std::exp(0.5 * x * x);
  x = x - u / (1.0 + 0.5 * x * u);
  return upper ? -x : x;
}

}  // namespace sabat::ensemble
