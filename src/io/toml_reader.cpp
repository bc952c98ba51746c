#include "sabat/io/toml_reader.hpp"

#include "toml_tables.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string_view>

#include <fmt/format.h>

#include "sabat/core/error.hpp"
#include "sabat/core/keys.hpp"

namespace sabat::io {

namespace {
std::string render(const toml::node& n) {
  std::ostringstream os;
  if (auto s = n.as_string()) {
    os << '"' << s->get() << '"';
  } else if (auto f = n.as_floating_point()) {
    os << format_number(f->get());  // shortest round-trip: -0.1, not -0.10000000000000001
  } else if (n.is_table()) {
    os << "{table}";
  } else if (n.is_array_of_tables()) {
    os << "[[tables]]";
  } else {
    n.visit([&](auto&& v) { os << v; });
  }
  // Escaped (a TOML string may hold control characters) and capped.
  return quote_input(os.str());
}
const char* type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    default:
      return "a date/time";
  }
}
}  // namespace

TableReader::TableReader(const toml::table& table, std::string file, std::string prefix)
    : table_(&table), file_(std::move(file)), prefix_(std::move(prefix)) {}

bool TableReader::has(const std::string& key) const {
  return table_->contains(key);
}

std::string TableReader::full_key(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

int TableReader::line_of(const std::string& key) const {
  if (const toml::node* n = table_->get(key)) return static_cast<int>(n->source().begin.line);
  return static_cast<int>(table_->source().begin.line);
}

void TableReader::fail(const std::string& key, const std::string& what) const {
  const toml::node* n = table_->get(key);
  if (n) {
    throw InputError(fmt::format("{}: {} = {}: {}", where(file_, line_of(key)), full_key(key),
                                 render(*n), what));
  }
  throw InputError(fmt::format("{}: {}: {}", where(file_, line_of(key)), full_key(key), what));
}

void TableReader::fail_table(const std::string& what) const {
  const int line = static_cast<int>(table_->source().begin.line);
  throw InputError(fmt::format("{}: [{}]: {}", where(file_, line),
                               prefix_.empty() ? "top level" : prefix_, what));
}

const toml::node* TableReader::node(const std::string& key) {
  used_.insert(key);
  return table_->get(key);
}

std::optional<double> TableReader::get_double(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  double v = 0.0;
  if (auto f = n->as_floating_point())
    v = f->get();
  else if (auto i = n->as_integer())
    v = static_cast<double>(i->get());
  else
    fail(key, fmt::format("expected a number, got {}", type_name(*n)));
  if (!std::isfinite(v)) fail(key, "must be a finite number");
  return v;
}
double TableReader::get_double(const std::string& key, double fallback) {
  return get_double(key).value_or(fallback);
}
double TableReader::require_double(const std::string& key) {
  auto v = get_double(key);
  if (!v) fail(key, "is required (a number)");
  return *v;
}
std::optional<long long> TableReader::get_int(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (auto i = n->as_integer()) return i->get();
  if (auto f = n->as_floating_point()) {
    const double d = f->get();
    if (std::floor(d) == d && std::fabs(d) < 9e15) return static_cast<long long>(d);
  }
  fail(key, fmt::format("expected an integer, got {}", type_name(*n)));
}
long long TableReader::get_int(const std::string& key, long long fallback) {
  return get_int(key).value_or(fallback);
}
std::optional<bool> TableReader::get_bool(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (auto b = n->as_boolean()) return b->get();
  fail(key, fmt::format("expected true or false, got {}", type_name(*n)));
}
bool TableReader::get_bool(const std::string& key, bool fallback) {
  return get_bool(key).value_or(fallback);
}
namespace {
//! The text with NUL bytes shown as \0 (messages about them).
std::string visible_nul(std::string_view s) {
  std::string out;
  for (char ch : s) {
    if (ch == '\0')
      out += "\\0";
    else
      out += ch;
  }
  return out;
}
}  // namespace

// A NUL (\u0000 in TOML) inside a string would cut a file name, a station
// or a name short wherever a C string is made of it (open(2), HDF5): refused.
void TableReader::check_no_nul(const std::string& key, const std::string& s) const {
  if (const std::size_t z = s.find('\0'); z != std::string::npos)
    throw InputError(fmt::format(
        "{}: {} = \"{}\": a NUL character (\\u0000) at character {}: names and file names "
        "cannot hold one",
        where(file_, line_of(key)), full_key(key), visible_nul(s), z + 1));
}

std::optional<std::string> TableReader::get_string(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (auto s = n->as_string()) {
    check_no_nul(key, s->get());
    return s->get();
  }
  fail(key, fmt::format("expected a string, got {}", type_name(*n)));
}
std::string TableReader::get_string(const std::string& key, const std::string& fallback) {
  return get_string(key).value_or(fallback);
}
std::string TableReader::require_string(const std::string& key) {
  auto v = get_string(key);
  if (!v) fail(key, "is required (a string)");
  return *v;
}

std::optional<std::vector<double>> TableReader::get_double_array(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const toml::array* a = n->as_array();
  if (!a) fail(key, fmt::format("expected an array of numbers, got {}", type_name(*n)));
  std::vector<double> out;
  for (const toml::node& e : *a) {
    if (auto f = e.as_floating_point())
      out.push_back(f->get());
    else if (auto i = e.as_integer())
      out.push_back(static_cast<double>(i->get()));
    else
      fail(key, fmt::format("expected an array of numbers, found {}", type_name(e)));
  }
  return out;
}
std::optional<std::vector<long long>> TableReader::get_int_array(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const toml::array* a = n->as_array();
  if (!a) fail(key, fmt::format("expected an array of integers, got {}", type_name(*n)));
  std::vector<long long> out;
  for (const toml::node& e : *a) {
    if (auto i = e.as_integer())
      out.push_back(i->get());
    else
      fail(key, fmt::format("expected an array of integers, found {}", type_name(e)));
  }
  return out;
}
std::optional<std::vector<std::string>> TableReader::get_string_array(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const toml::array* a = n->as_array();
  if (!a) {
    if (auto s = n->as_string()) {
      check_no_nul(key, s->get());
      return std::vector<std::string>{s->get()};
    }
    fail(key, fmt::format("expected an array of strings, got {}", type_name(*n)));
  }
  std::vector<std::string> out;
  for (const toml::node& e : *a) {
    if (auto s = e.as_string()) {
      check_no_nul(key, s->get());
      out.push_back(s->get());
    } else
      fail(key, fmt::format("expected an array of strings, found {}", type_name(e)));
  }
  return out;
}

std::optional<TableReader> TableReader::table(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const toml::table* t = n->as_table();
  if (!t) fail(key, fmt::format("expected a table, got {}", type_name(*n)));
  return TableReader(*t, file_, full_key(key));
}

std::vector<TableReader> TableReader::table_array(const std::string& key) {
  const toml::node* n = node(key);
  std::vector<TableReader> out;
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a)
    fail(key,
         fmt::format("expected an array of tables ([[{}]]), got {}", full_key(key), type_name(*n)));
  std::size_t i = 0;
  for (const toml::node& e : *a) {
    const toml::table* t = e.as_table();
    if (!t) fail(key, fmt::format("expected an array of tables, found {}", type_name(e)));
    out.emplace_back(*t, file_, fmt::format("{}[{}]", full_key(key), i++));
  }
  return out;
}

void TableReader::finish() const {
  for (const auto& [k, v] : *table_) {
    const std::string key(k.str());
    if (key.find('\0') != std::string::npos)
      throw InputError(fmt::format(
          "{}: the key '{}' holds a NUL character (\\u0000): keys cannot hold one",
          where(file_, static_cast<int>(v.source().begin.line)), visible_nul(full_key(key))));
    if (!used_.count(key)) {
      std::string known;
      for (const auto& u : used_) known += (known.empty() ? "" : ", ") + u;
      throw InputError(fmt::format(
          "{}: unknown key '{}'{}", where(file_, static_cast<int>(v.source().begin.line)),
          full_key(key), known.empty() ? "" : fmt::format(" (known keys here: {})", known)));
    }
  }
}

void TableReader::check(const std::string& key, double v, const Bounds& b) const {
  if (const std::string why = b.violation(v); !why.empty()) fail(key, why);
}
double TableReader::get_double(const std::string& key, double fallback, const Bounds& b) {
  const double v = get_double(key).value_or(fallback);
  if (has(key)) check(key, v, b);
  return v;
}
void TableReader::check_positive(const std::string& key, double v) const {
  if (!(v > 0.0)) fail(key, "must be > 0");
}
void TableReader::check_nonnegative(const std::string& key, double v) const {
  if (!(v >= 0.0)) fail(key, "must be >= 0");
}
void TableReader::check_range(const std::string& key, double v, double lo, double hi) const {
  if (!(v >= lo && v <= hi)) fail(key, "must be " + Bounds::closed(lo, hi).text());
}

void check_input_kind(const toml::table& t, const std::string& source, InputKind expected) {
  auto first_of = [&t](std::initializer_list<const char*> keys) -> std::string {
    for (const char* k : keys)
      if (t.contains(k)) return k;
    return "";
  };
  const std::string window = first_of({"candidates", "mission"});
  const std::string ensemble = first_of(
      {"members", "duration_s", "uncertain", "soundings", "statistics", "weather", "flight"});
  const std::string flight =
      t.contains("flight") ? std::string()
                           : first_of({"launch", "balloon", "gas", "payload", "ballast", "valve",
                                       "termination", "thermal", "drag", "integrator"});
  const std::string campaign = first_of({"data", "site", "forecast"});
  InputKind kind = expected;
  std::string key;
  if (!campaign.empty())
    kind = InputKind::Campaign, key = campaign;
  else if (!window.empty())
    kind = InputKind::Window, key = window;
  else if (!ensemble.empty())
    kind = InputKind::Ensemble, key = ensemble;
  else if (!flight.empty())
    kind = InputKind::Flight, key = flight;
  if (kind == expected) return;
  auto name = [](InputKind k) {
    return k == InputKind::Flight     ? "a flight file"
           : k == InputKind::Ensemble ? "an ensemble file"
           : k == InputKind::Window   ? "a window file"
                                      : "a campaign file";
  };
  const char* command = kind == InputKind::Flight     ? "fly"
                        : kind == InputKind::Ensemble ? "ensemble"
                        : kind == InputKind::Window   ? "window"
                                                      : "forecast";
  const bool is_table = t.get(key) && t.get(key)->is_table();
  std::string hint;
  if (kind == InputKind::Flight && expected != InputKind::Flight)
    hint = fmt::format(", or name it in {}'s `flight = \"...\"`", name(expected));
  throw InputError(
      fmt::format("{}: this is {} (it has {}{}{}), not {}: run it with `sabat {} {}`{} "
                  "(docs/{}.md)",
                  source, name(kind), is_table ? "[" : "`", key, is_table ? "]" : "`",
                  name(expected), command, source, hint,
                  kind == InputKind::Flight     ? "flight-file"
                  : kind == InputKind::Ensemble ? "ensemble-file"
                  : kind == InputKind::Window   ? "window-file"
                                                : "forecast"));
}

namespace {
void mark_lines(const toml::node& n, std::set<int>& lines) {
  const toml::source_region& r = n.source();
  if (r.begin.line > 0)
    for (auto l = r.begin.line; l <= std::max(r.begin.line, r.end.line); ++l)
      lines.insert(static_cast<int>(l));
  if (const toml::table* t = n.as_table()) {
    for (const auto& [k, v] : *t) {
      if (k.source().begin.line > 0) lines.insert(static_cast<int>(k.source().begin.line));
      mark_lines(v, lines);
    }
  } else if (const toml::array* a = n.as_array()) {
    for (const toml::node& e : *a) mark_lines(e, lines);
  }
}
}  // namespace

std::string without_tables(const std::string& text, const toml::table& tbl,
                           std::initializer_list<const char*> names) {
  std::set<int> lines;
  for (const char* name : names)
    if (const toml::node* n = tbl.get(name)) mark_lines(*n, lines);
  std::istringstream in(text);
  std::ostringstream out;
  std::string line;
  int no = 0;
  while (std::getline(in, line)) {
    ++no;
    out << (lines.count(no) ? std::string() : line) << '\n';
  }
  return out.str();
}

toml::table parse_toml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
}

std::string read_input_text(const std::filesystem::path& path, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(fmt::format("{}: is a directory; expected {}", path.string(), what));
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open {}", path.string(), what));
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(fmt::format("{}: cannot read {}", path.string(), what));
  return ss.str();
}

toml::table parse_toml_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open file", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_toml(ss.str(), path);
}

}  // namespace sabat::io
