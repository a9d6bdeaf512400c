// The one way `show` (a stored clip, from the server) and `analyze` (a file, computed here)
// print a signature, so both say the same things the same way: the joint-tree depth and the
// character's height, energies, groups, and each joint's edit limits in energy units, as the
// factor by which the joint's motion may be scaled, and in degrees per second.
//
// Energy is proportional to angular speed (engine/energy.h: E(j) sums the per-frame rotation
// of the joint about each axis, divided by the axis' range of motion, times the weight w(j),
// over the clip's duration). Scaling a joint's motion by s scales its energy by s, so the
// limits [lower, upper] of a joint with energy E allow motion scaled by lower/E .. upper/E
// (an upper limit of +40 % energy is x1.40), and its mean angular speed
//   speed(j) = sum_k E_k(j) * MaxA_k / w(j)   [ / duration with normalization "none" ]
// degrees per second (the three axes' rotation-vector speeds summed) scales alike.
#pragma once

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace motiondb::cli {

struct SignatureView {
  struct Joint {
    std::string name;
    std::string canonical;
    int depth = 0;
    int weight = 0;
    double energy = 0;
    std::array<double, 3> energy_xyz{0, 0, 0};
    std::array<double, 3> range_of_motion{180, 180, 180};  // MaxA_k, degrees
    int cluster = 0;
    double lower = 0;  // energy limits; upper may be +infinity
    double upper = 0;
  };
  struct Cluster {
    std::vector<std::string> joints;
    double energy = 0;
    double stddev = 0;
  };
  std::string title;  // "FILE" or "<12-digit id> <name>"
  int frames = 0;
  double frame_time = 0;
  int tree_depth = 0;           // the paper's H
  double character_height = 0;  // file length units
  std::string rig;
  std::string energy_mode;    // "rotvec" | "euler" | "paper"
  std::string normalization;  // "per-second" | "none"
  int version = 0;
  std::vector<Joint> joints;
  std::vector<Cluster> clusters;  // clusters[0] the major group
  // False for a clip without motion (every joint energy <= kNoMotionEnergy): it has no major
  // group, and clusters[0] is then just the one cluster of all joints.
  bool motion = true;
};

// Derived per-joint figures (all +infinity where unbounded, NaN where undefined: E = 0).
struct JointLimits {
  double speed = 0;  // deg/s
  double scale_min = 0, scale_max = 0;
  double speed_min = 0, speed_max = 0;  // deg/s
};
JointLimits LimitsOf(const SignatureView& s, const SignatureView::Joint& j);

// Lowercase names for the API's enums, never the ENERGY_MODE_* spelling.
std::string EnergyModeText(int proto_value);     // 1 rotvec, 2 euler, 3 paper
std::string NormalizationText(int proto_value);  // 1 per-second, 2 none

// The human report (header, one table in cluster order, cluster summary).
void PrintSignatureReport(const SignatureView& s);
// The per-joint fields both commands' --json add, in this order: lower, upper, speed,
// scale_min, scale_max, speed_min, speed_max (JSON null when not finite: unbounded or
// undefined).
std::vector<std::pair<std::string, double>> LimitsFields(const SignatureView& s,
                                                         const SignatureView::Joint& j);

}  // namespace motiondb::cli
