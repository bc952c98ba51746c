// The speed of each routine of include/sabat/numerics/ against the library
// call it stands in for (the name the physics calls when
// SABAT_FAST_NUMERICS=OFF): the time of one call in a dependent chain, as
// on the right-hand side, where every evaluation waits on them (docs/
// performance.md, "Numerics"). A benchmark, never a test: scripts/test.sh
// runs it briefly so that CI states the difference. Each routine twice:
// latency (one call in a dependent chain) and throughput (independent
// calls over 256 arguments, the time per call: what counts where other
// work of the evaluation runs beside it); the accuracy of the
// same routines is tests/numerics/test_numerics.cpp, run in both builds.
//   bench_numerics [--benchmark_min_time=0.2]
#include <benchmark/benchmark.h>
#include <GeographicLib/Constants.hpp>
#include <GeographicLib/Geocentric.hpp>

#include <cmath>

#include "sabat/numerics/atan2.hpp"
#include "sabat/numerics/bowring.hpp"
#include "sabat/numerics/cbrt.hpp"
#include "sabat/numerics/exp_small.hpp"

namespace sn = sabat::numerics;

namespace {

// Each chain feeds the result back into the next argument through one
// multiply-add that keeps it in the routine's domain, so the time per
// iteration is the routine's latency plus that multiply-add (the same in
// both columns).

template <double (*F)(double)>
void chain_1(benchmark::State& state, double x0, double scale, double offset) {
  double x = x0;
  for (auto _ : state) {
    x = F(x) * scale + offset;
    benchmark::DoNotOptimize(x);
  }
}

double cube_root_kernel(double x) {
  return sn::cube_root(x);
}
double cube_root_library(double x) {
  return std::cbrt(x);
}
// m^3 in the volume's range: x -> cbrt(x) * 40 + 1e5 stays near 1e5..2e5.
void BM_CubeRoot_Kernel(benchmark::State& s) {
  chain_1<cube_root_kernel>(s, 1.5e5, 40.0, 1e5);
}
void BM_CubeRoot_Library(benchmark::State& s) {
  chain_1<cube_root_library>(s, 1.5e5, 40.0, 1e5);
}

double exp_kernel(double x) {
  return sn::exp_small(x);
}
double exp_library(double x) {
  return std::exp(x);
}
// |x| <= 0.2: x -> exp(x) * 0.1 - 0.2 stays in [-0.12, -0.09].
void BM_ExpSmall_Kernel(benchmark::State& s) {
  chain_1<exp_kernel>(s, -0.1, 0.1, -0.2);
}
void BM_ExpSmall_Library(benchmark::State& s) {
  chain_1<exp_library>(s, -0.1, 0.1, -0.2);
}

template <double (*F)(double, double)>
void chain_2(benchmark::State& state) {
  double y = 0.3, x = 0.9;
  for (auto _ : state) {
    const double a = F(y, x);  // in (0, pi/2) here
    y = a * 0.5 + 0.1;
    x = 1.0 - a * 0.25;
    benchmark::DoNotOptimize(y);
  }
}
double atan2_kernel(double y, double x) {
  return sn::atan2_fast(y, x);
}
double atan2_library(double y, double x) {
  return std::atan2(y, x);
}
void BM_Atan2_Kernel(benchmark::State& s) {
  chain_2<atan2_kernel>(s);
}
void BM_Atan2_Library(benchmark::State& s) {
  chain_2<atan2_library>(s);
}

// ECEF -> geodetic latitude, longitude and height at 30 km over 79 N, the
// point moving with the result (what GeoConverter does each evaluation).
const double kA = GeographicLib::Constants::WGS84_a();
const double kF = GeographicLib::Constants::WGS84_f();

void BM_Geodetic_Kernel(benchmark::State& state) {
  const double a = kA, b = kA * (1 - kF), e2 = kF * (2 - kF), ep2 = e2 / ((1 - kF) * (1 - kF));
  double x = 1.15e6, y = 0.2e6, z = 6.27e6;
  for (auto _ : state) {
    const sn::Bowring bw = sn::bowring_geodetic(x * x + y * y, z, a, b, e2, ep2);
    const double lon = sn::atan2_fast(y, x);
    x += bw.h * 1e-9 + lon * 1e-3;
    z += bw.sin_lat * 1e-3;
    benchmark::DoNotOptimize(x);
  }
}
void BM_Geodetic_Library(benchmark::State& state) {
  const GeographicLib::Geocentric& e = GeographicLib::Geocentric::WGS84();
  double x = 1.15e6, y = 0.2e6, z = 6.27e6;
  for (auto _ : state) {
    double lat = 0, lon = 0, h = 0;
    e.Reverse(x, y, z, lat, lon, h);
    x += h * 1e-9 + lon * 1.7e-5;
    z += lat * 1.7e-5;
    benchmark::DoNotOptimize(x);
  }
}

// Throughput: 256 independent calls per iteration, reported per call.
template <typename F>
void independent(benchmark::State& state, double lo, double hi, F f) {
  double in[256];
  for (int i = 0; i < 256; ++i) in[i] = lo + (hi - lo) * (i + 0.5) / 256.0;
  for (auto _ : state) {
    double sum = 0;
    for (double x : in) sum += f(x);
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * 256);
}
void BM_CubeRootThroughput_Kernel(benchmark::State& s) {
  independent(s, 1e5, 2e5, cube_root_kernel);
}
void BM_CubeRootThroughput_Library(benchmark::State& s) {
  independent(s, 1e5, 2e5, cube_root_library);
}
void BM_Atan2Throughput_Kernel(benchmark::State& s) {
  independent(s, 0.05, 3.0, [](double y) { return sn::atan2_fast(y, 1.1); });
}
void BM_Atan2Throughput_Library(benchmark::State& s) {
  independent(s, 0.05, 3.0, [](double y) { return std::atan2(y, 1.1); });
}
void BM_ExpSmallThroughput_Kernel(benchmark::State& s) {
  independent(s, -0.2, 0.2, exp_kernel);
}
void BM_ExpSmallThroughput_Library(benchmark::State& s) {
  independent(s, -0.2, 0.2, exp_library);
}
void BM_GeodeticThroughput_Kernel(benchmark::State& s) {
  const double a = kA, b = kA * (1 - kF), e2 = kF * (2 - kF), ep2 = e2 / ((1 - kF) * (1 - kF));
  independent(s, 6.0e6, 6.3e6, [&](double z) {
    const sn::Bowring bw = sn::bowring_geodetic(1.3e12, z, a, b, e2, ep2);
    return bw.h + bw.sin_lat + sn::atan2_fast(0.2e6, 1.15e6);
  });
}
void BM_GeodeticThroughput_Library(benchmark::State& s) {
  const GeographicLib::Geocentric& e = GeographicLib::Geocentric::WGS84();
  independent(s, 6.0e6, 6.3e6, [&](double z) {
    double lat = 0, lon = 0, h = 0;
    e.Reverse(1.14e6, 0.2e6, z, lat, lon, h);
    return h + lat + lon;
  });
}

}  // namespace

BENCHMARK(BM_CubeRootThroughput_Kernel);
BENCHMARK(BM_CubeRootThroughput_Library);
BENCHMARK(BM_Atan2Throughput_Kernel);
BENCHMARK(BM_Atan2Throughput_Library);
BENCHMARK(BM_ExpSmallThroughput_Kernel);
BENCHMARK(BM_ExpSmallThroughput_Library);
BENCHMARK(BM_GeodeticThroughput_Kernel);
BENCHMARK(BM_GeodeticThroughput_Library);
BENCHMARK(BM_CubeRoot_Kernel);
BENCHMARK(BM_CubeRoot_Library);
BENCHMARK(BM_Atan2_Kernel);
BENCHMARK(BM_Atan2_Library);
BENCHMARK(BM_ExpSmall_Kernel);
BENCHMARK(BM_ExpSmall_Library);
BENCHMARK(BM_Geodetic_Kernel);
BENCHMARK(BM_Geodetic_Library);

BENCHMARK_MAIN();
