// Joint energy (METHOD §2) in each mode, per clip: frames/s (items) and bytes/s of motion.
#include <benchmark/benchmark.h>

#include "benchmarks/bench_corpus.h"
#include "engine/energy.h"

namespace motiondb::bench {
namespace {

void Energies(benchmark::State& state, const Clip* clip, EnergyMode mode) {
  EnergyOptions options;
  options.mode = mode;
  for (auto _ : state) {
    auto e = ComputeJointEnergies(*clip, options);
    benchmark::DoNotOptimize(e.data());
  }
  state.SetItemsProcessed(state.iterations() * clip->motion.frames);
  state.SetBytesProcessed(state.iterations() * clip->motion.values.size() * sizeof(double));
}

}  // namespace
}  // namespace motiondb::bench

int main(int argc, char** argv) {
  using namespace motiondb;
  using namespace motiondb::bench;
  static Clip bandai = LoadCorpusClip("labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh");
  static Clip large = LoadCorpusClip("large/cmu_iclone_001_01_playground.bvh");
  const std::pair<const char*, EnergyMode> modes[] = {{"rotvec", EnergyMode::kRotvec},
                                                      {"euler", EnergyMode::kEuler},
                                                      {"paper", EnergyMode::kPaper}};
  for (const auto& [name, mode] : modes) {
    benchmark::RegisterBenchmark((std::string("energy/") + name + "/bandai_walk").c_str(), Energies,
                                 &bandai, mode);
    benchmark::RegisterBenchmark((std::string("energy/") + name + "/iclone_playground").c_str(),
                                 Energies, &large, mode);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
