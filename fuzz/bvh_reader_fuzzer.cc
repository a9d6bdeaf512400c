// libFuzzer target: ReadBvh on arbitrary bytes (docs/method.md §1), with caps small enough that no
// input can make it allocate more than a few hundred MB. On every input it checks the reader's
// contract, and on every accepted input it also runs the rest of what an upload does:
//   - a rejection is kInvalidArgument or kResourceExhausted, and an kInvalidArgument names a
//     line and column;
//   - WriteBvh at 17 significant digits reads back to the same hierarchy, channel layout and
//     bit-identical values (bvh_writer.h);
//   - Analyze (signature.h) runs on the clip, with the default and with the `paper` and
//     `euler` energy modes and a fixed K, and must accept it (the reader enforces the rule for
//     numbers, engine/numeric_limits.h, so nothing overflows) with every energy, edit limit
//     below the major group and feature finite;
//   - a blend of the clip with itself (engine/blend.h), when its window fits, is finite and
//     reads back with ReadBvh, or is refused with kFailedPrecondition.
// A broken check calls __builtin_trap(), which libFuzzer reports as a crash with the input.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "engine/blend.h"
#include "engine/bvh_reader.h"
#include "engine/bvh_writer.h"
#include "engine/numeric_limits.h"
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

// The reader's rule for numbers (numeric_limits.h) is what keeps every derived value finite:
// Analyze must accept an accepted clip, and nothing it returns may be NaN or infinite (but an
// edit limit's upper bound above the highest cluster, +infinity by definition).
void CheckAnalyzed(const char* what, const Result<Signature>& sig) {
  if (!sig.ok()) Fail(what, sig.status());
  for (std::size_t j = 0; j < sig->joints.size(); ++j) {
    const JointEnergy& e = sig->joints[j];
    if (!std::isfinite(e.energy)) Fail("non-finite energy");
    for (double v : e.per_axis) {
      if (!std::isfinite(v)) Fail("non-finite per-axis energy");
    }
    const EditLimit& l = sig->grouping.limits.empty() ? EditLimit{} : sig->grouping.limits[j];
    if (!std::isfinite(l.lower) || !std::isfinite(l.may_fall)) Fail("non-finite edit limit");
  }
  for (const Cluster& c : sig->grouping.clusters) {
    if (!std::isfinite(c.energy) || !std::isfinite(c.stddev)) Fail("non-finite cluster");
  }
  for (double v : sig->features) {
    if (!std::isfinite(v)) Fail("non-finite feature");
  }
}

void CheckSelfBlend(const Clip& clip) {
  if (clip.motion.frames < 3) return;
  BlendOptions o;
  o.before = 1;
  o.after = 1;
  o.cut_a = clip.motion.frames / 2;
  o.cut_b = 0;
  if (o.cut_a < o.before || o.cut_b > clip.motion.frames - 1 - o.after) return;
  auto blended = Blend(clip, clip, o);
  if (!blended.ok()) {
    if (blended.status().code() != StatusCode::kFailedPrecondition) {
      Fail("Blend of a clip with itself", blended.status());
    }
    return;
  }
  for (double v : blended->clip.motion.values) {
    if (!IsAcceptedValue(v)) Fail("blend wrote a value outside the rule for numbers");
  }
  auto reread = ReadBvh(WriteBvh(blended->clip), BvhLimits{});
  if (!reread.ok()) Fail("the reader rejects a blend's output", reread.status());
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
  CheckSelfBlend(*clip);
  return 0;
}
