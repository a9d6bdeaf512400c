// Discrete blending (METHOD §5) of two 10,000-frame, 65-joint clips (LongClip of the Mixamo
// corpus clip, 198 channels, 15.8 MB of motion each), ms per blend:
//   fresh   Blend(): a new output array per call (first touch of its pages included)
//   reused  BlendInto() into one BlendResult kept across calls (the server's path)
// each with and without the whole-clip source peaks (measure_sources), which the server caches
// per clip. Also the source-peak pass on its own.
#include <benchmark/benchmark.h>

#include "benchmarks/bench_corpus.h"
#include "engine/blend.h"

namespace motiondb::bench {
namespace {

struct Pair {
  Clip a, b;
};

const Pair& Clips() {
  static const Pair p = [] {
    const Clip src = LoadCorpusClip(kSixtyJointClip);
    return Pair{LongClip(src, 10000, 0), LongClip(src, 10000, 100)};
  }();
  return p;
}

BlendOptions Options(bool measure_sources) {
  BlendOptions o;
  o.cut_a = 5000;
  o.cut_b = 3000;
  o.before = 30;
  o.after = 30;
  o.measure_sources = measure_sources;
  return o;
}

void Fresh(benchmark::State& state) {
  const Pair& p = Clips();
  const BlendOptions o = Options(state.range(0) != 0);
  for (auto _ : state) {
    auto r = Blend(p.a, p.b, o);
    if (!r.ok()) {
      state.SkipWithError(r.status().ToString().c_str());
      return;
    }
    benchmark::DoNotOptimize(r->clip.motion.values.data());
  }
  state.SetItemsProcessed(state.iterations());
}

void Reused(benchmark::State& state) {
  const Pair& p = Clips();
  const BlendOptions o = Options(state.range(0) != 0);
  BlendResult out;
  if (Status s = BlendInto(p.a, p.b, o, out); !s.ok()) {  // first call sizes the buffer
    state.SkipWithError(s.ToString().c_str());
    return;
  }
  for (auto _ : state) {
    Status s = BlendInto(p.a, p.b, o, out);
    benchmark::DoNotOptimize(s.ok());
    benchmark::DoNotOptimize(out.clip.motion.values.data());
  }
  state.SetItemsProcessed(state.iterations());
}

void SourcePeak(benchmark::State& state) {
  const Pair& p = Clips();
  for (auto _ : state) {
    benchmark::DoNotOptimize(PeakAngularAcceleration(p.a, 0, p.a.motion.frames - 1));
  }
  state.SetItemsProcessed(state.iterations() * p.a.motion.frames);
}

BENCHMARK(Fresh)
    ->Name("blend/fresh_output")
    ->ArgName("sources")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(Reused)
    ->Name("blend/reused_output")
    ->ArgName("sources")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(SourcePeak)->Name("blend/source_peak_10000frames")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace motiondb::bench

BENCHMARK_MAIN();
