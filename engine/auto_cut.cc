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
constexpr int kCoarseSamples = 128;
constexpr int kRefine = 8;
constexpr int kMaxWindow = 30;

// Per frame, per joint: the body-frame position (3) and tau * velocity (3), computed for the
// clip's frames [first, first + count) only (what a search range and its comparison window
// need). Floats: half the memory to fill, far below the precision the distance needs.
struct Features {
  int frames = 0;  // of the whole clip
  int first = 0;
  int count = 0;
  int joints = 0;
  std::vector<float> values;  // count * joints * 6
  const float* frame(int f) const {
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

// Features of frames [first, last], posing the clip frame by frame (three poses held at a
// time: the frame and its neighbours, for the velocity), so memory is the features alone.
Features MakeFeatures(const Clip& clip, int root_joint, int first, int last, double dt, double tau,
                      int up, int facing) {
  int h1, h2;
  HorizontalAxes(up, h1, h2);
  const int frames = clip.motion.frames;
  Features out;
  out.frames = frames;
  out.first = first;
  out.count = last - first + 1;
  out.joints = static_cast<int>(clip.skeleton.joints.size());
  out.values.resize(static_cast<std::size_t>(out.count) * out.joints * 6);
  Vec3 e{0, 0, 0};
  e[facing] = 1;
  WorldPose prev, cur, next;
  auto pose = [&](int f, WorldPose& w) {
    ComputeWorldPose(clip.skeleton, clip.motion.frame(f), w);
  };
  int prev_f = std::max(0, first - 1), next_f = std::min(frames - 1, first + 1);
  pose(prev_f, prev);
  pose(first, cur);
  pose(next_f, next);
  for (int f = first; f <= last; ++f) {
    const Vec3 d = Rotate(cur.joint_rotations[root_joint], e);
    const double theta = std::atan2(d[h1], d[h2]);
    const double c = std::cos(theta), s = std::sin(theta);
    // Turns a horizontal vector so the facing points along +h2.
    auto turn = [&](const Vec3& v) {
      Vec3 r = v;
      r[h1] = v[h1] * c - v[h2] * s;
      r[h2] = v[h1] * s + v[h2] * c;
      return r;
    };
    Vec3 origin = cur.joint_positions[root_joint];
    origin[up] = 0;
    const double span = (next_f - prev_f) * dt;
    float* o = out.values.data() + static_cast<std::size_t>(f - first) * out.joints * 6;
    for (int j = 0; j < out.joints; ++j, o += 6) {
      const Vec3& q = cur.joint_positions[j];
      const Vec3 pos = turn(Vec3{q[0] - origin[0], q[1] - origin[1], q[2] - origin[2]});
      Vec3 vel{0, 0, 0};
      if (span > 0) {
        for (int k = 0; k < 3; ++k) {
          vel[k] = (next.joint_positions[j][k] - prev.joint_positions[j][k]) / span * tau;
        }
      }
      const Vec3 v = turn(vel);
      for (int k = 0; k < 3; ++k) {
        o[k] = static_cast<float>(pos[k]);
        o[3 + k] = static_cast<float>(v[k]);
      }
    }
    if (f == last) break;
    // Slide the three poses one frame on: prev = f, cur = f + 1, next = f + 2 (clamped).
    std::swap(prev, cur);
    std::swap(cur, next);
    prev_f = f;
    next_f = std::min(frames - 1, f + 2);
    if (next_f == f + 1) {
      next = cur;  // the last frame is its own "next"
    } else {
      pose(next_f, next);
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
  // Features of the ranges and their windows.
  const int fa = a.motion.frames, fb = b.motion.frames;
  const int a0 = std::max(0, p.a_first - o.window), a1 = std::min(fa - 1, p.a_last + o.window);
  const int b0 = std::max(0, p.b_first - o.window), b1 = std::min(fb - 1, p.b_last + o.window);
  // One facing axis for both clips (decided on A's rest axes at its frame 0), so their
  // headings are comparable.
  const int facing = FacingAxis(FacingSample(a), o.up_axis);
  p.a = MakeFeatures(a, std::max(0, MovingRootJoint(a)), a0, a1, dt, tau, o.up_axis, facing);
  p.b = MakeFeatures(b, std::max(0, MovingRootJoint(b)), b0, b1, dt, tau, o.up_axis, facing);
  return p;
}

double PairCost(const Prepared& p, int i, int j) {
  const int k0 = std::max({-p.window, -i, -j});
  const int k1 = std::min({p.window, p.a.frames - 1 - i, p.b.frames - 1 - j});
  // The features cover every in-clip frame of the window.
  const int n = p.a.joints * 6;
  double sum = 0;
  for (int k = k0; k <= k1; ++k) {
    const float* x = p.a.frame(i + k);
    const float* y = p.b.frame(j + k);
    for (int q = 0; q < n; ++q) {
      const double d = static_cast<double>(x[q]) - y[q];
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
  int sa = std::max(1, (len_a + kCoarseSamples - 1) / kCoarseSamples);
  int sb = std::max(1, (len_b + kCoarseSamples - 1) / kCoarseSamples);
  AutoCutResult r;
  std::vector<Pair> best;  // the kRefine best pairs so far, sorted
  auto consider = [&](int i, int j) {
    const Pair c{PairCost(p, i, j), i, j};
    ++r.compared;
    if (static_cast<int>(best.size()) < kRefine || c < best.back()) {
      if (std::find_if(best.begin(), best.end(),
                       [&](const Pair& x) { return x.i == i && x.j == j; }) != best.end()) {
        return;
      }
      best.insert(std::upper_bound(best.begin(), best.end(), c), c);
      if (static_cast<int>(best.size()) > kRefine) best.pop_back();
    }
  };
  for (int i = p.a_first; i <= p.a_last; i += sa) {
    for (int j = p.b_first; j <= p.b_last; j += sb) consider(i, j);
  }
  // Coarse to fine: around each of the best pairs, a grid 4 times finer over +-one step of
  // the previous grid, until the step is one frame.
  std::vector<std::pair<int, int>> seen;
  while (sa > 1 || sb > 1) {
    const int na = std::max(1, sa / 4), nb = std::max(1, sb / 4);
    const std::vector<Pair> around = best;
    for (const Pair& c : around) {
      for (int i = std::max(p.a_first, c.i - sa); i <= std::min(p.a_last, c.i + sa); i += na) {
        for (int j = std::max(p.b_first, c.j - sb); j <= std::min(p.b_last, c.j + sb); j += nb) {
          if (std::find(seen.begin(), seen.end(), std::make_pair(i, j)) != seen.end()) continue;
          seen.emplace_back(i, j);
          consider(i, j);
        }
      }
    }
    sa = na;
    sb = nb;
  }
  r.cut_a = best.front().i;
  r.cut_b = best.front().j;
  r.cost = best.front().cost;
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
