#pragma once
// Key tables of input files: one row per key (TOML table, key, type, unit,
// bounds, default, description), from which the file's reader reads, checks
// and stores each key, and from which the file's docs take their key tables
// (generated between `<!-- keys:TABLE begin (generated) -->` markers, kept in
// step by a test). The ensemble file (ensemble/keys.hpp) and the window file
// (window/keys.hpp) are read through such tables; the flight file has its own
// richer table (flight/keys.hpp: samplable keys) and shares the parsers here
// (read_enum).
//
// A row's slot says where the value goes and, by its type, how it is read:
//   double& (*)(C&)               number, checked against bounds
//   std::int64_t& / uint64_t&     integer, checked against bounds
//   bool&, std::string&           as written
//   std::vector<int>&             integer list, each checked against bounds, not empty
//   std::vector<double>&          number list, likewise
//   EnumSlot<C>                   one of the names of an EnumName table
//   std::monostate                read by the file's own code (a form that is not one
//                                 value, e.g. a file or a table); the row documents it
// Every error names file, line, key, value and what was expected
// ("ensembles/x.toml:22: statistics.grid_step_s = 0: must be in [0.1, 86400]").

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "sabat/core/keys.hpp"
#include "sabat/io/toml_reader.hpp"

namespace sabat::io {

//! Reads the name at `key` (if present) into `out`; an unknown name fails
//! naming the value and every valid name. False when the key is absent.
template <class E, std::size_t N>
bool read_enum(TableReader& t, const std::string& key, const std::array<EnumName<E>, N>& table,
               E& out) {
  const auto s = t.get_string(key);
  if (!s) return false;
  if (const auto v = parse_enum(table, *s)) {
    out = *v;
    return true;
  }
  t.fail(key, enum_expected(table));
}

//! The same for a key that must be given ("is required: expected ..." otherwise).
template <class E, std::size_t N>
E require_enum(TableReader& t, const std::string& key, const std::array<EnumName<E>, N>& table) {
  E v{};
  if (!read_enum(t, key, table, v)) t.fail(key, "is required: " + enum_expected(table));
  return v;
}

//! `"a"`, `"b"` (docs).
template <class E, std::size_t N>
std::string enum_choices(const std::array<EnumName<E>, N>& table) {
  std::string s;
  for (std::size_t i = 0; i < N; ++i)
    s += fmt::format("{}`\"{}\"`", i == 0 ? "" : i + 1 == N ? " or " : ", ", table[i].name);
  return s;
}

//! An enum member of C with its name table, as function pointers (see SABAT_ENUM_SLOT).
template <class C>
struct EnumSlot {
  bool (*read)(TableReader&, const std::string& key, C&);
  std::string_view (*name)(const C&);  //!< the value's name (the default, in docs)
  std::string (*choices)();            //!< the valid names (docs)
};

template <class C>
using KeySlot = std::variant<std::monostate, double& (*)(C&), std::int64_t& (*)(C&),
                             std::uint64_t& (*)(C&), bool& (*)(C&), std::string& (*)(C&),
                             std::vector<int>& (*)(C&), std::vector<double>& (*)(C&), EnumSlot<C>>;

//! The slot of a member of C: SABAT_SLOT(C, statistics.grid_step_s).
#define SABAT_SLOT(C, member) \
  [](C & c_) -> auto& {       \
    return c_.member;         \
  }
//! The slot of an enum member with its EnumName table.
#define SABAT_ENUM_SLOT(C, member, table)                                 \
  ::sabat::io::EnumSlot<C> {                                              \
    [](::sabat::io::TableReader& t_, const std::string& k_, C& c_) {      \
      return ::sabat::io::read_enum(t_, k_, table, c_.member);            \
    },                                                                    \
        [](const C& c_) { return ::sabat::enum_name(table, c_.member); }, \
        [] { return ::sabat::io::enum_choices(table); }                   \
  }

template <class C>
struct Key {
  std::string_view table;  //!< dotted TOML table ("statistics", "mission.thresholds"); "" top level
  std::string_view key;    //!< key within it
  std::string_view unit;   //!< "-" dimensionless, "" not a quantity (names, flags, paths)
  Bounds bounds;           //!< numbers: of the value; lists: of each element
  KeySlot<C> slot;
  std::string_view description = {};   //!< for the docs
  std::string_view bound_reason = {};  //!< why the bound is what it is (messages, docs)
  std::string_view default_text = {};  //!< the default as the docs say it; "" from C{}
  std::string_view type_text = {};     //!< the type as the docs say it; "" from the slot
  //! Numbers: the member holds the file's value times this (a key in hours
  //! into a member in seconds: 3600); bounds and docs are in the file's unit.
  double scale = 1.0;

  std::string name() const {
    return table.empty() ? std::string(key) : fmt::format("{}.{}", table, key);
  }
  //! "" or the violated bound with its reason.
  std::string violation(double v) const {
    std::string why = bounds.violation(v);
    if (!why.empty() && !bound_reason.empty() && std::isfinite(v))
      why += fmt::format(" ({})", bound_reason);
    return why;
  }
};

namespace detail {
std::optional<std::vector<int>> read_int_list(TableReader& t, const std::string& key,
                                              const Bounds& b);
std::optional<std::vector<double>> read_number_list(TableReader& t, const std::string& key,
                                                    const Bounds& b);
std::string markdown_row(std::string_view key, std::string_view type, std::string_view unit,
                         const std::string& default_text, const std::string& bounds,
                         std::string_view description);
std::string markdown_head();
std::string number_text(double v);
}  // namespace detail

//! Reads one row's key from t (the reader of its table) into c, if present.
template <class C>
void read_key(TableReader& t, const Key<C>& k, C& c) {
  const std::string key(k.key);
  const auto check_int = [&](long long v) {
    if (const std::string why = k.violation(static_cast<double>(v)); !why.empty()) t.fail(key, why);
  };
  std::visit(
      [&](const auto& slot) {
        using S = std::decay_t<decltype(slot)>;
        if constexpr (std::is_same_v<S, std::monostate>) {
        } else if constexpr (std::is_same_v<S, EnumSlot<C>>) {
          slot.read(t, key, c);
        } else if constexpr (std::is_same_v<S, double& (*)(C&)>) {
          if (const auto v = t.get_double(key)) {
            if (const std::string why = k.violation(*v); !why.empty()) t.fail(key, why);
            slot(c) = *v * k.scale;
          }
        } else if constexpr (std::is_same_v<S, std::int64_t& (*)(C&)>) {
          if (const auto v = t.get_int(key)) check_int(*v), slot(c) = *v;
        } else if constexpr (std::is_same_v<S, std::uint64_t& (*)(C&)>) {
          if (const auto v = t.get_int(key))
            check_int(*v), slot(c) = static_cast<std::uint64_t>(*v);
        } else if constexpr (std::is_same_v<S, bool& (*)(C&)>) {
          if (const auto v = t.get_bool(key)) slot(c) = *v;
        } else if constexpr (std::is_same_v<S, std::string& (*)(C&)>) {
          if (auto v = t.get_string(key)) slot(c) = std::move(*v);
        } else if constexpr (std::is_same_v<S, std::vector<int>& (*)(C&)>) {
          if (auto v = detail::read_int_list(t, key, k.bounds)) slot(c) = std::move(*v);
        } else {
          if (auto v = detail::read_number_list(t, key, k.bounds)) slot(c) = std::move(*v);
        }
      },
      k.slot);
}

//! Reads every row of `table` into c (rows of other tables are skipped), in row order.
template <class C>
void read_keys(TableReader& t, std::span<const Key<C>> keys, std::string_view table, C& c) {
  for (const Key<C>& k : keys)
    if (k.table == table) read_key(t, k, c);
}

//! The row table.key (a programming error when absent: throws std::logic_error).
template <class C>
const Key<C>& find_key(std::span<const Key<C>> keys, std::string_view table, std::string_view key) {
  for (const Key<C>& k : keys)
    if (k.table == table && k.key == key) return k;
  throw std::logic_error(fmt::format("no key {}.{} in the key table", table, key));
}

//! The tables of the rows, in row order (each once: the rows of a table are
//! consecutive).
template <class C>
std::vector<std::string_view> key_tables(std::span<const Key<C>> keys) {
  std::vector<std::string_view> t;
  for (const Key<C>& k : keys)
    if (t.empty() || t.back() != k.table) t.push_back(k.table);
  return t;
}

//! The markdown table of the rows of `table`: key, type, unit, default,
//! bounds, meaning (defaults from C{}).
template <class C>
std::string keys_markdown(std::span<const Key<C>> keys, std::string_view table) {
  std::string s = detail::markdown_head();
  C d{};
  for (const Key<C>& k : keys) {
    if (k.table != table) continue;
    std::string type(k.type_text), def(k.default_text), bounds;
    std::visit(
        [&](const auto& slot) {
          using S = std::decay_t<decltype(slot)>;
          const auto set = [&](const char* ty, std::string dv, bool bounded) {
            if (type.empty()) type = ty;
            if (def.empty()) def = std::move(dv);
            if (bounded) bounds = k.bounds.text();
          };
          if constexpr (std::is_same_v<S, std::monostate>) {
            if (std::isfinite(k.bounds.lo) || std::isfinite(k.bounds.hi)) bounds = k.bounds.text();
          } else if constexpr (std::is_same_v<S, EnumSlot<C>>) {
            set("string", fmt::format("`\"{}\"`", slot.name(d)), false);
            bounds = slot.choices();
          } else if constexpr (std::is_same_v<S, double& (*)(C&)>) {
            set("number", detail::number_text(slot(d) / k.scale), true);
          } else if constexpr (std::is_same_v<S, std::int64_t& (*)(C&)> ||
                               std::is_same_v<S, std::uint64_t& (*)(C&)>) {
            set("integer", fmt::format("{}", slot(d)), true);
          } else if constexpr (std::is_same_v<S, bool& (*)(C&)>) {
            set("boolean", slot(d) ? "true" : "false", false);
          } else if constexpr (std::is_same_v<S, std::string& (*)(C&)>) {
            set("string", fmt::format("`\"{}\"`", slot(d)), false);
          } else {
            std::string list;
            for (const auto& v : slot(d)) list += (list.empty() ? "" : ", ") + fmt::format("{}", v);
            set(std::is_same_v<S, std::vector<int>& (*)(C&)> ? "list of integers"
                                                             : "list of numbers",
                slot(d).empty() ? "any" : fmt::format("[{}]", list), false);
            bounds = "each " + k.bounds.text();
          }
        },
        k.slot);
    if (!bounds.empty() && !k.bound_reason.empty()) bounds += fmt::format(" ({})", k.bound_reason);
    s += detail::markdown_row(k.key, type, k.unit, def, bounds, k.description);
  }
  return s;
}

}  // namespace sabat::io
