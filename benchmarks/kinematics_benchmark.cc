// Forward kinematics: world pose of every frame of a clip, frames/s (items) and joints/s.
#include <benchmark/benchmark.h>

#include "benchmarks/bench_corpus.h"
#include "engine/kinematics.h"

namespace motiondb::bench {
namespace {

void WorldPoses(benchmark::State& state, const Clip* clip) {
  WorldPose pose;  // reused across frames, as a caller walking a clip would
  for (auto _ : state) {
    for (int f = 0; f < clip->motion.frames; ++f) {
      ComputeWorldPose(clip->skeleton, clip->motion.frame(f), pose);
      benchmark::DoNotOptimize(pose.joint_positions.data());
    }
  }
  state.SetItemsProcessed(state.iterations() * clip->motion.frames);
  state.counters["joints"] = static_cast<double>(clip->skeleton.joints.size());
}

}  // namespace
}  // namespace motiondb::bench

int main(int argc, char** argv) {
  using namespace motiondb::bench;
  static motiondb::Clip bandai =
      LoadCorpusClip("labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh");
  static motiondb::Clip sixty = LongClip(LoadCorpusClip(kSixtyJointClip), 10000);
  benchmark::RegisterBenchmark("fk/bandai_walk_22joints", WorldPoses, &bandai);
  benchmark::RegisterBenchmark("fk/mixamo_65joints_10000frames", WorldPoses, &sixty);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
