// Micro-benchmarks of the ensemble's per-member overheads: RNG draws,
// parameter sampling and the statistics reduction.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "sabat/ensemble/distribution.hpp"
#include "sabat/ensemble/rng.hpp"
#include "sabat/ensemble/statistics.hpp"

namespace {

void BM_TruncatedNormalDraw(benchmark::State& state) {
  const auto d = sabat::ensemble::Distribution::truncated_normal(1.5e7, 0.78e7, 0.0, 1e300);
  std::uint64_t m = 0;
  for (auto _ : state) {
    const sabat::ensemble::MemberRng r(1, m++);
    benchmark::DoNotOptimize(d.sample(r.uniform(1000, 0)));
  }
}
BENCHMARK(BM_TruncatedNormalDraw);

void BM_GridStats(benchmark::State& state) {
  const auto n_members = static_cast<std::size_t>(state.range(0));
  const std::size_t n_grid = 601;
  std::vector<float> v(n_members * n_grid);
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i] = static_cast<float>(sabat::ensemble::MemberRng(2, i).normal(1, 0));
  for (auto _ : state) benchmark::DoNotOptimize(sabat::ensemble::grid_stats(v, n_members, n_grid));
}
BENCHMARK(BM_GridStats)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
