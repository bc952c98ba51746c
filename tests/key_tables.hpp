#pragma once
// Checks shared by the key tables of input files (io/key_table.hpp): a docs
// page carries the generated tables between `<!-- NAME:TABLE begin
// (generated) -->` and `<!-- NAME:TABLE end -->` markers (SABAT_UPDATE_DOCS=1
// rewrites them instead), and every bounded number is refused outside its
// bounds by the reader with file, key, value and the bound.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "sabat/core/error.hpp"
#include "sabat/io/key_table.hpp"

namespace sabat::test {

inline void expect_generated_tables(const std::filesystem::path& doc, std::string_view marker,
                                    const std::vector<std::string_view>& tables,
                                    const std::function<std::string(std::string_view)>& markdown,
                                    std::string_view test_name) {
  std::ifstream in(doc);
  ASSERT_TRUE(in) << doc;
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const bool update = std::getenv("SABAT_UPDATE_DOCS") != nullptr;
  for (std::string_view t : tables) {
    const std::string name = t.empty() ? std::string("top") : std::string(t);
    const std::string begin = fmt::format("<!-- {}:{} begin (generated) -->\n", marker, name);
    const std::string end = fmt::format("<!-- {}:{} end -->", marker, name);
    const auto a = text.find(begin), b = text.find(end);
    ASSERT_NE(a, std::string::npos) << doc << " lacks " << begin;
    ASSERT_NE(b, std::string::npos) << doc << " lacks " << end;
    const std::string want = markdown(t);
    const std::string have = text.substr(a + begin.size(), b - a - begin.size());
    if (update)
      text.replace(a + begin.size(), b - a - begin.size(), want);
    else
      EXPECT_EQ(have, want) << doc << " is out of step with its key table: run "
                            << "SABAT_UPDATE_DOCS=1 ctest -R " << test_name;
  }
  if (update) std::ofstream(doc) << text;
}

//! Whether row k is a bounded number or integer (the reader checks its bounds).
template <class C>
bool is_bounded_number(const io::Key<C>& k) {
  const bool number = !std::holds_alternative<std::monostate>(k.slot) &&
                      (std::holds_alternative<double& (*)(C&)>(k.slot) ||
                       std::holds_alternative<std::int64_t& (*)(C&)>(k.slot) ||
                       std::holds_alternative<std::uint64_t& (*)(C&)>(k.slot));
  return (number || k.type_text == "number" || k.type_text == "integer") &&
         (std::isfinite(k.bounds.lo) || std::isfinite(k.bounds.hi));
}

//! For every bounded number of `keys`, a value just outside each finite
//! bound (a whole number for integers) is refused by `parse(row, value)` with
//! "FILE:LINE: TABLE.KEY = VALUE: must be BOUNDS". Returns the rows checked.
template <class C>
int expect_bounds_refused(std::span<const io::Key<C>> keys,
                          const std::function<void(const io::Key<C>&, const std::string&)>& parse,
                          std::string_view file) {
  int checked = 0;
  for (const io::Key<C>& k : keys) {
    if (!is_bounded_number(k)) continue;
    const bool integer = k.type_text == "integer" ||
                         std::holds_alternative<std::int64_t& (*)(C&)>(k.slot) ||
                         std::holds_alternative<std::uint64_t& (*)(C&)>(k.slot);
    std::vector<double> outside;
    const double span = std::isfinite(k.bounds.hi - k.bounds.lo) ? k.bounds.hi - k.bounds.lo : 1.0;
    const double step = integer ? 1.0 : 1e-3 * span;
    if (std::isfinite(k.bounds.lo)) outside.push_back(k.bounds.lo - step);
    if (std::isfinite(k.bounds.hi)) outside.push_back(k.bounds.hi + step);
    for (const double v : outside) {
      const std::string text = fmt::format("{}", v);
      std::string error;
      try {
        parse(k, text);
      } catch (const InputError& e) {
        error = e.what();
      }
      EXPECT_NE(error.find(fmt::format("{} = {}: must be {}", k.name(), text, k.bounds.text())),
                std::string::npos)
          << k.name() << " = " << text << ": " << error;
      EXPECT_NE(error.find(std::string(file) + ":"), std::string::npos) << error;
    }
    ++checked;
  }
  return checked;
}

}  // namespace sabat::test
