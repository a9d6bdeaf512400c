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
#include "engine/motion_rows.h"
#include "engine/parallel.h"
#include "engine/rotation.h"
#include "engine/status.h"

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
  // Root travel: mean horizontal speed of the moving root, net horizontal displacement per
  // second, and kSpeedChangeWeight x the speed change (mean speed over the last third of the
  // frame steps minus that over the first third: > 0 when the figure speeds up over the clip,
  // as the Bandai dashes do, about 0 for a steady walk or run), all in body heights per second
  // (Y up).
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
  // Ground contact of the feet (gait): a foot is on the ground in a frame when the lower of
  // its foot and toe joints is within kContactHeight body heights of the floor and the slower
  // of them moves horizontally at under kContactSpeed body heights per second. The floor is
  // the 5th percentile of those lowest heights over both feet and all frames (one frame
  // through the floor does not set it). Values: the duty factor (share of foot-frames on the
  // ground: about 0.6 walking, 0.3 running, 1 standing), the share of frames with neither foot
  // down (flight: 0 walking, > 0 running), and the share with both down (double support:
  // > 0 walking, 0 running, 1 standing). Symmetric in left/right. Unavailable (all 0) without
  // both feet.
  kContact = 5,
  // Stance duration: the mean length, in seconds, of the ground-contact phases of kContact
  // that begin and end inside the clip (a foot's contact cut off by the clip's first or last
  // frame has no known length), capped at kStanceCapSeconds; the cap when there is no such
  // phase (a figure standing still keeps its feet down throughout). Ground contact shortens
  // as running gets faster (median 0.25 s for the Bandai runs, 0.18 s for the dashes), which
  // the duty factor alone does not tell apart well. Unavailable (0) without both feet.
  kStance = 6,
  // Turning (direction_features.h): the net yaw change of the body's facing frame over the
  // clip, in radians, > 0 to the left (a quarter turn left is +pi/2, right -pi/2). Its
  // distance is divided by at least kTurnScaleFloor (ranking.h): in a library where nobody
  // turns, the median difference is a few degrees of sway, which must not weigh like a turn.
  // Unavailable (0) without a left/right hip or shoulder pair.
  kTurn = 7,
  // Heading: the direction the root travels in the facing frame, (forward, left), saturating
  // with speed (HeadingDirection): (1, 0) walking forward, (-1, 0) backward, (0, +-1)
  // sideways, about 0 standing. Unavailable (0) as kTurn.
  kHeading = 8,
  // Strokes (rhythm_features.h): per hand, left then right (not mirror-invariant: which hand),
  // StrokeMeasure of its path relative to the chest in the facing frame: about 0 for a hand
  // raised once or hanging still, log(n) for n back-and-forth strokes of a wave. Unavailable
  // (0) without chest (or hips), both hands and a facing frame.
  kStrokes = 9,
};
inline constexpr int kFeatureGroupCount = 10;
inline constexpr std::array<int, kFeatureGroupCount> kGroupSizes = {63, 63, 3, 35, 40,
                                                                    3,  1,  1, 2,  2};
// The flat size of signature version 3 (groups kEnergy..kStance): GroupSpan reads those
// groups from such a vector.
inline constexpr int kVersion3FlatSize = 208;
// Contact thresholds of kContact, in body heights and body heights per second (5 cm and
// 0.85 m/s for a 1.7 m figure): loose enough for the jitter of a planted foot, tight enough
// that a swinging foot is off the ground.
inline constexpr double kContactHeight = 0.03;
inline constexpr double kContactSpeed = 0.5;
// The speed change counts twice in kTravel's distance: chosen among 1, 1.5, 2, 3, 4 on the
// queries of half of the Bandai styles (README "Similarity ranking"). As a group of its own
// it ranks about as well but outvotes the other groups on a trimmed copy of a clip, whose
// speed change differs from its original's.
inline constexpr double kSpeedChangeWeight = 2;
// Stance phases longer than this are walking or standing, which kContact already separates;
// the cap keeps a long stance from outweighing the differences between running gaits. Chosen
// among 0.3 to 2 s on half of the Bandai styles (README "Similarity ranking").
inline constexpr double kStanceCapSeconds = 0.5;
inline constexpr int kTimeProfileBins = 8;
const char* FeatureGroupName(FeatureGroup g);  // "energy", "distribution", ..., "strokes"

// Offset of a group in the flat layout, and the flat size (213; 208 in signature version 3,
// which had no kTurn, kHeading or kStrokes; 203 in version 2, whose kTravel had 2 values and
// which had no kContact or kStance).
int GroupOffset(FeatureGroup g);
int FlatFeatureSize();

struct MotionFeatures {
  std::array<std::vector<double>, kFeatureGroupCount> groups;  // sizes kGroupSizes
  double body_height = 0;  // the length unit of kTravel / kPose, in the file's units
  // The groups that could not be computed from this rig (e.g. kPose without hands), left 0.
  std::vector<FeatureGroup> unavailable;
  // Not ok when a per-frame track kept in a file could not be read back (frame_track.h): the
  // groups are then not the clip's.
  Status status = Status::Ok();

  std::span<const double> group(FeatureGroup g) const { return groups[static_cast<int>(g)]; }
};

// Computes every group from the clip smoothed by SmoothForFeatures(clip,
// kFeatureSmoothingSeconds); the energies are ComputeJointEnergies(smoothed, energy), in the
// mode asked for. The smoothed motion is read a block of frames at a time (SmoothedMotion,
// smoothed_motion.h), with the same bits as the whole smoothed copy, which is never made: the
// memory beyond the clip's own is a few per-frame tracks (facing, paths, feet, speeds).
// `mapping` is MapSkeleton(clip.skeleton). The clip must be valid (Analyze checks it).
//
// Body height: the path length (frame 0, joint to parent, summed) from the hips up to the head
// plus the longer of the hips-to-foot paths: unlike a bounding box it does not change with the
// pose or with how the rest pose is oriented. When the rig lacks hips, head or feet, the
// vertical extent of frame 0 is used; when that is below kMinBodyHeight (numeric_limits.h), 1.
// With parallel.threads > 1 the smoothing and the rotations run on several threads (the same
// numbers).
MotionFeatures ComputeMotionFeatures(const Clip& clip, const EnergyOptions& energy,
                                     const JointMapping& mapping, const Parallelism& parallel = {});
// The same, of `rows` (clip gives the skeleton, frame count and rate; its values may be empty).
MotionFeatures ComputeMotionFeatures(const Clip& clip, const MotionRows& rows,
                                     const EnergyOptions& energy, const JointMapping& mapping,
                                     const Parallelism& parallel = {});

// Frame-to-frame energies add up measurement jitter: 0.2 degrees of noise per channel and frame
// adds ~8 degrees per second per axis at 30 fps, more at 120 fps, so the same motion captured
// at another rate or with another amount of jitter would look different. Features are therefore
// computed from the motion low-passed over +-1/30 s (human movement has little content above
// ~5 Hz): every channel is replaced by its centred moving average over +-h frames,
// h = floor(half_window_seconds / frame_time + 0.001) (no smoothing when h < 1; the 0.001 lets
// a frame time written rounded up, 0.033334, still count as 1/30 s), rotation channels
// unwrapped first, the window shrunk at the clip's ends. The paper's signature energies
// (Signature::joints) are NOT smoothed. The half window is one frame at 30 fps and the same
// time at 60 and 120 fps (2 and 4 frames); at 20 fps or less nothing is smoothed. (Signature
// version 3 used +-0.05 s, which smoothed a 20 fps copy of a clip over 3 frames, 0.15 s, half
// as long again as the 30 fps original: a fast wave lost 40 % of its strokes, kStrokes.)
inline constexpr double kFeatureSmoothingSeconds = 1.0 / 30;
// The rows of SmoothedMotion for the whole clip, as a copy (for tests and tools; the features
// read the rows a block at a time). With parallel.threads > 1, ranges of frames are smoothed
// on several threads: the same values.
Clip SmoothForFeatures(const Clip& clip, double half_window_seconds,
                       const Parallelism& parallel = {});

// The groups concatenated in FeatureGroup order: FlatFeatureSize() values.
std::vector<double> FlattenFeatures(const MotionFeatures& f);
// One group's span in a flat vector. A vector of another length is an older layout: only the
// groups it had in the same place are read from it (a version-3 vector of 208 values: kEnergy
// to kStance; any other length: kEnergy, and kDistribution when long enough, the first 63 and
// 126 values of signature versions 1 and 2); its other groups are empty.
std::span<const double> GroupSpan(std::span<const double> flat, FeatureGroup g);

}  // namespace motiondb
