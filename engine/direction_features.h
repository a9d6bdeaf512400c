// Direction features: which way the body turns and travels, read in the body's own facing frame
// so that a figure walking north and one walking east on the same path relative to themselves
// look alike, while turning left and turning right (or stepping forward and back) do not.
//
// Conventions: Y is up (clip.h); positions are world positions in the file's units; the facing
// frame of a frame is built from the left/right hip (upper_leg) and shoulder (upper_arm) joints
// of the canonical mapping, so any mapped rig gets the same numbers. "Left" is the body's left
// (the side of its left_ joints); a turn to the left is counter-clockwise seen from above in a
// right-handed Y-up world.
#pragma once

#include <array>
#include <optional>
#include <span>
#include <vector>

#include "engine/clip.h"

namespace motiondb {

// The body's horizontal facing frame in one frame: unit vectors (Y component 0).
struct Facing {
  Vec3 forward{0, 0, 1};
  Vec3 left{1, 0, 0};
};

// The facing frame from the body's left-minus-right vectors: the horizontal part of
// (left_hip - right_hip) + (left_shoulder - right_shoulder) is "left"; forward = left x up.
// Either pair may be absent (nullopt); with neither, or when the sum has no horizontal length
// (a figure lying exactly along Y), nullopt.
std::optional<Facing> FacingOf(const std::optional<std::pair<Vec3, Vec3>>& hips,
                               const std::optional<std::pair<Vec3, Vec3>>& shoulders);

// The facing frame's yaw change from the first frame to the last, in radians, unwrapped frame
// by frame (a full turn counts 2 pi): > 0 turning left, < 0 turning right. 0 for fewer than 2
// frames.
double NetTurnRadians(std::span<const Facing> frames);

// Where the root travels relative to the facing: the mean velocity of the root's horizontal
// motion over the frame steps, each step projected on the mean facing of its two frames, as
// (forward, left) in body heights per second. frames.size() == root.size(); {0, 0} for fewer
// than 2 frames.
std::array<double, 2> BodyFrameVelocity(std::span<const Vec3> root, std::span<const Facing> frames,
                                        double frame_time, double body_height);

// NetTurnRadians and BodyFrameVelocity over frames given one at a time, in order (the functions
// above are these over their spans: the same sums in the same order), for the feature pass,
// which keeps no per-frame track of them.
class TurnSum {
 public:
  void Add(const Facing& f);
  double radians() const { return total_; }

 private:
  bool any_ = false;
  Facing last_;
  double total_ = 0;
};

class BodyFrameVelocitySum {
 public:
  void Add(const Vec3& root, const Facing& facing);
  std::array<double, 2> Velocity(double frame_time, double body_height) const;

 private:
  std::size_t n_ = 0;
  Vec3 last_root_{0, 0, 0};
  Facing last_facing_;
  double fwd_ = 0, left_ = 0;
};

// The direction of that velocity, saturating with speed: v / max(|v|, kHeadingSpeed). A unit
// vector (forward: (1, 0); backward: (-1, 0); sideways left: (0, 1)) for a figure that travels
// faster than kHeadingSpeed, shrinking towards 0 for one that stands (whose direction of
// drift means nothing). kHeadingSpeed is 0.25 body heights per second (about 0.4 m/s for a
// 1.7 m figure, a slow walk).
inline constexpr double kHeadingSpeed = 0.25;
std::array<double, 2> HeadingDirection(const std::array<double, 2>& body_frame_velocity);

// A point in the facing frame of `facing`, relative to `origin`, in body heights:
// (forward, left, up).
Vec3 ToBodyFrame(const Vec3& point, const Vec3& origin, const Facing& facing, double body_height);

}  // namespace motiondb
