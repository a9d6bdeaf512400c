// Exact 1-D k-means (dynamic programming, METHOD §3) on joint-energy-sized inputs.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "engine/kmeans.h"

namespace motiondb::bench {
namespace {

std::vector<double> Values(int n) {
  std::mt19937_64 rng(42);  // fixed seed: the same input every run
  std::lognormal_distribution<double> d(3.0, 1.0);
  std::vector<double> v(n);
  for (double& x : v) x = d(rng);
  return v;
}

void KMeans(benchmark::State& state) {
  const auto values = Values(static_cast<int>(state.range(0)));
  const int k = static_cast<int>(state.range(1));
  for (auto _ : state) {
    auto r = ExactKMeans1D(values, k);
    benchmark::DoNotOptimize(r.ok());
  }
  state.SetItemsProcessed(state.iterations());
}

// n: 22 (Bandai), 65 (Mixamo), 100 (iClone), 1000 (a stress size); k: 2, 3, 6.
BENCHMARK(KMeans)->Name("kmeans/exact")->ArgsProduct({{22, 65, 100, 1000}, {2, 3, 6}});

}  // namespace
}  // namespace motiondb::bench

BENCHMARK_MAIN();
