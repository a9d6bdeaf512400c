// Analyze (signature.h) of a whole clip: energies, grouping, mapping and the ranking features,
// what every upload computes. Items are clips, bytes are the clip's motion values.
#include <benchmark/benchmark.h>

#include "benchmarks/bench_corpus.h"
#include "engine/signature.h"

namespace motiondb::bench {
namespace {

void AnalyzeClip(benchmark::State& state, const Clip* clip) {
  for (auto _ : state) {
    auto s = Analyze(*clip);
    if (!s.ok()) {
      state.SkipWithError(s.status().ToString().c_str());
      return;
    }
    benchmark::DoNotOptimize(s->features.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * clip->motion.values.size() * sizeof(double));
  state.counters["frames"] = clip->motion.frames;
}

}  // namespace
}  // namespace motiondb::bench

int main(int argc, char** argv) {
  using namespace motiondb;
  using namespace motiondb::bench;
  static std::vector<std::pair<std::string, Clip>> clips;
  clips.emplace_back("bandai_walk",
                     LoadCorpusClip("labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh"));
  clips.emplace_back("bvhtoolbox_walk_19joints_101frames",
                     LoadCorpusClip("variety/bvhtoolbox_walk01_24fps.bvh"));
  for (const auto& p : CorpusFiles("large")) {
    clips.emplace_back(p.stem().string(), LoadCorpusClip("large/" + p.filename().string()));
  }
  for (auto& [name, clip] : clips) {
    benchmark::RegisterBenchmark(("analyze/" + name).c_str(), AnalyzeClip, &clip);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
