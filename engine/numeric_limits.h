// The rule for numbers: which channel values, OFFSETs and frame times the engine accepts.
//
// Accepted:
//   - every channel value (a MOTION row) and every OFFSET component (joints and End Sites):
//     a finite number with |v| <= kMaxAbsValue (1e9, in degrees or file length units);
//   - the frame time: kMinFrameTime <= frame_time <= kMaxFrameTime seconds (1e-4 .. 1e3,
//     10 kHz to one frame in 16 minutes).
// ReadBvh refuses anything else at parse time with LINE:COL and the value found
// (kInvalidArgument); Analyze and Blend check a Clip that did not come from the reader
// (ValidateClipNumbers: the joint, channel and frame are named).
//
// Why these bounds make every derived number finite (double max ~1.8e308):
//   - Joint positions sum at most max_depth + 1 = 257 OFFSETs and position channels:
//     |p| <= 2.6e11. Every length feature divides by the body height, which is floored at
//     kMinBodyHeight (a smaller figure counts as having no height: 1 is used), so position
//     features are <= 2.6e17 body heights, and speeds, divided by the frame time, <= 2.6e21
//     body heights per second; their squares (Euclidean group distances) stay below 1e44.
//   - Energies (energy.h) sum per-frame rotations of at most 180 degrees per axis (rotvec),
//     wrapped differences (euler) or |A(N-1) - A(0)| <= 2e9 (paper), times a weight <= 257,
//     over a range of motion of 180, divided by the duration (N - 1) * frame_time: at most
//     ~3e15 per axis; time-profile speeds and blend accelerations (180 / dt^2 = 1.8e10)
//     likewise.
//   - Ranking scales (ranking.h) are floored at kMinRankingScale, so a scaled distance is at
//     most ~1e44 / 1e-12 = 1e56.
// So no signature, distance or blended value is NaN or infinite, and values without these
// bounds (1e308 angles whose differences overflow, 1e160 positions whose squares do, a frame
// time of 1e-300 that turns 180 degrees into 1e302 per second) never enter the engine.
//
// The bounds are generous for motion capture: the corpus (250 files) stays within |v| <= 689
// and frame times 0.0083 .. 0.042 s.
#pragma once

#include <string>

#include "engine/clip.h"
#include "engine/motion_rows.h"
#include "engine/status.h"

namespace motiondb {

inline constexpr double kMaxAbsValue = 1e9;
inline constexpr double kMinFrameTime = 1e-4;
inline constexpr double kMaxFrameTime = 1e3;
// Body heights below this (in file units) are taken as no height at all (motion_features.h).
inline constexpr double kMinBodyHeight = 1e-6;
// A ranking group's scale (median distance over library pairs) below this counts as 0: 1 is
// used instead (ranking.h LibraryScales).
inline constexpr double kMinRankingScale = 1e-12;

// True when v is finite and |v| <= kMaxAbsValue.
inline bool IsAcceptedValue(double v) { return v >= -kMaxAbsValue && v <= kMaxAbsValue; }
// True when kMinFrameTime <= t <= kMaxFrameTime (false for NaN).
inline bool IsAcceptedFrameTime(double t) { return t >= kMinFrameTime && t <= kMaxFrameTime; }

// "|value| <= 1e9" and "1e-4 .. 1e3 seconds": the accepted ranges as text, for messages.
std::string AcceptedValueRange();
std::string AcceptedFrameTimeRange();

// ok when every OFFSET, End Site OFFSET, channel value and the frame time of `clip` follow the
// rule; otherwise kInvalidArgument naming the first offender ("joint 'Hips' channel Xposition
// frame 12: 1e+160 is outside |value| <= 1e9"). `what` starts the message ("the clip",
// "the blended clip").
Status ValidateClipNumbers(const Clip& clip, const std::string& what = "the clip");
// The same, with the channel values read from `rows` (clip.motion's values may be empty).
Status ValidateClipNumbers(const Clip& clip, const MotionRows& rows,
                           const std::string& what = "the clip");

}  // namespace motiondb
