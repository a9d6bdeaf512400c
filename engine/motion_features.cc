#include "engine/motion_features.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "engine/direction_features.h"
#include "engine/frame_track.h"
#include "engine/kinematics.h"
#include "engine/large_buffer.h"
#include "engine/numeric_limits.h"
#include "engine/parallel.h"
#include "engine/pose_blocks.h"
#include "engine/rhythm_features.h"
#include "engine/rotation.h"
#include "engine/signature.h"
#include "engine/smoothed_motion.h"

namespace motiondb {

const char* FeatureGroupName(FeatureGroup g) {
  switch (g) {
    case FeatureGroup::kEnergy:
      return "energy";
    case FeatureGroup::kDistribution:
      return "distribution";
    case FeatureGroup::kTravel:
      return "travel";
    case FeatureGroup::kPose:
      return "pose";
    case FeatureGroup::kTimeProfile:
      return "time_profile";
    case FeatureGroup::kContact:
      return "contact";
    case FeatureGroup::kStance:
      return "stance";
    case FeatureGroup::kTurn:
      return "turn";
    case FeatureGroup::kHeading:
      return "heading";
    case FeatureGroup::kStrokes:
      return "strokes";
  }
  return "?";
}

int GroupOffset(FeatureGroup g) {
  int offset = 0;
  for (int i = 0; i < static_cast<int>(g); ++i) offset += kGroupSizes[i];
  return offset;
}

int FlatFeatureSize() {
  return GroupOffset(static_cast<FeatureGroup>(kFeatureGroupCount - 1)) +
         kGroupSizes[kFeatureGroupCount - 1];
}

namespace {

// Joint index of each canonical name the features use, -1 when the rig has none.
int Find(const JointMapping& m, const std::string& canonical) {
  for (std::size_t i = 0; i < m.canonical.size(); ++i) {
    if (m.canonical[i] == canonical) return static_cast<int>(i);
  }
  return -1;
}

double Distance(const Vec3& a, const Vec3& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

// Sum of joint-to-parent distances from `joint` up to `ancestor`, or -1 when `ancestor` is not
// above `joint`.
double PathLength(const Skeleton& sk, const WorldPose& pose, int joint, int ancestor) {
  double length = 0;
  while (joint >= 0 && joint != ancestor) {
    const int parent = sk.joints[joint].parent;
    if (parent < 0) return -1;
    length += Distance(pose.joint_positions[joint], pose.joint_positions[parent]);
    joint = parent;
  }
  return joint == ancestor ? length : -1;
}

double BodyHeight(const Clip& clip, const JointMapping& m, const WorldPose& first) {
  const int hips = Find(m, "hips");
  const int head = Find(m, "head");
  const int lf = Find(m, "left_foot");
  const int rf = Find(m, "right_foot");
  if (hips >= 0 && head >= 0 && (lf >= 0 || rf >= 0)) {
    const double up = PathLength(clip.skeleton, first, head, hips);
    const double down = std::max(lf >= 0 ? PathLength(clip.skeleton, first, lf, hips) : -1,
                                 rf >= 0 ? PathLength(clip.skeleton, first, rf, hips) : -1);
    if (up > 0 && down > 0 && up + down >= kMinBodyHeight) return up + down;
  }
  double lo = 0, hi = 0;
  bool any = false;
  auto extend = [&](const Vec3& p) {
    lo = any ? std::min(lo, p[1]) : p[1];
    hi = any ? std::max(hi, p[1]) : p[1];
    any = true;
  };
  for (const Vec3& p : first.joint_positions) extend(p);
  for (const Vec3& p : first.end_site_positions) extend(p);
  // Below kMinBodyHeight a figure has no usable height (numeric_limits.h): lengths divided by
  // 1e-300 would overflow.
  return hi - lo >= kMinBodyHeight ? hi - lo : 1.0;
}

struct Stats {
  double sum = 0, sum_sq = 0, max = -1e300, min = 1e300;
  int n = 0;
  void Add(double x) {
    sum += x;
    sum_sq += x * x;
    max = std::max(max, x);
    min = std::min(min, x);
    ++n;
  }
  double Mean() const { return n ? sum / n : 0; }
  double Std() const {
    if (!n) return 0;
    const double m = Mean();
    return std::sqrt(std::max(0.0, sum_sq / n - m * m));
  }
};

// The five body parts of the time profile, as canonical names.
const std::array<std::vector<std::string>, 5>& BodyParts() {
  static const std::array<std::vector<std::string>, 5> kParts = {{
      {"hips", "spine", "chest", "neck", "head"},
      {"left_shoulder", "left_upper_arm", "left_lower_arm", "left_hand"},
      {"right_shoulder", "right_upper_arm", "right_lower_arm", "right_hand"},
      {"left_upper_leg", "left_lower_leg", "left_foot", "left_toe"},
      {"right_upper_leg", "right_lower_leg", "right_foot", "right_toe"},
  }};
  return kParts;
}

void EnergyGroups(const std::vector<JointEnergy>& energies, const JointMapping& m,
                  MotionFeatures& out) {
  const auto& slots = FeatureSlots();
  std::vector<double>& e = out.groups[static_cast<int>(FeatureGroup::kEnergy)];
  std::vector<double>& d = out.groups[static_cast<int>(FeatureGroup::kDistribution)];
  double total = 0;
  std::vector<double> raw(3 * slots.size(), 0.0);
  for (std::size_t s = 0; s < slots.size(); ++s) {
    const int j = Find(m, slots[s]);
    if (j < 0 || j >= static_cast<int>(energies.size())) continue;
    for (int a = 0; a < 3; ++a) {
      raw[3 * s + a] = energies[j].per_axis[a];
      total += raw[3 * s + a];
    }
  }
  for (std::size_t i = 0; i < raw.size(); ++i) {
    e[i] = raw[i];
    d[i] = total > 0 ? std::sqrt(raw[i] / total) : 0.0;
  }
}

// Orders two rows of a per-effector / per-part table so the one with the larger key comes first.
void OrderPair(std::vector<double>& v, int row_a, int row_b, int width, double key_a,
               double key_b) {
  if (key_a >= key_b) return;
  for (int k = 0; k < width; ++k) std::swap(v[row_a * width + k], v[row_b * width + k]);
}

// Per frame, for one foot: the height of its lowest joint (Y up) and the horizontal speed of
// its slowest joint, in body heights (per second), collected frame by frame (frame_track.h: on
// disk beyond a block for a clip whose rows are).
struct FootTrack {
  explicit FootTrack(const std::string* spill_dir) : low(spill_dir), speed(spill_dir) {}
  std::vector<int> joints;  // the foot and toe joints the rig has
  FrameTrack low, speed;
  std::vector<Vec3> previous;
  int frames = 0;

  void Add(const WorldPose& pose, double frame_time, double height) {
    double y = 1e300, v = 1e300;
    for (std::size_t k = 0; k < joints.size(); ++k) {
      const Vec3& p = pose.joint_positions[joints[k]];
      y = std::min(y, p[1] / height);
      if (frames > 0 && frame_time > 0) {
        const Vec3& q = previous[k];
        v = std::min(v, std::hypot(p[0] - q[0], p[2] - q[2]) / frame_time / height);
      }
      previous[k] = p;
    }
    low.Add(y);
    // Frame 0 has no step before it: it gets frame 1's speed (0 for a one-frame clip, Finish).
    if (frames == 1) speed.Add(v);
    if (frames >= 1) speed.Add(v);
    ++frames;
  }
  void Finish() {
    if (frames == 1) speed.Add(0.0);
  }
};

// kContact and kStance from the two feet's tracks.
void ContactGroups(const std::array<FootTrack, 2>& feet, double frame_time, MotionFeatures& out) {
  const std::size_t values = feet[0].low.size() + feet[1].low.size();
  if (values == 0) return;
  const std::size_t at = static_cast<std::size_t>(0.05 * static_cast<double>(values - 1));
  const double floor = NthSmallest(feet[0].low, feet[1].low, at);
  const std::size_t frames = feet[0].low.size();
  struct OnGround {
    FrameTrack::Reader low, speed;
    double floor;
    bool Next() {
      const double l = low.Next(), s = speed.Next();
      return l - floor < kContactHeight && s < kContactSpeed;
    }
  };
  // A foot's stance: a run of frames on the ground, counted when both its ends were seen.
  double stance_sum = 0;
  int stances = 0;
  struct Stance {
    std::size_t start = 0;
    bool on = false;
  };
  auto step = [&](Stance& st, bool on, std::size_t f) {
    if (on && !st.on) st.start = f;
    if (!on && st.on && st.start > 0) {  // it ends at f, before the clip's end
      stance_sum += static_cast<double>(f - st.start) * frame_time;
      ++stances;
    }
    st.on = on;
  };
  // Both feet frame by frame for the counts, the left foot's stances with them; then the right
  // foot's (the stances are summed foot after foot).
  OnGround left{FrameTrack::Reader(feet[0].low), FrameTrack::Reader(feet[0].speed), floor};
  OnGround right{FrameTrack::Reader(feet[1].low), FrameTrack::Reader(feet[1].speed), floor};
  double down = 0, flight = 0, both = 0;
  Stance left_stance;
  for (std::size_t f = 0; f < frames; ++f) {
    const bool l = left.Next(), r = right.Next();
    const int n = l + r;
    down += n;
    flight += n == 0;
    both += n == 2;
    step(left_stance, l, f);
  }
  const double n = static_cast<double>(frames);
  out.groups[static_cast<int>(FeatureGroup::kContact)] = {down / (2 * n), flight / n, both / n};
  OnGround right_again{FrameTrack::Reader(feet[1].low), FrameTrack::Reader(feet[1].speed), floor};
  Stance right_stance;
  for (std::size_t f = 0; f < frames; ++f) step(right_stance, right_again.Next(), f);
  out.groups[static_cast<int>(FeatureGroup::kStance)][0] =
      stances ? std::min(kStanceCapSeconds, stance_sum / stances) : kStanceCapSeconds;
}

}  // namespace

Clip SmoothForFeatures(const Clip& clip, double half_window_seconds, const Parallelism& parallel) {
  const Motion& m = clip.motion;
  const SmoothedMotion smoothed(clip.skeleton, m, half_window_seconds);
  if (!smoothed.smooths()) return clip.Copy();
  Clip out;
  out.skeleton = clip.skeleton;
  out.motion.frames = m.frames;
  out.motion.channels = m.channels;
  out.motion.frame_time = m.frame_time;
  out.motion.values.reserve(m.values.size());
  AdviseHugePages(out.motion.values.data(), m.values.size() * sizeof(double));
  out.motion.values.resize(m.values.size());
  const int pieces = PieceCount(static_cast<std::size_t>(m.frames),
                                static_cast<std::size_t>(std::max(1, parallel.min_chunk_frames)),
                                parallel.threads);
  // Rows are the same whatever range they are asked in: each piece a few rows at a time, so
  // that the scratch stays small.
  constexpr int kStep = 256;
  ParallelFor(pieces, [&](int k) {
    const int begin = static_cast<int>(static_cast<long long>(m.frames) * k / pieces);
    const int end = static_cast<int>(static_cast<long long>(m.frames) * (k + 1) / pieces);
    SmoothedMotion::Cursor cursor = smoothed.Start(kStep);
    for (int f = begin; f < end; f += kStep) {
      smoothed.Rows(f, std::min(kStep, end - f), cursor, out.motion.frame(f).data());
    }
  });
  return out;
}

MotionFeatures ComputeMotionFeatures(const Clip& original, const EnergyOptions& energy,
                                     const JointMapping& mapping, const Parallelism& parallel) {
  return ComputeMotionFeatures(original, InMemoryRows(original.motion), energy, mapping, parallel);
}

MotionFeatures ComputeMotionFeatures(const Clip& original, const MotionRows& input,
                                     const EnergyOptions& energy, const JointMapping& mapping,
                                     const Parallelism& parallel) {
  MotionFeatures out;
  for (int g = 0; g < kFeatureGroupCount; ++g) out.groups[g].assign(kGroupSizes[g], 0.0);
  // The smoothed motion is read a block of frames at a time, as RotationBlocks computes it
  // (rotations.row()): no smoothed copy of the whole clip.
  const SmoothedMotion smoothed(original.skeleton, input, kFeatureSmoothingSeconds);

  const Skeleton& sk = original.skeleton;
  const Motion& m = original.motion;  // for its frame count and rate only: rows are smoothed
  const int frames = m.frames;
  const std::size_t joint_count = sk.joints.size();

  const int hips = Find(mapping, "hips");
  const std::array<int, 5> effectors = {Find(mapping, "head"), Find(mapping, "left_hand"),
                                        Find(mapping, "right_hand"), Find(mapping, "left_foot"),
                                        Find(mapping, "right_foot")};
  const bool pose_ok =
      hips >= 0 && std::all_of(effectors.begin(), effectors.end(), [](int j) { return j >= 0; });
  // Of the smoothed values, not the input's: a moving average can move a constant channel by a
  // rounding ((x + x + x) / 3 need not be x).
  SmoothedMotion::Cursor position_cursor = smoothed.Start();
  const int root = MovingRootJointOf(
      sk, frames, [&](int f, int c) { return smoothed.PositionValue(f, c, position_cursor); });

  // Rows read from a file keep their long tracks in files too (frame_track.h).
  const std::string* spill_dir = input.spill_dir();
  std::array<FootTrack, 2> feet{FootTrack(spill_dir), FootTrack(spill_dir)};
  for (int side = 0; side < 2; ++side) {
    for (const char* part : {"foot", "toe"}) {
      const int j = Find(mapping, std::string(side == 0 ? "left_" : "right_") + part);
      if (j >= 0) feet[side].joints.push_back(j);
    }
    feet[side].previous.resize(feet[side].joints.size());
  }
  const bool contact_ok = !feet[0].joints.empty() && !feet[1].joints.empty();
  // After frame 0 (body height, which may read every joint) only these joints' positions are
  // read: forward kinematics skips the rest (fingers, End Sites).
  // The facing frame's joints, and the chest the hands' strokes are measured from.
  const std::array<int, 4> sides = {
      Find(mapping, "left_upper_leg"), Find(mapping, "right_upper_leg"),
      Find(mapping, "left_upper_arm"), Find(mapping, "right_upper_arm")};
  const bool hip_pair = sides[0] >= 0 && sides[1] >= 0;
  const bool shoulder_pair = sides[2] >= 0 && sides[3] >= 0;
  const int chest = Find(mapping, "chest") >= 0 ? Find(mapping, "chest") : hips;
  const bool strokes_ok = chest >= 0 && effectors[1] >= 0 && effectors[2] >= 0;
  // While every frame has a facing: the turn, the root's travel in the facing frame and the
  // hands' strokes, summed frame by frame.
  bool facing_ok = hip_pair || shoulder_pair;
  int facing_frames = 0;
  TurnSum turn;
  BodyFrameVelocitySum travel_in_facing;
  std::array<StrokeSampler, 2> hand_strokes{
      StrokeSampler(static_cast<std::size_t>(frames), m.frame_time),
      StrokeSampler(static_cast<std::size_t>(frames), m.frame_time)};
  std::vector<int> placed = {hips, root, chest};
  placed.insert(placed.end(), sides.begin(), sides.end());
  placed.insert(placed.end(), effectors.begin(), effectors.end());
  for (const FootTrack& t : feet) placed.insert(placed.end(), t.joints.begin(), t.joints.end());
  placed = WithAncestors(sk, placed);

  // Per-part weighted angular speed per frame step, for the time profile.
  const auto& parts = BodyParts();
  std::array<std::vector<int>, 5> part_joints;
  for (int p = 0; p < 5; ++p) {
    for (const std::string& name : parts[p]) {
      const int j = Find(mapping, name);
      if (j >= 0) part_joints[p].push_back(j);
    }
  }
  const int height_weight = sk.Height();
  const int bins = kTimeProfileBins;
  std::array<std::array<double, kTimeProfileBins>, 5> profile{};
  std::array<int, kTimeProfileBins> bin_steps{};

  // Each of these joints' local rotation and step is computed once per frame (RotationBlocks,
  // a block of frames at a time) and shared by forward kinematics, the time profile and, in the
  // rotvec mode, the energies of the feature slots; the other joints' are not needed.
  const bool rotvec = energy.mode == EnergyMode::kRotvec;
  std::vector<int> rotated = placed;
  for (const std::vector<int>& part : part_joints) {
    rotated.insert(rotated.end(), part.begin(), part.end());
  }
  if (rotvec) {
    for (const std::string& slot : FeatureSlots()) rotated.push_back(Find(mapping, slot));
  }
  rotated.push_back(-1);  // never empty (empty would mean every joint)
  RotationBlocks rotations(sk, smoothed, parallel, rotated);
  rotations.Compute(0);
  // The placed joints' positions, a block of frames at a time.
  PoseBlocks poses(sk, placed);
  poses.Compute(rotations);
  // The body height reads frame 0's whole pose (End Sites too, when it falls back to the
  // figure's extent).
  std::vector<Quat> first(joint_count);
  LaneJointRotations(sk, rotations.row(0), first);
  WorldPose pose;
  ComputeWorldPose(sk, rotations.row(0), first, pose);
  const double height = BodyHeight(original, mapping, pose);
  out.body_height = height;

  std::array<Stats, 5> up_stats, radial_stats;
  Stats travel;
  FrameTrack speeds(spill_dir);  // per frame step, for the speed change
  std::vector<Vec3> amounts(rotvec ? joint_count : 0, Vec3{0, 0, 0});  // V_j^k, rotvec mode
  std::optional<ChannelAmounts> channel_amounts;                       // the other modes
  if (!rotvec) channel_amounts.emplace(sk, energy.mode, frames);
  Vec3 root_prev = root >= 0 ? pose.joint_positions[root] : Vec3{0, 0, 0};
  const Vec3 root_first = root_prev;
  for (int f = 0; f < frames; ++f) {
    const int in_block = f % RotationBlocks::kFrames;
    if (f > 0 && in_block == 0) {
      rotations.Compute(f / RotationBlocks::kFrames);
      poses.Compute(rotations);
    }
    if (in_block == 0 && rotvec) {
      // The rotvec energy: the steps' |components| summed, a block at a time.
      for (std::size_t j = 0; j < joint_count; ++j) {
        const Vec3& a = rotations.step_amount(static_cast<int>(j));
        for (int k = 0; k < 3; ++k) amounts[j][k] += a[k];
      }
    }
    const std::span<const double> row = rotations.row(in_block);
    if (channel_amounts) channel_amounts->Add(f, row, rotations.row(in_block - 1));
    for (int j : placed) pose.joint_positions[j] = poses.position(j, in_block);
    if (contact_ok) {
      for (FootTrack& t : feet) t.Add(pose, m.frame_time, height);
    }
    if (facing_ok) {
      const auto& p = pose.joint_positions;
      std::optional<std::pair<Vec3, Vec3>> hip_vec, shoulder_vec;
      if (hip_pair) hip_vec = std::pair{p[sides[0]], p[sides[1]]};
      if (shoulder_pair) shoulder_vec = std::pair{p[sides[2]], p[sides[3]]};
      if (const std::optional<Facing> f = FacingOf(hip_vec, shoulder_vec)) {
        ++facing_frames;
        turn.Add(*f);
        if (root >= 0) travel_in_facing.Add(p[root], *f);
        if (strokes_ok) {
          for (int side = 0; side < 2; ++side) {
            hand_strokes[side].Add(ToBodyFrame(p[effectors[1 + side]], p[chest], *f, height));
          }
        }
      } else {
        facing_ok = false;
      }
    }
    if (pose_ok) {
      const Vec3& h = pose.joint_positions[hips];
      for (int e = 0; e < 5; ++e) {
        const Vec3& p = pose.joint_positions[effectors[e]];
        up_stats[e].Add((p[1] - h[1]) / height);
        radial_stats[e].Add(std::hypot(p[0] - h[0], p[2] - h[2]) / height);
      }
    }
    if (f == 0) continue;
    // Step f-1 -> f falls in the bin of its midpoint in normalised time.
    const double t = (f - 0.5) / std::max(1, frames - 1);
    const int bin = std::min(bins - 1, static_cast<int>(t * bins));
    ++bin_steps[bin];
    if (root >= 0) {
      const Vec3& r = pose.joint_positions[root];
      const double speed =
          std::hypot(r[0] - root_prev[0], r[2] - root_prev[2]) / m.frame_time / height;
      travel.Add(speed);
      speeds.Add(speed);
      root_prev = r;
    }
    // The time profile sums the steps' angles.
    for (int p = 0; p < 5; ++p) {
      for (int j : part_joints[p]) {
        profile[p][bin] += (height_weight - sk.joints[j].depth) * rotations.step_angle(j, in_block);
      }
    }
  }
  // EnergiesFromAmounts reads only the skeleton, frame count and rate, the same in the
  // smoothed motion.
  EnergyGroups(EnergiesFromAmounts(original, energy, rotvec ? amounts : channel_amounts->Amounts()),
               mapping, out);

  std::vector<double>& tr = out.groups[static_cast<int>(FeatureGroup::kTravel)];
  if (root >= 0 && frames > 1) {
    tr[0] = travel.Mean();
    tr[1] = std::hypot(root_prev[0] - root_first[0], root_prev[2] - root_first[2]) / height /
            m.DurationSeconds();
    // A third of the steps, at least one (a two-frame clip compares its one step with itself).
    const std::size_t third = std::max<std::size_t>(1, speeds.size() / 3);
    double first = 0, last = 0;
    speeds.ForEachPiece(0, third, [&](const double* v, std::size_t, std::size_t n) {
      for (std::size_t i = 0; i < n; ++i) first += v[i];
    });
    // The last third from the end backwards.
    speeds.ForEachPieceBackward(speeds.size() - third, speeds.size(),
                                [&](const double* v, std::size_t, std::size_t n) {
                                  for (std::size_t i = n; i-- > 0;) last += v[i];
                                });
    tr[2] = kSpeedChangeWeight * (last - first) / third;
    if (out.status.ok()) out.status = speeds.status();
  } else {
    out.unavailable.push_back(FeatureGroup::kTravel);
  }

  std::vector<double>& po = out.groups[static_cast<int>(FeatureGroup::kPose)];
  if (pose_ok) {
    for (int e = 0; e < 5; ++e) {
      const double row[7] = {up_stats[e].Mean(), up_stats[e].Std(),      up_stats[e].max,
                             up_stats[e].min,    radial_stats[e].Mean(), radial_stats[e].Std(),
                             radial_stats[e].max};
      for (int k = 0; k < 7; ++k) po[7 * e + k] = row[k];
    }
    OrderPair(po, 1, 2, 7, up_stats[1].max, up_stats[2].max);
    OrderPair(po, 3, 4, 7, up_stats[3].Mean(), up_stats[4].Mean());
  } else {
    out.unavailable.push_back(FeatureGroup::kPose);
  }

  std::vector<double>& tp = out.groups[static_cast<int>(FeatureGroup::kTimeProfile)];
  double total = 0;
  std::array<double, 5> part_total{};
  for (int p = 0; p < 5; ++p) {
    for (int b = 0; b < bins; ++b) {
      // Mean per step inside the bin, so bins with fewer steps are not penalised.
      const double v = bin_steps[b] ? profile[p][b] / bin_steps[b] : 0.0;
      tp[p * bins + b] = v;
      part_total[p] += v;
      total += v;
    }
  }
  if (total > 0) {
    OrderPair(tp, 1, 2, bins, part_total[1], part_total[2]);
    OrderPair(tp, 3, 4, bins, part_total[3], part_total[4]);
    for (double& v : tp) v = std::sqrt(v / total);
  } else {
    out.unavailable.push_back(FeatureGroup::kTimeProfile);
  }

  if (contact_ok) {
    for (FootTrack& t : feet) t.Finish();
    ContactGroups(feet, m.frame_time, out);
    for (const FootTrack& t : feet) {
      for (const FrameTrack* track : {&t.low, &t.speed}) {
        if (out.status.ok()) out.status = track->status();
      }
    }
  } else {
    out.unavailable.push_back(FeatureGroup::kContact);
    out.unavailable.push_back(FeatureGroup::kStance);
  }

  if (facing_ok && facing_frames > 0) {
    out.groups[static_cast<int>(FeatureGroup::kTurn)][0] = turn.radians();
    if (root >= 0) {
      const std::array<double, 2> heading =
          HeadingDirection(travel_in_facing.Velocity(m.frame_time, height));
      out.groups[static_cast<int>(FeatureGroup::kHeading)] = {heading[0], heading[1]};
    } else {
      out.unavailable.push_back(FeatureGroup::kHeading);
    }
  } else {
    out.unavailable.push_back(FeatureGroup::kTurn);
    out.unavailable.push_back(FeatureGroup::kHeading);
  }
  if (facing_ok && strokes_ok && facing_frames > 0) {
    for (int side = 0; side < 2; ++side) {
      out.groups[static_cast<int>(FeatureGroup::kStrokes)][side] = hand_strokes[side].Measure();
    }
  } else {
    out.unavailable.push_back(FeatureGroup::kStrokes);
  }
  return out;
}

std::vector<double> FlattenFeatures(const MotionFeatures& f) {
  std::vector<double> flat;
  flat.reserve(FlatFeatureSize());
  for (const auto& g : f.groups) flat.insert(flat.end(), g.begin(), g.end());
  return flat;
}

std::span<const double> GroupSpan(std::span<const double> flat, FeatureGroup g) {
  const int offset = GroupOffset(g);
  const int size = kGroupSizes[static_cast<int>(g)];
  const int n = static_cast<int>(flat.size());
  // Energy and distribution lead every layout (versions 1 to 4); the groups after them moved in
  // version 3; version 4 appended kTurn, kHeading and kStrokes.
  const bool shared_prefix = offset + size <= GroupOffset(FeatureGroup::kTravel);
  const bool version3 = n == kVersion3FlatSize && offset + size <= kVersion3FlatSize;
  if (n < offset + size || (n != FlatFeatureSize() && !shared_prefix && !version3)) return {};
  return flat.subspan(offset, size);
}

}  // namespace motiondb
