// Discrete Hermite blending of two clips (paper 5, docs/method.md §5).
//
// A plays up to frame cut_a, B continues from frame cut_b. In the output timeline t0 = cut_a,
// the window is t1 = t0 - before .. t2 = t0 + after. Output: A[0..t1-1], the blended frames
// t1..t2, then B[cut_b + after + 1 ..]: cut_a + (B.frames - cut_b) frames in all.
// Rotation channels are unwrapped (C1 and C2 each continuous, C2 shifted by whole turns so P2 is
// within 180 degrees of P1). With align_root, B's horizontal root translation is offset so that
// B's root at cut_b stands where A's root stands at cut_a: the offset goes to the moving root's
// own position channels, which are in its parent's frame, so under a rotated parent the axes
// moved are the parent's axes other than up_axis, not the world's.
//
// Per channel, with C1(f) = A[f], C2(f) = B[cut_b + f - t0], NA = before, NB = after:
//   CP1 = C1(t1), P1 = C1(t0), P2 = C2(t0), CP2 = C2(t2)
//   HA(s) = CP1 h00 + (P1-CP1)/NA h10 + (CP2-P2)/NA h11 + P2 h01
//   HB(s) = P1 h00 + (P1-CP1)/NB h10 + (CP2-P2)/NB h11 + CP2 h01
//   f in [t1, t0]: t = (f-t1)/(2 NA),       out(f) = t HA((f-t1)/NA) + (1-t) C1(f)
//   f in (t0, t2]: t = 1/2 + (f-t0)/(2 NB), out(f) = (1-t) HB((f-t0)/NB) + t C2(f)
// (both halves give (P1+P2)/2 at t0).
//
// Whole turns: the unwrapping of a rotation channel of B (and the shift that brings P2 within
// 180 degrees of P1) changes C2 by a multiple of 360 at t2; the same multiple is added to that
// channel in the B frames after the window, so the output has no 360-degree step at t2 + 1.
// These frames are then the same pose as B's, their angles differing by whole turns. Likewise
// the root alignment offset is added to B's horizontal root channels after the window.
#pragma once

#include <string>

#include "engine/clip.h"
#include "engine/status.h"

namespace motiondb {

struct BlendOptions {
  int cut_a = 0;    // frame of A at t0, in [before, A.frames - 1]
  int cut_b = 0;    // frame of B at t0, in [0, B.frames - 1 - after]
  int before = 10;  // NA >= 1, frames of the window before t0
  int after = 10;   // NB >= 1, frames after t0
  bool align_root = true;
  int up_axis = 1;  // 0 x, 1 y, 2 z: root alignment moves the other two axes
  // OFFSETs (and End Site OFFSETs) of A and B may differ: the output takes A's hierarchy and
  // BlendResult reports the largest difference. A component difference within
  // offset_tolerance * max(1, |a|, |b|) counts as none (0). An OFFSET axis replaced by a
  // position channel is not compared: it never affects the pose.
  double offset_tolerance = 1e-5;
  // Whether to compute BlendQuality::source_a_peak / source_b_peak (whole-clip passes, the
  // dominant cost on long clips; a caller holding them already can skip them; 0 then).
  bool measure_sources = true;
};

// Peak joint angular acceleration, degrees / s^2.
//
// For each joint with rotation channels, q(f) is its local rotation (channels composed as in
// JointRotation). Its angular velocity between frames f and f+1, in the parent's frame, is
//   w(f) = RotationVectorDegrees(q(f+1) * q(f)^-1) / dt           (deg/s, shortest arc)
// and its angular acceleration at frame f is
//   a(f) = |w(f) - w(f-1)| / dt                                    (deg/s^2)
// a(f) needs frames f-1, f, f+1, so it is defined for f in [1, frames-2]. The peak over a range
// of frames is the largest a(f) over every such joint and every f of the range where it is
// defined (0 if none). Wrap-around and Euler-order artefacts do not show: only rotations count.
struct BlendQuality {
  double blend_peak = 0;     // the output, f in [t1, t2]
  double cut_peak = 0;       // the plain cut (PlainCut, same options), f in [t1, t2]
  double source_a_peak = 0;  // the whole of A
  double source_b_peak = 0;  // the whole of B
};

// The largest difference between A's and B's OFFSETs (bone vectors), in the file's length
// units: the largest |a - b| of one component over every joint OFFSET axis that reaches the
// pose and every End Site OFFSET. 0 when the hierarchies are the same (within the tolerance).
struct OffsetDifference {
  double largest = 0;
  std::string joint;      // where it is: a joint name, "" when largest is 0
  bool end_site = false;  // true when it is that joint's End Site OFFSET
};

struct BlendResult {
  Clip clip;  // A's skeleton, the spliced motion, A's frame time
  BlendQuality quality;
  int t1 = 0, t0 = 0, t2 = 0;  // window in the output's frames
  int root_joint = -1;         // the joint whose channels root alignment moved (-1: align off)
  Vec3 root_offset{0, 0, 0};   // what was added to B's root position channels
  OffsetDifference offsets;    // how far B's bone lengths are from A's (A's are output)
};

// kInvalidArgument for out-of-range cuts or windows (the message names the parameter and its
// valid range); kFailedPrecondition, naming the first difference, when the hierarchies,
// channel layouts or frame times differ, or when the result breaks the rule for numbers
// (numeric_limits.h: e.g. root alignment moves B's root past |value| <= 1e9), naming the joint,
// channel and frame. A result is always finite and reads back with ReadBvh.
Result<BlendResult> Blend(const Clip& a, const Clip& b, const BlendOptions& options);

// The plain cut Blend is measured against (BlendQuality::cut_peak): A[0..cut_a-1] then
// B[cut_b..] with no blending, cut_a + (B.frames - cut_b) frames, A's skeleton and frame time.
// B's frames get Blend's root alignment for the same options (the same root_joint and
// root_offset added to the same channels) and nothing else: with no window there is no
// unwrapping, so no whole turns are added. From t2 + 1 on it is Blend's output pose for pose:
// position channels equal, rotation channels equal or whole turns apart.
// Errors are Blend's for the same options (the window is checked too, though it shapes only
// cut_peak: a request valid for one is valid for the other); when root alignment moves B outside
// the rule for numbers the kFailedPrecondition message names "the plain cut", the joint, channel
// and frame. A result is always finite and reads back with ReadBvh.
Result<Clip> PlainCut(const Clip& a, const Clip& b, const BlendOptions& options);

// As Blend, into `out`, reusing its motion array's memory: on long clips the first touch of a
// fresh output array costs more than the blend itself. On an error found before blending (the
// window, compatibility) `out` is unchanged; on a result outside the rule for numbers it holds
// that unusable result.
Status BlendInto(const Clip& a, const Clip& b, const BlendOptions& options, BlendResult& out);

// The first difference that makes A and B unblendable (joint count, names, parents, channel
// layouts, End Site counts, frame time) as kFailedPrecondition, or ok. OFFSETs may differ
// (MeasureOffsetDifference): same topology and channel layout is what a blend needs.
Status CheckBlendCompatible(const Clip& a, const Clip& b);

// The largest OFFSET difference of two clips that CheckBlendCompatible accepts.
OffsetDifference MeasureOffsetDifference(const Clip& a, const Clip& b,
                                         double offset_tolerance = 1e-5);

// The BlendQuality peak (definition above) of `clip` over frames [first, last], clamped to
// [1, frames-2]. A server can store it per clip and pass measure_sources = false.
double PeakAngularAcceleration(const Clip& clip, int first, int last);

}  // namespace motiondb
