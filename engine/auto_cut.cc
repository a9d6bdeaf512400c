#include "engine/auto_cut.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "engine/blend.h"
#include "engine/kinematics.h"
#include "engine/rotation.h"

namespace motiondb {

namespace {

// Pairs compared per axis in the coarse pass, and coarse pairs refined.
constexpr int kCoarseSamples = 200;
constexpr int kRefine = 8;
constexpr int kMaxWindow = 30;

// Per frame, per joint: the body-frame position (3) and tau * velocity (3).
// Computed for the clip's frames [first, first + count) only: what a search range and its
// comparison window need.
struct Features {
  int frames = 0;  // of the whole clip
  int first = 0;
  int count = 0;
  int joints = 0;
  std::vector<double> values;  // count * joints * 6
  const double* frame(int f) const {
    return values.data() + static_cast<std::size_t>(f - first) * joints * 6;
  }
};

// The two horizontal axes for an up axis, in a right-handed order.
void HorizontalAxes(int up, int& h1, int& h2) {
  h1 = (up + 1) % 3;
  h2 = (up + 2) % 3;
}

// Which rest axis of the root (one of the two horizontal ones) gives its facing: the one whose
// horizontal projection is longest on average over A's frames, so it never points up.
int FacingAxis(const std::vector<Quat>& root_rotations, int up) {
  int h1, h2;
  HorizontalAxes(up, h1, h2);
  double len[2] = {0, 0};
  const int axes[2] = {h1, h2};
  for (const Quat& q : root_rotations) {
    for (int k = 0; k < 2; ++k) {
      Vec3 e{0, 0, 0};
      e[axes[k]] = 1;
      const Vec3 d = Rotate(q, e);
      len[k] += std::hypot(d[h1], d[h2]);
    }
  }
  return len[1] > len[0] ? h2 : h1;
}

// World poses of frames [first, first + count).
struct Posed {
  int first = 0;
  int count = 0;
  std::vector<Vec3> positions;  // count * joints, world
  std::vector<Quat> root;       // count, the moving root's world rotation
  int joints = 0;
  int root_joint = 0;
  const Vec3* row(int f) const {
    return positions.data() + static_cast<std::size_t>(f - first) * joints;
  }
};

Posed Pose(const Clip& clip, int root_joint, int first, int last) {
  Posed p;
  p.first = first;
  p.count = last - first + 1;
  p.joints = static_cast<int>(clip.skeleton.joints.size());
  p.root_joint = root_joint;
  p.positions.resize(static_cast<std::size_t>(p.count) * p.joints);
  p.root.resize(p.count);
  WorldPose pose;
  for (int f = first; f <= last; ++f) {
    ComputeWorldPose(clip.skeleton, clip.motion.frame(f), pose);
    std::copy(pose.joint_positions.begin(), pose.joint_positions.end(),
              p.positions.begin() + static_cast<std::ptrdiff_t>(f - first) * p.joints);
    p.root[f - first] = pose.joint_rotations[p.root_joint];
  }
  return p;
}

// Features of frames [first, last] from poses of [first - 1, last + 1] (clipped to the clip).
Features MakeFeatures(const Posed& p, int frames, int first, int last, double dt, double tau,
                      int up, int facing) {
  int h1, h2;
  HorizontalAxes(up, h1, h2);
  Features out;
  out.frames = frames;
  out.first = first;
  out.count = last - first + 1;
  out.joints = p.joints;
  out.values.resize(static_cast<std::size_t>(out.count) * p.joints * 6);
  Vec3 e{0, 0, 0};
  e[facing] = 1;
  for (int f = first; f <= last; ++f) {
    const Vec3 d = Rotate(p.root[f - p.first], e);
    const double theta = std::atan2(d[h1], d[h2]);
    const double c = std::cos(theta), s = std::sin(theta);
    // Turns a horizontal vector so the facing points along +h2.
    auto turn = [&](const Vec3& v) {
      Vec3 r = v;
      r[h1] = v[h1] * c - v[h2] * s;
      r[h2] = v[h1] * s + v[h2] * c;
      return r;
    };
    const Vec3* row = p.row(f);
    Vec3 origin = row[p.root_joint];
    origin[up] = 0;
    const int prev = std::max(0, f - 1), next = std::min(frames - 1, f + 1);
    const double span = (next - prev) * dt;
    const Vec3* row_prev = p.row(prev);
    const Vec3* row_next = p.row(next);
    double* o = out.values.data() + static_cast<std::size_t>(f - first) * p.joints * 6;
    for (int j = 0; j < p.joints; ++j, o += 6) {
      const Vec3 rel{row[j][0] - origin[0], row[j][1] - origin[1], row[j][2] - origin[2]};
      const Vec3 pos = turn(rel);
      Vec3 vel{0, 0, 0};
      if (span > 0) {
        for (int k = 0; k < 3; ++k) vel[k] = (row_next[j][k] - row_prev[j][k]) / span * tau;
      }
      const Vec3 v = turn(vel);
      o[0] = pos[0], o[1] = pos[1], o[2] = pos[2];
      o[3] = v[0], o[4] = v[1], o[5] = v[2];
    }
  }
  return out;
}

// The moving root's world rotation over a few frames of A spread over the clip: enough to tell
// which horizontal rest axis gives its facing, at any range.
std::vector<Quat> FacingSample(const Clip& a) {
  std::vector<Quat> out;
  const int root = std::max(0, MovingRootJoint(a));
  const int frames = a.motion.frames;
  const int step = std::max(1, frames / 16);
  WorldPose pose;
  for (int f = 0; f < frames; f += step) {
    ComputeWorldPose(a.skeleton, a.motion.frame(f), pose);
    out.push_back(pose.joint_rotations[root]);
  }
  return out;
}

struct Prepared {
  Features a, b;
  int a_first = 0, a_last = 0, b_first = 0, b_last = 0;
  int window = 0;
};

Status ResolveRange(const FrameRange& r, int lo, int hi, const char* name, const char* clip,
                    int& first, int& last) {
  const std::string valid = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (lo > hi) {
    return InvalidArgument(std::string("clip ") + clip +
                           " is too short for the blend window: " + name + " has no valid frame");
  }
  if (r.first == -1 && r.last == -1) {
    first = lo;
    last = hi;
    return Status::Ok();
  }
  first = r.first == -1 ? lo : r.first;
  last = r.last == -1 ? hi : r.last;
  if (first < lo || last > hi || first > last) {
    return InvalidArgument(std::string(name) + " range [" + std::to_string(first) + ", " +
                           std::to_string(last) + "] must lie within " + valid +
                           " and not be empty");
  }
  return Status::Ok();
}

Result<Prepared> Prepare(const Clip& a, const Clip& b, const AutoCutOptions& o) {
  if (o.before < 1) return InvalidArgument("before must be >= 1, got " + std::to_string(o.before));
  if (o.after < 1) return InvalidArgument("after must be >= 1, got " + std::to_string(o.after));
  if (o.window < 0 || o.window > kMaxWindow) {
    return InvalidArgument("auto-cut window must be in [0, " + std::to_string(kMaxWindow) +
                           "] frames, got " + std::to_string(o.window));
  }
  if (o.up_axis < 0 || o.up_axis > 2) {
    return InvalidArgument("up_axis must be 0 (x), 1 (y) or 2 (z), got " +
                           std::to_string(o.up_axis));
  }
  MOTIONDB_RETURN_IF_ERROR(CheckBlendCompatible(a, b));
  Prepared p;
  MOTIONDB_RETURN_IF_ERROR(
      ResolveRange(o.range_a, o.before, a.motion.frames - 1, "cut_a", "A", p.a_first, p.a_last));
  MOTIONDB_RETURN_IF_ERROR(
      ResolveRange(o.range_b, 0, b.motion.frames - 1 - o.after, "cut_b", "B", p.b_first, p.b_last));
  const double dt = a.motion.frame_time;
  const double tau = 0.5 * (o.before + o.after) * dt;
  p.window = o.window;
  // Features of the ranges and their windows; poses one frame further for the velocities.
  const int fa = a.motion.frames, fb = b.motion.frames;
  const int a0 = std::max(0, p.a_first - o.window), a1 = std::min(fa - 1, p.a_last + o.window);
  const int b0 = std::max(0, p.b_first - o.window), b1 = std::min(fb - 1, p.b_last + o.window);
  const Posed pa =
      Pose(a, std::max(0, MovingRootJoint(a)), std::max(0, a0 - 1), std::min(fa - 1, a1 + 1));
  const Posed pb =
      Pose(b, std::max(0, MovingRootJoint(b)), std::max(0, b0 - 1), std::min(fb - 1, b1 + 1));
  // One facing axis for both clips (decided on A's rest axes at its frame 0), so their
  // headings are comparable.
  const int facing = FacingAxis(FacingSample(a), o.up_axis);
  p.a = MakeFeatures(pa, fa, a0, a1, dt, tau, o.up_axis, facing);
  p.b = MakeFeatures(pb, fb, b0, b1, dt, tau, o.up_axis, facing);
  return p;
}

double PairCost(const Prepared& p, int i, int j) {
  const int k0 = std::max({-p.window, -i, -j});
  const int k1 = std::min({p.window, p.a.frames - 1 - i, p.b.frames - 1 - j});
  // The features cover every in-clip frame of the window.
  const int n = p.a.joints * 6;
  double sum = 0;
  for (int k = k0; k <= k1; ++k) {
    const double* x = p.a.frame(i + k);
    const double* y = p.b.frame(j + k);
    for (int q = 0; q < n; ++q) {
      const double d = x[q] - y[q];
      sum += d * d;
    }
  }
  const int count = (k1 - k0 + 1) * p.a.joints;
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

struct Pair {
  double cost;
  int i, j;
  bool operator<(const Pair& o) const {
    if (cost != o.cost) return cost < o.cost;
    if (i != o.i) return i < o.i;
    return j < o.j;
  }
};

}  // namespace

Result<AutoCutResult> ChooseCut(const Clip& a, const Clip& b, const AutoCutOptions& options) {
  Result<Prepared> prepared = Prepare(a, b, options);
  if (!prepared.ok()) return prepared.status();
  const Prepared& p = *prepared;
  const int len_a = p.a_last - p.a_first + 1, len_b = p.b_last - p.b_first + 1;
  const int sa = std::max(1, (len_a + kCoarseSamples - 1) / kCoarseSamples);
  const int sb = std::max(1, (len_b + kCoarseSamples - 1) / kCoarseSamples);
  AutoCutResult r;
  std::vector<Pair> best;  // the kRefine best coarse pairs, sorted
  for (int i = p.a_first; i <= p.a_last; i += sa) {
    for (int j = p.b_first; j <= p.b_last; j += sb) {
      const Pair c{PairCost(p, i, j), i, j};
      ++r.compared;
      if (static_cast<int>(best.size()) < kRefine || c < best.back()) {
        best.insert(std::upper_bound(best.begin(), best.end(), c), c);
        if (static_cast<int>(best.size()) > kRefine) best.pop_back();
      }
    }
  }
  Pair winner = best.front();
  if (sa > 1 || sb > 1) {
    for (const Pair& c : best) {
      for (int i = std::max(p.a_first, c.i - sa + 1); i <= std::min(p.a_last, c.i + sa - 1); ++i) {
        for (int j = std::max(p.b_first, c.j - sb + 1); j <= std::min(p.b_last, c.j + sb - 1);
             ++j) {
          const Pair f{PairCost(p, i, j), i, j};
          ++r.compared;
          if (f < winner) winner = f;
        }
      }
    }
  }
  r.cut_a = winner.i;
  r.cut_b = winner.j;
  r.cost = winner.cost;
  return r;
}

Result<double> CutCost(const Clip& a, const Clip& b, int cut_a, int cut_b,
                       const AutoCutOptions& options) {
  AutoCutOptions o = options;
  o.range_a = {cut_a, cut_a};
  o.range_b = {cut_b, cut_b};
  Result<Prepared> prepared = Prepare(a, b, o);
  if (!prepared.ok()) return prepared.status();
  return PairCost(*prepared, cut_a, cut_b);
}

}  // namespace motiondb
