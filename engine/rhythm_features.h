// Rhythm features: how many strokes a limb makes. Raising a hand once and waving it differ
// little in energy or in where the hand goes, but the wave goes back and forth many times.
#pragma once

#include <span>

#include "engine/clip.h"

namespace motiondb {

// A limb's stroke measure from its path in the body's facing frame (ToBodyFrame points,
// (forward, left, up), body heights, one per frame of `frame_time` seconds), parameter-light.
// The path is first resampled at a fixed rate (every kStrokeSampleSeconds, linear between
// frames), so that the same motion captured at another frame rate, or with more jitter, has
// about the same path length (a path summed at every frame of a 60 fps clip adds up twice the
// jitter of a 30 fps one: a 20 fps copy of a Bandai wave lost a fifth of its strokes, 0.2 degrees
// of noise gave a still hand the strokes of a wave). Then:
//
//   per horizontal axis k (forward, left): strokes_k = path_k / (2 max(range_k, kStrokeRange))
//   (path_k = sum of |step| along k, range_k = max - min along k: a single out-and-back is 1,
//   n oscillations about n), floored at 0.5 (a monotone move);
//   activity = min(1, largest range over the three axes / kActiveRange);
//   value = activity * log(max(strokes_forward, strokes_left)).
//
// The up axis is left out: raising and waving both go up once. The activity ramp makes a limb
// that barely moves (its strokes are jitter) count about 0. 0 for fewer than 2 points.
inline constexpr double kStrokeRange = 0.02;  // body heights (3.4 cm for a 1.7 m figure)
inline constexpr double kActiveRange = 0.1;   // body heights (17 cm)
inline constexpr double kStrokeSampleSeconds = 1.0 / 15;
double StrokeMeasure(std::span<const Vec3> path, double frame_time);

// StrokeMeasure of a path of `points` points given one at a time, in order (StrokeMeasure is
// this over its span: the same samples, sums and bits), for the feature pass, which keeps no
// per-frame path.
class StrokeSampler {
 public:
  StrokeSampler(std::size_t points, double frame_time);
  void Add(const Vec3& p);
  // Once every point is added.
  double Measure() const;

 private:
  void Sample(const Vec3& p);

  std::size_t points_;
  double last_;  // points - 1
  double step_;  // frames between samples
  double next_;  // the next sample's frame
  std::size_t added_ = 0;
  Vec3 before_{0, 0, 0}, latest_{0, 0, 0};  // points added_ - 2 and added_ - 1
  Vec3 previous_{0, 0, 0}, lo_{0, 0, 0}, hi_{0, 0, 0}, length_{0, 0, 0};
};

}  // namespace motiondb
