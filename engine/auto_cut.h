// Automatic cut frames for a blend (engine/blend.h), as motion graphs choose transitions
// (Kovar, Gleicher & Pighin 2002): the pair (cut_a, cut_b) whose poses and velocities differ
// least in the body's own frame.
//
// The body frame of a frame f: origin at the moving root's (MovingRootJoint) position on the
// floor (its up-axis coordinate kept at 0, so height differences count), axes turned about the
// up axis by the root's facing (the heading of the root's world rotation applied to one
// horizontal rest axis, the same for both clips, so a walk heading north matches a run heading
// east). In it every joint's world position p_j(f) is taken (End Sites not counted) and its
// velocity v_j(f) = (p_j(f+1) - p_j(f-1)) / (2 dt), both expressed in frame f's body frame.
//
// The distance of a pair (i of A, j of B) is the root mean square, over the joints and over a
// window of frames k = -w..w around the pair, of
//     |pA_j(i+k) - pB_j(j+k)|^2 + tau^2 |vA_j(i+k) - vB_j(j+k)|^2
// with tau = (before + after) / 2 * dt (the blend window's half length, in seconds): a length
// in the file's units. Window frames outside either clip are left out.
//
// Search: coarse to fine. Every `stride`-th frame of each range (stride chosen so that at most
// ~128^2 pairs are compared), then, around the best 8 pairs, grids 4 times finer over +-one
// step of the previous grid until the step is one frame. Ranges up to 128 frames are searched
// exhaustively. On 10,000-frame clips that is ~2 x 10^4 pair distances instead of 10^8, and
// only the frames of the ranges (and their windows) are posed.
#pragma once

#include "engine/clip.h"
#include "engine/status.h"

namespace motiondb {

// A closed range of frames; first = last = -1 means the whole valid range.
struct FrameRange {
  int first = -1;
  int last = -1;
};

struct AutoCutOptions {
  int before = 10;  // the blend window (BlendOptions::before / after): they bound the cuts
  int after = 10;
  FrameRange range_a;  // where cut_a may be, within [before, A.frames - 1]
  FrameRange range_b;  // where cut_b may be, within [0, B.frames - 1 - after]
  int window = 2;      // w: frames each side of the pair compared (0 = the pair alone)
  int up_axis = 1;     // 0 x, 1 y, 2 z
};

struct AutoCutResult {
  int cut_a = 0;
  int cut_b = 0;
  double cost = 0;         // the distance above at the chosen pair, file length units
  long long compared = 0;  // pair distances computed (coarse and fine)
};

// kInvalidArgument for a bad window, a range outside the valid cuts (naming it and the valid
// range) or an empty range; kFailedPrecondition when the clips cannot be blended
// (CheckBlendCompatible).
Result<AutoCutResult> ChooseCut(const Clip& a, const Clip& b, const AutoCutOptions& options);

// The distance above for one given pair (e.g. a user's cut), with the same features.
Result<double> CutCost(const Clip& a, const Clip& b, int cut_a, int cut_b,
                       const AutoCutOptions& options);

}  // namespace motiondb
