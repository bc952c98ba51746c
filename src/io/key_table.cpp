#include "sabat/io/key_table.hpp"

#include <fmt/format.h>

#include <cmath>

namespace sabat::io::detail {

std::optional<std::vector<int>> read_int_list(TableReader& t, const std::string& key,
                                              const Bounds& b) {
  std::vector<int> out;
  const auto v = t.get_int_array(key);
  if (!v) return std::nullopt;
  if (v->empty()) t.fail(key, "must not be empty (leave the key out to select every value)");
  for (long long x : *v) {
    if (!b.contains(static_cast<double>(x)))
      t.fail(key,
             fmt::format("{} is outside [{}, {}]", x, format_number(b.lo), format_number(b.hi)));
    out.push_back(static_cast<int>(x));
  }
  return out;
}

std::optional<std::vector<double>> read_number_list(TableReader& t, const std::string& key,
                                                    const Bounds& b) {
  auto v = t.get_double_array(key);
  if (!v) return std::nullopt;
  if (v->empty()) t.fail(key, "must not be empty");
  for (double x : *v) t.check(key, x, b);
  return v;
}

std::string number_text(double v) {
  return std::isnan(v) ? "unset" : format_number(v);
}

std::string markdown_head() {
  return "| key | type | unit | default | bounds | meaning |\n"
         "|---|---|---|---|---|---|\n";
}

std::string markdown_row(std::string_view key, std::string_view type, std::string_view unit,
                         const std::string& default_text, const std::string& bounds,
                         std::string_view description) {
  return fmt::format("| `{}` | {} | {} | {} | {} | {} |\n", key, type, unit.empty() ? "" : unit,
                     default_text, bounds, description);
}

}  // namespace sabat::io::detail
