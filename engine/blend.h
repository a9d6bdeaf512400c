// Discrete Hermite blending of two clips (paper 5, METHOD.md §5).
//
// A plays up to frame cut_a, B continues from frame cut_b. In the output timeline t0 = cut_a,
// the window is t1 = t0 - before .. t2 = t0 + after. Output: A[0..t1-1], the blended frames
// t1..t2, then B[cut_b + after + 1 ..]: cut_a + (B.frames - cut_b) frames in all.
// Rotation channels are unwrapped (C1 and C2 each continuous, C2 shifted by whole turns so P2 is
// within 180 degrees of P1). With align_root, B's horizontal root translation is offset so that
// B's root at cut_b stands where A's root stands at cut_a.
#pragma once

#include "engine/clip.h"
#include "engine/status.h"

namespace motiondb {

struct BlendOptions {
  int cut_a = 0;        // frame of A at t0
  int cut_b = 0;        // frame of B at t0
  int before = 10;      // NA >= 1, frames of the window before t0
  int after = 10;       // NB >= 1, frames after t0
  bool align_root = true;
  int up_axis = 1;      // 0 x, 1 y, 2 z: root alignment moves the other two axes
};

// Peak joint angular acceleration, degrees / s^2 (the largest over joints of the angle of the
// second difference of the joints' local rotations per frame, / dt^2).
struct BlendQuality {
  double blend_peak = 0;  // inside the blend window of the output
  double cut_peak = 0;    // the same window of a plain cut (A up to cut_a, B from cut_b)
  double source_a_peak = 0;  // the whole of A
  double source_b_peak = 0;  // the whole of B
};

struct BlendResult {
  Clip clip;
  BlendQuality quality;
  int t1 = 0, t0 = 0, t2 = 0;  // window in the output's frames
};

// kInvalidArgument for out-of-range cuts or windows; kFailedPrecondition, naming the first
// difference, when the hierarchies, channel layouts or frame times differ.
Result<BlendResult> Blend(const Clip& a, const Clip& b, const BlendOptions& options);

}  // namespace motiondb
