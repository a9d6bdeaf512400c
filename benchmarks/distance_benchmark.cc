// Signature distance (similarity.h) and the fused ranking distance (ranking.h) of two real
// clips' signatures, per pair.
#include <benchmark/benchmark.h>

#include "benchmarks/bench_corpus.h"
#include "engine/ranking.h"
#include "engine/signature.h"
#include "engine/similarity.h"

namespace motiondb::bench {
namespace {

Signature SignatureOf(const char* path) {
  auto s = Analyze(LoadCorpusClip(path));
  if (!s.ok()) {
    std::fprintf(stderr, "%s: %s\n", path, s.status().ToString().c_str());
    std::exit(1);
  }
  return std::move(s).value();
}

void SigDistance(benchmark::State& state, const Signature* a, const Signature* b) {
  for (auto _ : state) benchmark::DoNotOptimize(SignatureDistance(*a, *b));
  state.SetItemsProcessed(state.iterations());
}

void Fused(benchmark::State& state, const Signature* a, const Signature* b) {
  const RankingScales scales = DefaultRankingScales();
  for (auto _ : state) benchmark::DoNotOptimize(FusedDistance(a->features, b->features, scales));
  state.SetItemsProcessed(state.iterations());
}

void Verdict(benchmark::State& state, const Signature* a, const Signature* b) {
  for (auto _ : state) {
    auto c = Compare(*a, *b);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(state.iterations());
}

}  // namespace
}  // namespace motiondb::bench

int main(int argc, char** argv) {
  using namespace motiondb::bench;
  static const auto walk = SignatureOf("labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh");
  static const auto run = SignatureOf("labelled/bandai-namco-1/dataset-1_run_normal_001.bvh");
  benchmark::RegisterBenchmark("distance/signature/bandai_walk_run", SigDistance, &walk, &run);
  benchmark::RegisterBenchmark("distance/fused/bandai_walk_run", Fused, &walk, &run);
  benchmark::RegisterBenchmark("distance/paper_verdict/bandai_walk_run", Verdict, &walk, &run);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
