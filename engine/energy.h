// Joint energy, paper eq. 1 as fixed by docs/method.md §2.
//
//   E(j) = w(j) * sum_k V_j^k / MaxA_j^k   [ / ((N-1) * dt) with per-second normalisation ]
//
// w(j) = H - d(j), H = Skeleton::Height() (End Sites counted). V_j^k depends on the mode.
// Only rotation channels count: a joint without rotation channels has E = 0, and a one-frame
// clip has E = 0 everywhere.
#pragma once

#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/clip.h"
#include "engine/motion_rows.h"
#include "engine/parallel.h"
#include "engine/status.h"

namespace motiondb {

enum class EnergyMode {
  kRotvec,  // default: per-frame relative rotation as a rotation vector, |component| summed
  kEuler,   // sum of |wrap(A(t+1) - A(t))| per rotation channel
  kPaper,   // |sum of (A(t+1) - A(t))| = |A(N-1) - A(0)|, exactly as printed
};

enum class EnergyNormalization {
  kPerSecond,  // default: divide by the clip's duration (N-1) * dt
  kNone,       // the paper's plain sum
};

const char* EnergyModeName(EnergyMode m);              // "rotvec" | "euler" | "paper"
const char* NormalizationName(EnergyNormalization n);  // "per-second" | "none"
Result<EnergyMode> ParseEnergyMode(std::string_view s);
Result<EnergyNormalization> ParseNormalization(std::string_view s);

// MaxA_j^k: a joint's range of motion about each axis in degrees (default 180).
class RangeOfMotion {
 public:
  RangeOfMotion() = default;
  // Text format, one entry per line: "JOINT_NAME AXIS DEGREES" with AXIS one of x, y, z or '*'
  // (all three); '#' starts a comment; blank lines are ignored. DEGREES must be > 0 and finite.
  // Errors carry line and column.
  static Result<RangeOfMotion> Parse(std::string_view text);
  static Result<RangeOfMotion> ReadFile(const std::string& path);

  void Set(const std::string& joint, int axis, double degrees);
  double Get(std::string_view joint, int axis) const;  // 180 unless set
  bool empty() const { return table_.empty(); }

 private:
  std::map<std::string, Vec3, std::less<>> table_;
};

struct EnergyOptions {
  EnergyMode mode = EnergyMode::kRotvec;
  EnergyNormalization normalization = EnergyNormalization::kPerSecond;
  RangeOfMotion range_of_motion;
};

struct JointEnergy {
  int depth = 0;
  int weight = 0;          // w = H - d
  double energy = 0.0;     // E(j), the sum over the three axes
  Vec3 per_axis{0, 0, 0};  // the three terms of that sum (weighted, normalised), x y z
};

// One entry per joint of clip.skeleton, in file order. The rotvec mode's rotations run in SIMD
// lanes (rotation.h RotationBlocks) and, with parallel.threads > 1, on several threads: the same
// numbers for any thread count.
std::vector<JointEnergy> ComputeJointEnergies(const Clip& clip, const EnergyOptions& options,
                                              const Parallelism& parallel = {});
// The same, of `rows` (clip.motion gives the frame count and rate; its values may be empty).
std::vector<JointEnergy> ComputeJointEnergies(const Clip& clip, const MotionRows& rows,
                                              const EnergyOptions& options,
                                              const Parallelism& parallel = {});

// V_j^k of every joint in the euler and paper modes (degrees), from the frames given one at a
// time in order: per rotation channel summed over the steps in frame order, then the channels
// of a joint added in CHANNELS order (a joint without rotation channels, or fewer than 2
// frames, gives 0). ComputeJointEnergies walks a whole motion with it; the features pass, which
// reads its rows a block at a time, with its own rows.
class ChannelAmounts {
 public:
  // mode kEuler or kPaper; `frames` of the motion the rows will come from.
  ChannelAmounts(const Skeleton& skeleton, EnergyMode mode, int frames);
  // Row f, after row f - 1 (`previous`, unused for f = 0).
  void Add(int f, std::span<const double> row, std::span<const double> previous);
  // Once every row has been added: one entry per joint.
  std::vector<Vec3> Amounts() const;

 private:
  const Skeleton& skeleton_;
  EnergyMode mode_;
  int frames_;
  std::vector<int> columns_;          // every rotation channel, in joint and CHANNELS order
  std::vector<double> sums_;          // kEuler, per entry of columns_
  std::vector<double> first_, last_;  // kPaper: rows 0 and frames - 1
};

// The energies from amounts of motion already summed (amounts[j] = V_j^k in degrees, one per
// joint, options.mode's V), weighted and normalised exactly as ComputeJointEnergies does (a
// joint without rotation channels, or a clip without duration, still gets 0). For a caller that
// walks the frames anyway (ComputeMotionFeatures) and so shares each frame's rotations.
std::vector<JointEnergy> EnergiesFromAmounts(const Clip& clip, const EnergyOptions& options,
                                             std::span<const Vec3> amounts);

}  // namespace motiondb
