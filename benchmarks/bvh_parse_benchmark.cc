// BVH parsing and writing throughput, in bytes/s, on each large corpus file and on the whole
// corpus. Compare with three.js: benchmarks/threejs/parse_bench.mjs on the same files.
#include <benchmark/benchmark.h>

#include <cstdio>

#include "benchmarks/bench_corpus.h"
#include "engine/bvh_reader.h"
#include "engine/bvh_writer.h"

namespace motiondb::bench {
namespace {

void ParseFile(benchmark::State& state, const std::string& text) {
  for (auto _ : state) {
    auto clip = ReadBvh(text);
    if (!clip.ok()) {
      state.SkipWithError(clip.status().ToString().c_str());
      return;
    }
    benchmark::DoNotOptimize(clip->motion.values.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * text.size());
}

void ParseCorpus(benchmark::State& state, const std::vector<std::string>& texts) {
  std::size_t bytes = 0;
  for (const auto& t : texts) bytes += t.size();
  for (auto _ : state) {
    for (const auto& t : texts) {
      auto clip = ReadBvh(t);
      benchmark::DoNotOptimize(clip.ok());
    }
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * bytes);
}

void WriteFile(benchmark::State& state, const std::string& text) {
  auto clip = ReadBvh(text);
  if (!clip.ok()) {
    state.SkipWithError(clip.status().ToString().c_str());
    return;
  }
  std::size_t out_bytes = 0;
  for (auto _ : state) {
    std::string out = WriteBvh(*clip);
    out_bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * out_bytes);
}

}  // namespace
}  // namespace motiondb::bench

int main(int argc, char** argv) {
  using namespace motiondb::bench;
  static std::vector<std::string> texts;  // owned here for the benchmarks' lifetime
  const auto large = CorpusFiles("large");
  if (large.empty()) {
    std::fprintf(stderr, "corpus not found (set MOTIONDB_CORPUS); nothing to measure\n");
    return 1;
  }
  texts.reserve(large.size());
  for (const auto& p : large) {
    texts.push_back(ReadAll(p));
    benchmark::RegisterBenchmark(("parse/" + p.filename().string()).c_str(), ParseFile,
                                 texts.back());
    benchmark::RegisterBenchmark(("write/" + p.filename().string()).c_str(), WriteFile,
                                 texts.back());
  }
  static std::vector<std::string> all;
  for (const auto& p : CorpusFiles("")) all.push_back(ReadAll(p));
  benchmark::RegisterBenchmark("parse/whole_corpus", ParseCorpus, all);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
