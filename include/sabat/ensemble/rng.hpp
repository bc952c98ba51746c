#pragma once
// Counter-based random numbers for the ensemble (Random123 Philox4x64-10).
//
// Every random number of a member is a pure function of
//   key     = (master seed, member id)
//   counter = (stream id, draw index, 0, 0)
// so a member's draws do not depend on the thread that runs it, on the order
// members are run in, or on how many draws other streams consume: adding a
// draw to one stream shifts no other, and `--member K` replays member K
// exactly. Streams are fixed numbers (Stream below); each uncertain
// parameter has its own stream, numbered by the parameter's fixed id
// (parameters.hpp), not by its position in the ensemble file.
//
// Transforms (no std::*_distribution, whose output differs between standard
// libraries):
//   uniform  u = (top 52 bits + 1/2) 2^-52, in the OPEN interval (0, 1)
//            (2^-53 <= u <= 1 - 2^-53, both exact doubles);
//   normal   inverse CDF: Acklam's rational approximation (relative error
//            1.15e-9) refined by one Halley step on erfc, |error| < 1e-15
//            in the central region, full relative accuracy in the tails
//            down to u = 2^-53;
//   others   (truncated normal, lognormal, uniform range) in distribution.hpp,
//            all by inverse CDF from ONE uniform per draw.

#include <cstdint>

namespace sabat::ensemble {

//! Fixed stream numbers: never renumber (outputs name the scheme).
enum class Stream : std::uint64_t {
  DateChoice = 1,        //!< which sounding date a member flies (draw = "random")
  ParameterBase = 1000,  //!< + parameter id: one stream per uncertain parameter
};

//! Description stored in output files.
inline constexpr const char* kRngScheme =
    "Random123 Philox4x64-10; key = (seed, member id); counter = (stream, draw, 0, 0); "
    "uniform = ((word0 >> 12) + 0.5) * 2^-52; normal = inverse CDF (Acklam + Halley step); "
    "streams: date_choice = 1, parameter = 1000 + parameter id";

//! The raw generator: Philox4x64-10 of (counter, key).
struct PhiloxBlock {
  std::uint64_t w[4];
};
PhiloxBlock philox4x64_10(const std::uint64_t counter[4], const std::uint64_t key[2]);

//! Random numbers of one member. Cheap to construct; const and thread-safe.
class MemberRng {
 public:
  MemberRng(std::uint64_t seed, std::uint64_t member_id) : seed_(seed), member_(member_id) {}

  //! Uniform in (0, 1) of draw `draw` of stream `stream`.
  double uniform(std::uint64_t stream, std::uint64_t draw = 0) const;
  double uniform(Stream s, std::uint64_t draw = 0) const {
    return uniform(static_cast<std::uint64_t>(s), draw);
  }
  //! Standard normal (inverse CDF of uniform(stream, draw)).
  double normal(std::uint64_t stream, std::uint64_t draw = 0) const;
  //! Integer uniform in [0, n) (n > 0), from uniform(stream, draw).
  std::uint64_t index(std::uint64_t stream, std::uint64_t n, std::uint64_t draw = 0) const;

  std::uint64_t seed() const { return seed_; }
  std::uint64_t member() const { return member_; }

 private:
  std::uint64_t seed_;
  std::uint64_t member_;
};

//! u in (0, 1) from the top 52 bits of a 64-bit word.
double uniform_from_bits(std::uint64_t x);

//! Standard normal CDF Phi(x) = erfc(-x / sqrt 2) / 2.
double normal_cdf(double x);
//! Standard normal upper tail Q(x) = 1 - Phi(x), accurate for large x.
double normal_sf(double x);
//! Inverse of Phi on (0, 1); -inf at 0, +inf at 1, NaN outside [0, 1].
double normal_quantile(double p);

}  // namespace sabat::ensemble
