// Ranking features of a clip beyond the per-joint energies: what else the clip tells about the
// kind of motion (how energy is spread over the body and over time, how fast the body travels,
// where the head, hands and feet go). Everything is read through the canonical joint mapping
// (joint_mapping.h), so clips of different rigs get comparable vectors, and is normalised so
// that the file's length unit, frame rate and duration drop out.
//
// The features form named groups; the ranking (ranking.h) computes one distance per group and
// fuses them. The flat layout (FlattenFeatures) is what Signature::features stores.
#pragma once

#include <array>
#include <span>
#include <string>
#include <vector>

#include "engine/clip.h"
#include "engine/energy.h"
#include "engine/joint_mapping.h"
#include "engine/rotation.h"

namespace motiondb {

// The feature groups, in flat-layout order. Sizes are fixed (kGroupSizes).
enum class FeatureGroup : int {
  // Per-axis energy (paper eq. 1, the energy mode asked for) of each canonical slot of
  // FeatureSlots() (signature.h): 21 slots x 3 axes, E_axis as it is (log1p(E_axis), as the
  // version-1 signature stored, ranks worse: README "Similarity ranking"). A missing slot is 0.
  kEnergy = 0,
  // The same 63 energies as a distribution: sqrt(E_axis / sum of all E_axis) (unit L2 norm;
  // the L2 distance of two such vectors is the Hellinger distance). Says which joints and axes
  // carry the motion, whatever its overall intensity. All 0 for a clip with no energy.
  kDistribution = 1,
  // Root travel: mean horizontal speed of the moving root, and net horizontal displacement per
  // second, both in body heights per second (Y up).
  kTravel = 2,
  // Pose statistics of head, the two hands and the two feet relative to the hips, in body
  // heights: height above the hips (mean, std, max, min) and horizontal distance from the hips
  // (mean, std, max), 5 x 7 values. Mirror-invariant: of the two hands the one reaching higher
  // comes first, of the two feet the one with the higher mean.
  kPose = 3,
  // Time profile: the clip's duration cut into 8 equal bins; in each, the mean weighted angular
  // speed of five body parts (trunk, the two arms, the two legs), as sqrt(share of the total):
  // 5 x 8 values. Mirror-invariant like kPose (the more active arm / leg first).
  kTimeProfile = 4,
};
inline constexpr int kFeatureGroupCount = 5;
inline constexpr std::array<int, kFeatureGroupCount> kGroupSizes = {63, 63, 2, 35, 40};
inline constexpr int kTimeProfileBins = 8;
const char* FeatureGroupName(FeatureGroup g);  // "energy", "distribution", "travel", ...

// Offset of a group in the flat layout, and the flat size (203).
int GroupOffset(FeatureGroup g);
int FlatFeatureSize();

struct MotionFeatures {
  std::array<std::vector<double>, kFeatureGroupCount> groups;  // sizes kGroupSizes
  double body_height = 0;  // the length unit of kTravel / kPose, in the file's units
  // The groups that could not be computed from this rig (e.g. kPose without hands), left 0.
  std::vector<FeatureGroup> unavailable;

  std::span<const double> group(FeatureGroup g) const { return groups[static_cast<int>(g)]; }
};

// Computes every group from the clip smoothed by SmoothForFeatures(clip,
// kFeatureSmoothingSeconds); the energies are ComputeJointEnergies(smoothed, energy), in the
// mode asked for. `mapping` is MapSkeleton(clip.skeleton). The clip must be valid (Analyze
// checks it).
//
// Body height: the path length (frame 0, joint to parent, summed) from the hips up to the head
// plus the longer of the hips-to-foot paths: unlike a bounding box it does not change with the
// pose or with how the rest pose is oriented. When the rig lacks hips, head or feet, the
// vertical extent of frame 0 is used; when that is 0, 1.
MotionFeatures ComputeMotionFeatures(const Clip& clip, const EnergyOptions& energy,
                                     const JointMapping& mapping);

// Frame-to-frame energies add up measurement jitter: 0.2 degrees of noise per channel and frame
// adds ~8 degrees per second per axis at 30 fps, more at 120 fps, so the same motion captured
// at another rate or with another amount of jitter would look different. Features are therefore
// computed from the motion low-passed over about 0.1 s (human movement has little content
// above ~5 Hz): every channel is replaced by its centred moving average over +-h frames,
// h = floor(half_window_seconds / frame_time) (no smoothing when h < 1), rotation channels
// unwrapped first, the window shrunk at the clip's ends. The paper's signature energies
// (Signature::joints) are NOT smoothed.
inline constexpr double kFeatureSmoothingSeconds = 0.05;
Clip SmoothForFeatures(const Clip& clip, double half_window_seconds);

// The groups concatenated in FeatureGroup order: FlatFeatureSize() values.
std::vector<double> FlattenFeatures(const MotionFeatures& f);
// One group's span in a flat vector; empty when the vector is too short (an older layout).
std::span<const double> GroupSpan(std::span<const double> flat, FeatureGroup g);

}  // namespace motiondb
