// The sliding window over valid times through a whole long forecast
// (docs/gridded-weather.md, "Memory"): one member's air looked up along a
// circumpolar track at float for DAYS days, as a flight's right-hand side
// would (one LookupHint), through the files of a glob with the default keys
// (max_grid_mb = 4000, window_slabs = 8). Prints the slabs loaded, the most
// resident at once, the peak RSS (getrusage) and the times. Not a test:
// scripts/bench-window.sh runs it on the synthetic GEFS-like data of
// scripts/make-gefs-like.py.
//   bench_window_walk GLOB [DAYS] [LAT0 LON0]
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <fmt/format.h>

#include "sabat/atmosphere/grid.hpp"
#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"

int main(int argc, char** argv) {
  namespace sa = sabat::atmosphere;
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_window_walk GLOB [DAYS] [LAT0 LON0]\n");
    return 2;
  }
  const double days = argc > 2 ? std::atof(argv[2]) : 30.0;
  const double lat0 = argc > 4 ? std::atof(argv[3]) : -77.85,
               lon0 = argc > 4 ? std::atof(argv[4]) : 166.67;
  try {
    const auto t_start = std::chrono::steady_clock::now();
    sa::GridOptions o;
    o.files = sa::expand_glob(argv[1]);
    const auto ds = sa::GridDataset::load(o);
    const auto t_open = std::chrono::steady_clock::now();
    const double t0 = ds->times_unix().front();
    const sa::GridAtmosphere atm(ds, ds->members().front(), lat0, lon0, t0, 0.0);
    sa::LookupHint hint;
    double sum_T = 0.0;
    long n = 0;
    constexpr double kD2R = sabat::constants::kDegToRad;
    for (double s = 0.0; s <= days * 86400.0; s += 60.0, ++n) {
      // Westward round the pole at 12 deg/day, swinging 5 deg in latitude over 10 days.
      const double lat = lat0 + 5.0 * std::sin(2.0 * M_PI * s / (10.0 * 86400.0));
      const double lon = lon0 - 12.0 * s / 86400.0;
      sum_T += atm.lookup(31000.0, lat * kD2R, lon * kD2R, t0 + s, hint).T;
    }
    const auto t_end = std::chrono::steady_clock::now();
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    const sa::GridWindowStats w = ds->window_stats();
    fmt::print("{}\n", ds->describe());
    fmt::print(
        "walk: {:g} days, {} lookups (mean T {:.3f} K); open {:.1f} s, walk {:.1f} s; slabs loaded "
        "{}, at most {} resident of {:.1f} MB (window_slabs {}); peak RSS {:.0f} MB\n",
        days, n, sum_T / static_cast<double>(n),
        std::chrono::duration<double>(t_open - t_start).count(),
        std::chrono::duration<double>(t_end - t_open).count(), w.loads, w.peak_resident,
        static_cast<double>(w.slab_bytes) / 1e6, w.limit,
        static_cast<double>(ru.ru_maxrss) / 1024.0);
  } catch (const sabat::InputError& e) {
    std::fprintf(stderr, "bench_window_walk: %s\n", e.what());
    return 2;
  }
  return 0;
}
