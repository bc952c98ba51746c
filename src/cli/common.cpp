#include <fmt/format.h>
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>

#include "commands.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/keys.hpp"

namespace sabat::cli {

void print_warning(const std::string& text) {
  std::fprintf(stderr, "sabat: warning: %s\n", printable(text).c_str());
}

void print_note(const std::string& text) {
  std::fprintf(stderr, "sabat: %s\n", printable(text).c_str());
}

Progress progress_line(const std::string& what, bool rate) {
  using clock = std::chrono::steady_clock;
  const clock::time_point t0 = clock::now();
  return [t0, what, rate](std::int64_t done, std::int64_t total) {
    const double el = std::chrono::duration<double>(clock::now() - t0).count();
    const double r = el > 0 ? static_cast<double>(done) / el : 0.0;
    const double eta = r > 0 ? static_cast<double>(total - done) / r : 0.0;
    if (rate)
      std::fprintf(stderr, "\r%lld/%lld %s  %.1f flights/s  ETA %.0f s   ",
                   static_cast<long long>(done), static_cast<long long>(total), what.c_str(), r,
                   eta);
    else
      std::fprintf(stderr, "\r%lld/%lld %s  %.0f s  ETA %.0f s   ", static_cast<long long>(done),
                   static_cast<long long>(total), what.c_str(), el, eta);
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  };
}

Progress progress_log(const std::string& what, bool rate, double interval_s) {
  using clock = std::chrono::steady_clock;
  struct State {
    clock::time_point t0 = clock::now();
    clock::time_point last = t0;
    bool finished = false;
  };
  auto st = std::make_shared<State>();
  return [st, what, rate, interval_s](std::int64_t done, std::int64_t total) {
    const clock::time_point now = clock::now();
    const bool end = done >= total;
    if (st->finished ||
        (!end && std::chrono::duration<double>(now - st->last).count() < interval_s))
      return;
    st->last = now;
    st->finished = end;
    const double el = std::chrono::duration<double>(now - st->t0).count();
    const double r = el > 0 ? static_cast<double>(done) / el : 0.0;
    const double eta = r > 0 ? static_cast<double>(total - done) / r : 0.0;
    const double pc =
        total > 0 ? 100.0 * static_cast<double>(done) / static_cast<double>(total) : 100.0;
    std::fprintf(stderr, "sabat: progress %lld/%lld %s (%.0f %%), %.0f s, %.*f %s/s, ETA %.0f s\n",
                 static_cast<long long>(done), static_cast<long long>(total), what.c_str(), pc, el,
                 rate ? 1 : 2, r, rate ? "flights" : what.c_str(), eta);
    std::fflush(stderr);
  };
}

Progress progress_for(const std::string& what, bool rate, bool quiet) {
  if (quiet) return {};
  if (isatty(fileno(stderr)) != 0) return progress_line(what, rate);
  double interval_s = kProgressIntervalS;
  if (const char* env = std::getenv("SABAT_PROGRESS_INTERVAL_S"); env != nullptr && *env) {
    const std::string text(env);
    double v = 0.0;
    const char* end = text.data() + text.size();
    const auto [p, ec] = std::from_chars(text.data(), end, v);
    if (ec != std::errc() || p != end || !std::isfinite(v) || !(v > 0.0) || v > 86400.0)
      throw InputError(fmt::format(
          "SABAT_PROGRESS_INTERVAL_S = '{}': expected seconds between progress lines, a number "
          "in (0, 86400] (default {})",
          printable(text), format_number(kProgressIntervalS)));
    interval_s = v;
  }
  return progress_log(what, rate, interval_s);
}

namespace {
// The whole text is an integer (decimal, optional sign).
std::optional<long long> parse_integer(const std::string& s) {
  long long v = 0;
  const char* end = s.data() + s.size();
  const auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc() || p != end || s.empty()) return std::nullopt;
  return v;
}
}  // namespace

CLI::Validator integer_at_least(long long lo) {
  return CLI::Validator(
      [lo](std::string& s) -> std::string {
        const auto v = parse_integer(s);
        if (!v || *v < lo) return fmt::format("{}: must be an integer >= {}", s, lo);
        return "";
      },
      fmt::format("INT >= {}", lo));
}

CLI::Validator number_above(double lo) {
  return CLI::Validator(
      [lo](std::string& s) -> std::string {
        double v = 0.0;
        const char* end = s.data() + s.size();
        const auto [p, ec] = std::from_chars(s.data(), end, v);
        if (ec != std::errc() || p != end || s.empty() || !(v > lo) || !std::isfinite(v))
          return fmt::format("{}: must be a number > {}", s, format_number(lo));
        return "";
      },
      fmt::format("NUMBER > {}", format_number(lo)));
}

void add_seed_option(CLI::App* cmd, std::optional<std::uint64_t>& seed) {
  static constexpr long long kMax = std::numeric_limits<long long>::max();
  cmd->add_option_function<std::string>(
         "--seed",
         [&seed](const std::string& s) {
           // Validated below: an integer in [0, 2^63 - 1].
           seed = static_cast<std::uint64_t>(*parse_integer(s));
         },
         "master seed (overrides the file)")
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            const auto v = parse_integer(s);
            if (!v || *v < 0)
              return fmt::format(
                  "{}: must be an integer in [0, {}] (the range of a TOML integer, as for the "
                  "file's seed)",
                  s, kMax);
            return "";
          },
          fmt::format("INT in [0, {}]", kMax)));
}

}  // namespace sabat::cli
