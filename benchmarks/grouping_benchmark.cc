// Joint grouping (paper 3.2): automatic K, clusters and edit limits of real clips' energies.
#include <benchmark/benchmark.h>

#include "benchmarks/bench_corpus.h"
#include "engine/energy.h"
#include "engine/grouping.h"

namespace motiondb::bench {
namespace {

void Group(benchmark::State& state, const std::vector<double>* energies, int clusters) {
  GroupingOptions options;
  options.clusters = clusters;
  for (auto _ : state) {
    auto g = GroupJoints(*energies, options);
    benchmark::DoNotOptimize(g.ok());
  }
  state.SetItemsProcessed(state.iterations());
}

std::vector<double> EnergiesOf(const Clip& clip) {
  std::vector<double> out;
  for (const auto& j : ComputeJointEnergies(clip, EnergyOptions{})) out.push_back(j.energy);
  return out;
}

}  // namespace
}  // namespace motiondb::bench

int main(int argc, char** argv) {
  using namespace motiondb::bench;
  static const auto bandai =
      EnergiesOf(LoadCorpusClip("labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh"));
  static const auto iclone = EnergiesOf(LoadCorpusClip("large/cmu_iclone_001_01_playground.bvh"));
  benchmark::RegisterBenchmark("grouping/auto/bandai_22joints", Group, &bandai, 0);
  benchmark::RegisterBenchmark("grouping/k3/bandai_22joints", Group, &bandai, 3);
  benchmark::RegisterBenchmark("grouping/auto/iclone_100joints", Group, &iclone, 0);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
