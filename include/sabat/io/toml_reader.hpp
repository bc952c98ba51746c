#pragma once
// Strict reading of TOML tables: every key read is marked; finish() rejects
// the keys nobody read (typos are errors, not silently ignored). Errors name
// file, line, full key, value and what was expected:
//   ensembles/x.toml:12: balloon.volume_m3 = -3: must be > 0

#include <toml++/toml.h>

#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "sabat/core/keys.hpp"

namespace sabat::io {

class TableReader {
 public:
  //! prefix: the dotted path of this table ("" for the root), for messages.
  TableReader(const toml::table& table, std::string file, std::string prefix = "");

  bool has(const std::string& key) const;

  //! Numbers (integers accepted for doubles). Optional forms return nullopt when absent.
  std::optional<double> get_double(const std::string& key);
  double get_double(const std::string& key, double fallback);
  double require_double(const std::string& key);
  std::optional<long long> get_int(const std::string& key);
  long long get_int(const std::string& key, long long fallback);
  std::optional<bool> get_bool(const std::string& key);
  bool get_bool(const std::string& key, bool fallback);
  std::optional<std::string> get_string(const std::string& key);
  std::string get_string(const std::string& key, const std::string& fallback);
  std::string require_string(const std::string& key);
  //! Array of numbers / strings.
  std::optional<std::vector<double>> get_double_array(const std::string& key);
  std::optional<std::vector<long long>> get_int_array(const std::string& key);
  std::optional<std::vector<std::string>> get_string_array(const std::string& key);

  //! Sub-table (nullopt if absent). The returned reader must be finish()ed.
  std::optional<TableReader> table(const std::string& key);
  //! Array of tables ([[x]]); empty if absent.
  std::vector<TableReader> table_array(const std::string& key);

  //! Throws InputError for the first key that was never read.
  void finish() const;

  //! InputError "file:line: prefix.key = value: what" for a key of this table.
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  //! The same without a value (for constraints between keys).
  [[noreturn]] void fail_table(const std::string& what) const;

  //! The number at key (fallback when absent), checked against b when given.
  double get_double(const std::string& key, double fallback, const Bounds& b);
  //! Throws via fail() when v is outside b ("must be in (0, 3000000]").
  void check(const std::string& key, double v, const Bounds& b) const;
  //! Checks: throw via fail() when violated.
  void check_positive(const std::string& key, double v) const;                     // > 0
  void check_nonnegative(const std::string& key, double v) const;                  // >= 0
  void check_range(const std::string& key, double v, double lo, double hi) const;  // [lo, hi]

  const std::string& file() const { return file_; }
  std::string full_key(const std::string& key) const;
  int line_of(const std::string& key) const;
  const toml::table& raw() const { return *table_; }

 private:
  const toml::node* node(const std::string& key);
  //! InputError naming the key when s holds a NUL character.
  void check_no_nul(const std::string& key, const std::string& s) const;
  const toml::table* table_;
  std::string file_;
  std::string prefix_;
  std::set<std::string> used_;
};

//! The kinds of input file, each for its own command (a campaign file,
//! docs/forecast.md, has [site], [data] or [forecast]).
enum class InputKind { Flight, Ensemble, Window, Campaign };
//! InputError "SOURCE: this is an ensemble file (it has `members`), not a
//! flight file: run it with `sabat ensemble SOURCE`" when the top-level keys
//! show that the file is of another kind than `expected` (a window file has
//! [candidates] or [mission]; an ensemble file `flight`, `members`,
//! `duration_s`, [soundings], [statistics] or [[uncertain]]; a flight file
//! [launch], [balloon], [gas], ... and no `flight`). Silent otherwise: the
//! strict reader then names any unknown key.
void check_input_kind(const toml::table& table, const std::string& source, InputKind expected);

//! Parses TOML text; syntax errors become InputError with file:line:column.
toml::table parse_toml(const std::string& text, const std::string& source);
//! The text of an input file; InputError "PATH: cannot open WHAT" when it
//! is missing or unreadable, "PATH: is a directory; expected WHAT" for a folder.
std::string read_input_text(const std::filesystem::path& path, const std::string& what);
//! Reads and parses a file (InputError if missing/unreadable).
toml::table parse_toml_file(const std::string& path);

}  // namespace sabat::io
