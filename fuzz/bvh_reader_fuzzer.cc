// libFuzzer target: ReadBvh on arbitrary bytes (METHOD.md §1), with caps small enough that no
// input can make it allocate more than a few hundred MB. On every input it checks the reader's
// contract, and on every accepted input it also runs the rest of what an upload does:
//   - a rejection is kInvalidArgument or kResourceExhausted, and an kInvalidArgument names a
//     line and column;
//   - WriteBvh at 17 significant digits reads back to the same hierarchy, channel layout and
//     bit-identical values (bvh_writer.h);
//   - Analyze (signature.h) runs on the clip, with the default and with the `paper` and
//     `euler` energy modes and a fixed K; it may refuse only with kInvalidArgument (extreme
//     values give non-finite energies).
// A broken check calls __builtin_trap(), which libFuzzer reports as a crash with the input.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "engine/bvh_reader.h"
#include "engine/bvh_writer.h"
#include "engine/signature.h"

namespace {

using namespace motiondb;

[[noreturn]] void Fail(const char* what, const Status& status) {
  std::fprintf(stderr, "bvh_reader_fuzzer: %s: %s\n", what, status.ToString().c_str());
  __builtin_trap();
}
[[noreturn]] void Fail(const char* what) { Fail(what, Status::Ok()); }

BvhLimits FuzzLimits() {
  BvhLimits l;
  l.max_bytes = 4 << 20;
  l.max_depth = 64;
  l.max_joints = 512;
  l.max_channels = 6 * 512;
  l.max_frames = 100'000;
  l.max_name_bytes = 256;
  l.max_values = 4'000'000;  // 32 MB of doubles
  return l;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void CheckRoundTrip(const Clip& clip) {
  const std::string text = WriteBvh(clip, {.significant_digits = 17});
  auto back = ReadBvh(text, FuzzLimits());
  if (!back.ok()) Fail("written clip does not read back", back.status());
  const Skeleton& s = clip.skeleton;
  const Skeleton& t = back->skeleton;
  if (s.joints.size() != t.joints.size() || s.channel_count != t.channel_count) {
    Fail("round trip changed the joint or channel count");
  }
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    const Joint& a = s.joints[j];
    const Joint& b = t.joints[j];
    if (a.name != b.name || a.parent != b.parent || a.depth != b.depth ||
        a.channels != b.channels || a.first_channel != b.first_channel ||
        a.end_sites.size() != b.end_sites.size()) {
      Fail("round trip changed a joint");
    }
  }
  const Motion& m = clip.motion;
  const Motion& n = back->motion;
  if (m.frames != n.frames || m.channels != n.channels || m.values.size() != n.values.size() ||
      !SameBits(m.frame_time, n.frame_time)) {
    Fail("round trip changed the motion's shape or frame time");
  }
  for (std::size_t i = 0; i < m.values.size(); ++i) {
    // -0 and 0 may be written alike; everything else must come back bit for bit.
    if (!SameBits(m.values[i], n.values[i]) && m.values[i] != n.values[i]) {
      Fail("round trip changed a value");
    }
  }
}

// Values near the double range (the reader accepts any finite number) can overflow a joint's
// energy to inf, which Analyze refuses with kInvalidArgument: a clean error, not a fault.
void CheckAnalyzed(const char* what, const Result<Signature>& sig) {
  if (!sig.ok() && sig.status().code() != StatusCode::kInvalidArgument) Fail(what, sig.status());
}

void CheckAnalyze(const Clip& clip) {
  auto def = Analyze(clip);
  CheckAnalyzed("Analyze failed on an accepted clip", def);
  if (def.ok() && def->joints.size() != clip.skeleton.joints.size()) Fail("Analyze lost joints");
  AnalysisOptions other;
  other.energy.mode = EnergyMode::kPaper;
  other.energy.normalization = EnergyNormalization::kNone;
  other.grouping.clusters = 3;
  auto paper = Analyze(clip, other);
  CheckAnalyzed("Analyze(paper) failed on an accepted clip", paper);
  other.energy.mode = EnergyMode::kEuler;
  other.grouping.clusters = 64;
  auto euler = Analyze(clip, other);
  CheckAnalyzed("Analyze(euler) failed on an accepted clip", euler);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto clip = ReadBvh(text, FuzzLimits());
  if (!clip.ok()) {
    const Status& st = clip.status();
    if (st.code() != StatusCode::kInvalidArgument && st.code() != StatusCode::kResourceExhausted) {
      Fail("unexpected status code", st);
    }
    if (st.code() == StatusCode::kInvalidArgument && !st.has_location()) {
      Fail("rejection without a line and column", st);
    }
    return 0;
  }
  if (clip->motion.values.size() !=
      static_cast<std::size_t>(clip->motion.frames) * clip->motion.channels) {
    Fail("motion size does not match frames x channels");
  }
  CheckRoundTrip(*clip);
  CheckAnalyze(*clip);
  return 0;
}
