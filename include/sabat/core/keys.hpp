#pragma once
// The building blocks of the key tables (flight/keys.hpp, ensemble and window
// files): physical bounds of a number with their check and their text, and
// enum <-> string tables written once.
//
// A bound is closed ([lo, hi]) or open ((lo, hi)) at each end; an infinite
// end is no bound. Messages print numbers shortest-roundtrip ("-0.1", not
// "-0.10000000000000001").

#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

namespace sabat {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

struct Bounds {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;  //!< lo itself is excluded
  bool hi_open = false;  //!< hi itself is excluded

  //! (0, hi]
  static constexpr Bounds positive(double hi_ = kInf) { return {0.0, hi_, true, false}; }
  //! [0, hi]
  static constexpr Bounds nonnegative(double hi_ = kInf) { return {0.0, hi_, false, false}; }
  //! [lo, hi]
  static constexpr Bounds closed(double lo_, double hi_) { return {lo_, hi_, false, false}; }

  bool contains(double v) const {
    if (!std::isfinite(v)) return false;
    const bool above = lo_open ? v > lo : v >= lo;
    const bool below = hi_open ? v < hi : v <= hi;
    return above && below;
  }
  //! "in (0, 3e+06]", "> 0", "in [-90, 90]", "any finite number".
  std::string text() const;
  //! "" when v is within the bounds, else "must be a finite number" or
  //! "must be in (0, 3e+06]".
  std::string violation(double v) const;
};

//! A number as the messages print it: shortest round-trip ("0.45", "1e-09").
std::string format_number(double v);

//! One row of an enum <-> string table.
template <class E>
struct EnumName {
  E value;
  std::string_view name;         //!< as written in files
  std::string_view description;  //!< for messages and docs ("" allowed)
};

//! The name of `v` in `table` ("" when the table lacks it, a programming error).
template <class E, std::size_t N>
constexpr std::string_view enum_name(const std::array<EnumName<E>, N>& table, E v) {
  for (const EnumName<E>& e : table)
    if (e.value == v) return e.name;
  return {};
}

//! The value named `s`, nullopt when unknown.
template <class E, std::size_t N>
constexpr std::optional<E> parse_enum(const std::array<EnumName<E>, N>& table, std::string_view s) {
  for (const EnumName<E>& e : table)
    if (e.name == s) return e.value;
  return std::nullopt;
}

//! "expected \"us76\" (US Standard Atmosphere 1976) or \"sounding\" (...)".
template <class E, std::size_t N>
std::string enum_expected(const std::array<EnumName<E>, N>& table) {
  std::string s = "expected ";
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) s += i + 1 == N ? " or " : ", ";
    s += '"';
    s += table[i].name;
    s += '"';
    if (!table[i].description.empty()) {
      s += " (";
      s += table[i].description;
      s += ')';
    }
  }
  return s;
}

}  // namespace sabat
