#include "engine/blend.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "engine/kinematics.h"
#include "engine/numeric_limits.h"
#include "engine/rotation.h"

namespace motiondb {

namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string ChannelList(const Joint& j) {
  std::string s;
  for (ChannelType c : j.channels) {
    if (!s.empty()) s += ' ';
    s += ChannelName(c);
  }
  return "'" + s + "'";
}

bool Near(double a, double b, double tolerance) {
  return std::fabs(a - b) <= tolerance * std::max({1.0, std::fabs(a), std::fabs(b)});
}

Status ValidateWindow(const Clip& a, const Clip& b, const BlendOptions& o) {
  const int fa = a.motion.frames, fb = b.motion.frames;
  if (o.before < 1) return InvalidArgument("before must be >= 1, got " + std::to_string(o.before));
  if (o.after < 1) return InvalidArgument("after must be >= 1, got " + std::to_string(o.after));
  if (fa < 1) return InvalidArgument("clip A has no frames");
  if (fb < 2) {
    return InvalidArgument("clip B needs at least 2 frames (cut_b + after), has " +
                           std::to_string(fb));
  }
  if (o.cut_a < 0 || o.cut_a >= fa) {
    return InvalidArgument("cut_a must be in [0, " + std::to_string(fa - 1) + "] (A has " +
                           std::to_string(fa) + " frames), got " + std::to_string(o.cut_a));
  }
  if (o.cut_a - o.before < 0) {
    return InvalidArgument("before must be in [1, cut_a = " + std::to_string(o.cut_a) +
                           "] so that t1 = cut_a - before >= 0, got " + std::to_string(o.before));
  }
  if (o.cut_b < 0 || o.cut_b >= fb) {
    return InvalidArgument("cut_b must be in [0, " + std::to_string(fb - 1) + "] (B has " +
                           std::to_string(fb) + " frames), got " + std::to_string(o.cut_b));
  }
  if (o.after > fb - 1 - o.cut_b) {  // cut_b + after >= fb, without overflowing
    std::string m = "cut_b + after must be a frame of B: cut_b " + std::to_string(o.cut_b) +
                    " + after " + std::to_string(o.after) + " > " + std::to_string(fb - 1);
    if (o.after <= fb - 1) {
      m += " (with this after, cut_b must be in [0, " + std::to_string(fb - 1 - o.after) + "])";
    } else {
      m += " (after must be in [1, " + std::to_string(fb - 1) + "] for B's " + std::to_string(fb) +
           " frames)";
    }
    return InvalidArgument(m);
  }
  if (o.up_axis < 0 || o.up_axis > 2) {
    return InvalidArgument("up_axis must be 0 (x), 1 (y) or 2 (z), got " +
                           std::to_string(o.up_axis));
  }
  if (!(o.offset_tolerance >= 0) || !std::isfinite(o.offset_tolerance)) {
    return InvalidArgument("offset_tolerance must be finite and >= 0");
  }
  return Status::Ok();
}

// Local rotations of the joints listed, for one frame row.
void LocalRotations(const Skeleton& s, const std::vector<int>& joints, std::span<const double> row,
                    std::vector<Quat>& out) {
  for (std::size_t i = 0; i < joints.size(); ++i) out[i] = JointRotation(s, joints[i], row);
}

// The BlendQuality peak over frames [first, last] of a sequence of `frames` rows given by
// row(f); see blend.h for the definition.
template <typename RowFn>
double PeakOverRows(const Skeleton& s, double dt, int frames, int first, int last, RowFn row) {
  const int lo = std::max(first, 1), hi = std::min(last, frames - 2);
  if (lo > hi || !(dt > 0)) return 0;
  std::vector<int> joints;
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    for (ChannelType c : s.joints[j].channels) {
      if (IsRotation(c)) {
        joints.push_back(static_cast<int>(j));
        break;
      }
    }
  }
  if (joints.empty()) return 0;
  std::vector<Quat> q_prev(joints.size()), q_cur(joints.size());
  std::vector<Vec3> w_prev(joints.size());
  LocalRotations(s, joints, row(lo - 1), q_prev);
  LocalRotations(s, joints, row(lo), q_cur);
  for (std::size_t i = 0; i < joints.size(); ++i) {
    w_prev[i] = RotationVectorDegrees(Multiply(q_cur[i], Conjugate(q_prev[i])));
  }
  // Work in degrees per frame and per frame^2; one division by dt^2 at the end.
  double peak2 = 0;
  for (int f = lo; f <= hi; ++f) {
    const std::span<const double> next_row = row(f + 1);
    for (std::size_t i = 0; i < joints.size(); ++i) {
      const Quat q_next = JointRotation(s, joints[i], next_row);
      const Vec3 w = RotationVectorDegrees(Multiply(q_next, Conjugate(q_cur[i])));
      const double dx = w[0] - w_prev[i][0], dy = w[1] - w_prev[i][1], dz = w[2] - w_prev[i][2];
      peak2 = std::max(peak2, dx * dx + dy * dy + dz * dz);
      w_prev[i] = w;
      q_cur[i] = q_next;
    }
  }
  return std::sqrt(peak2) / (dt * dt);
}

// The joint whose position channels root alignment moves: the moving root of A, or of B when
// B's is higher in the tree (A's root may stand still in a clip where B's moves).
int AlignmentRoot(const Clip& a, const Clip& b) {
  const int ra = MovingRootJoint(a), rb = MovingRootJoint(b);
  if (ra < 0) return rb;
  if (rb < 0) return ra;
  return a.skeleton.joints[rb].depth < a.skeleton.joints[ra].depth ? rb : ra;
}

// What root alignment adds to each channel of B (0 where it moves nothing), the joint it moves
// and the offset by axis: the one alignment of Blend and PlainCut.
struct RootAlignment {
  int joint = -1;
  Vec3 offset{0, 0, 0};
  std::vector<double> column_offset;
};

RootAlignment AlignRoot(const Clip& a, const Clip& b, const BlendOptions& options) {
  RootAlignment r;
  r.column_offset.assign(a.motion.channels, 0.0);
  if (!options.align_root) return r;
  r.joint = AlignmentRoot(a, b);
  if (r.joint < 0) return r;
  const Joint& root = a.skeleton.joints[r.joint];
  for (std::size_t k = 0; k < root.channels.size(); ++k) {
    const ChannelType c = root.channels[k];
    if (!IsPosition(c) || AxisOf(c) == options.up_axis) continue;
    const int col = root.first_channel + static_cast<int>(k);
    r.column_offset[col] = a.motion.at(options.cut_a, col) - b.motion.at(options.cut_b, col);
    r.offset[AxisOf(c)] = r.column_offset[col];
  }
  return r;
}

// Row f of the plain cut (blend.h: PlainCut) into `out`: A's row before cut_a, then B's from
// cut_b with the root alignment added.
void PlainCutRow(const Motion& a, const Motion& b, const BlendOptions& options,
                 const RootAlignment& align, int f, std::span<double> out) {
  if (f < options.cut_a) {
    std::copy_n(a.frame(f).begin(), out.size(), out.begin());
    return;
  }
  const std::span<const double> row = b.frame(options.cut_b + f - options.cut_a);
  for (std::size_t c = 0; c < out.size(); ++c) out[c] = row[c] + align.column_offset[c];
}

}  // namespace

Status CheckBlendCompatible(const Clip& a, const Clip& b) {
  const auto& ja = a.skeleton.joints;
  const auto& jb = b.skeleton.joints;
  if (ja.size() != jb.size()) {
    return FailedPrecondition("clips differ: joint count " + std::to_string(ja.size()) + " vs " +
                              std::to_string(jb.size()));
  }
  for (std::size_t i = 0; i < ja.size(); ++i) {
    const Joint& x = ja[i];
    const Joint& y = jb[i];
    const std::string at = "clips differ: joint " + std::to_string(i);
    if (x.name != y.name) return FailedPrecondition(at + ": '" + x.name + "' vs '" + y.name + "'");
    const std::string named = at + " '" + x.name + "'";
    if (x.parent != y.parent) {
      auto parent = [](const std::vector<Joint>& js, int p) {
        return p < 0 ? std::string("none (ROOT)") : "'" + js[p].name + "'";
      };
      return FailedPrecondition(named + ": parent " + parent(ja, x.parent) + " vs " +
                                parent(jb, y.parent));
    }
    if (x.channels != y.channels) {
      return FailedPrecondition(named + ": channels " + ChannelList(x) + " vs " + ChannelList(y));
    }
    if (x.end_sites.size() != y.end_sites.size()) {
      return FailedPrecondition(named + ": " + std::to_string(x.end_sites.size()) +
                                " End Site(s) vs " + std::to_string(y.end_sites.size()));
    }
  }
  if (a.skeleton.channel_count != b.skeleton.channel_count ||
      a.motion.channels != b.motion.channels) {
    return FailedPrecondition("clips differ: channel count " + std::to_string(a.motion.channels) +
                              " vs " + std::to_string(b.motion.channels));
  }
  const double ta = a.motion.frame_time, tb = b.motion.frame_time;
  if (!(std::fabs(ta - tb) <= 1e-9 * std::max(std::fabs(ta), std::fabs(tb)))) {
    return FailedPrecondition("clips differ: frame time " + Num(ta) + " vs " + Num(tb));
  }
  return Status::Ok();
}

OffsetDifference MeasureOffsetDifference(const Clip& a, const Clip& b, double offset_tolerance) {
  OffsetDifference d;
  const auto& ja = a.skeleton.joints;
  const auto& jb = b.skeleton.joints;
  auto consider = [&](double x, double y, const Joint& j, bool end_site) {
    if (Near(x, y, offset_tolerance)) return;
    const double diff = std::fabs(x - y);
    if (diff > d.largest) d = {diff, j.name, end_site};
  };
  for (std::size_t i = 0; i < ja.size() && i < jb.size(); ++i) {
    const Joint& x = ja[i];
    const Joint& y = jb[i];
    for (int axis = 0; axis < 3; ++axis) {
      const bool replaced = std::any_of(x.channels.begin(), x.channels.end(), [&](ChannelType c) {
        return IsPosition(c) && AxisOf(c) == axis;
      });
      if (!replaced) consider(x.offset[axis], y.offset[axis], x, false);
    }
    for (std::size_t e = 0; e < x.end_sites.size() && e < y.end_sites.size(); ++e) {
      for (int axis = 0; axis < 3; ++axis) {
        consider(x.end_sites[e][axis], y.end_sites[e][axis], x, true);
      }
    }
  }
  return d;
}

double PeakAngularAcceleration(const Clip& clip, int first, int last) {
  const Motion& m = clip.motion;
  return PeakOverRows(clip.skeleton, m.frame_time, m.frames, first, last,
                      [&](int f) { return m.frame(f); });
}

Result<BlendResult> Blend(const Clip& a, const Clip& b, const BlendOptions& options) {
  BlendResult r;
  MOTIONDB_RETURN_IF_ERROR(BlendInto(a, b, options, r));
  return r;
}

Status BlendInto(const Clip& a, const Clip& b, const BlendOptions& options, BlendResult& r) {
  MOTIONDB_RETURN_IF_ERROR(ValidateWindow(a, b, options));
  MOTIONDB_RETURN_IF_ERROR(CheckBlendCompatible(a, b));

  const Motion& ma = a.motion;
  const Motion& mb = b.motion;
  const int na = options.before, nb = options.after;
  const int t0 = options.cut_a, t1 = t0 - na, t2 = t0 + nb;
  const int cut_b = options.cut_b;
  const int channels = ma.channels;
  const int frames = options.cut_a + mb.frames - cut_b;
  const int tail_first_b = cut_b + nb + 1;  // first frame of B after the window
  const int tail_frames = mb.frames - tail_first_b;

  r.quality = BlendQuality{};
  r.offsets = MeasureOffsetDifference(a, b, options.offset_tolerance);
  r.t0 = t0;
  r.t1 = t1;
  r.t2 = t2;
  r.clip.skeleton = a.skeleton;
  Motion& out = r.clip.motion;
  out.frames = frames;
  out.channels = channels;
  out.frame_time = ma.frame_time;
  // Every value is written below, so a reused array needs no clearing.
  out.values.resize(static_cast<std::size_t>(frames) * channels);
  const std::size_t row_bytes = sizeof(double) * static_cast<std::size_t>(channels);
  if (t1 > 0) std::memcpy(out.frame(0).data(), ma.frame(0).data(), row_bytes * t1);
  if (tail_frames > 0) {
    std::memcpy(out.frame(t2 + 1).data(), mb.frame(tail_first_b).data(), row_bytes * tail_frames);
  }

  // What is added to each channel of B: the root alignment offset (before the formulas, so the
  // window blends towards the aligned B) and, for rotations, the whole turns of the unwrapping.
  const RootAlignment align = AlignRoot(a, b, options);
  const std::vector<double>& b_offset = align.column_offset;
  r.root_joint = align.joint;
  r.root_offset = align.offset;

  std::vector<double> c1(na + 1), c2(nb + 1);
  std::vector<bool> rotation(channels, false);
  for (const Joint& j : a.skeleton.joints) {
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
      rotation[j.first_channel + k] = IsRotation(j.channels[k]);
    }
  }
  std::vector<double> tail_add(channels, 0.0);
  for (int c = 0; c < channels; ++c) {
    for (int i = 0; i <= na; ++i) c1[i] = ma.at(t1 + i, c);
    for (int i = 0; i <= nb; ++i) c2[i] = mb.at(cut_b + i, c) + b_offset[c];
    if (rotation[c]) {
      // Each curve continuous from its first frame: C1 stays equal to A at t1, next to A[t1-1].
      for (int i = 1; i <= na; ++i) {
        c1[i] = c1[i - 1] + WrapDegrees(ma.at(t1 + i, c) - ma.at(t1 + i - 1, c));
      }
      for (int i = 1; i <= nb; ++i) {
        c2[i] = c2[i - 1] + WrapDegrees(mb.at(cut_b + i, c) - mb.at(cut_b + i - 1, c));
      }
      const double turns = 360.0 * std::round((c1[na] - c2[0]) / 360.0);
      for (double& v : c2) v += turns;
      tail_add[c] = 360.0 * std::round((c2[nb] - mb.at(cut_b + nb, c)) / 360.0);
    } else {
      tail_add[c] = b_offset[c];
    }
    const double cp1 = c1[0], p1 = c1[na], p2 = c2[0], cp2 = c2[nb];
    const double m1 = p1 - cp1, m2 = cp2 - p2;
    for (int i = 0; i <= na; ++i) {
      const double s = static_cast<double>(i) / na;
      const double s2 = s * s, s3 = s2 * s;
      const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h11 = s3 - s2,
                   h01 = -2 * s3 + 3 * s2;
      const double ha = cp1 * h00 + m1 / na * h10 + m2 / na * h11 + p2 * h01;
      const double t = static_cast<double>(i) / (2.0 * na);
      out.at(t1 + i, c) = t * ha + (1 - t) * c1[i];
    }
    for (int i = 1; i <= nb; ++i) {
      const double s = static_cast<double>(i) / nb;
      const double s2 = s * s, s3 = s2 * s;
      const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h11 = s3 - s2,
                   h01 = -2 * s3 + 3 * s2;
      const double hb = p1 * h00 + m1 / nb * h10 + m2 / nb * h11 + cp2 * h01;
      const double t = 0.5 + static_cast<double>(i) / (2.0 * nb);
      out.at(t0 + i, c) = (1 - t) * hb + t * c2[i];
    }
  }
  std::vector<int> shifted;
  for (int c = 0; c < channels; ++c) {
    if (tail_add[c] != 0) shifted.push_back(c);
  }
  if (!shifted.empty()) {
    for (int f = t2 + 1; f < frames; ++f) {
      double* row = out.frame(f).data();
      for (int c : shifted) row[c] += tail_add[c];
    }
  }

  // The rule for numbers holds for A and B, but root alignment and whole turns add to B's
  // values: a result outside the rule is refused here, never written as BVH the reader rejects.
  if (Status numbers = ValidateClipNumbers(r.clip, "the blended clip"); !numbers.ok()) {
    return FailedPrecondition(numbers.message());
  }
  const double dt = ma.frame_time;
  r.quality.blend_peak = PeakAngularAcceleration(r.clip, t1, t2);
  std::vector<double> cut_row(channels);
  r.quality.cut_peak = PeakOverRows(a.skeleton, dt, frames, t1, t2, [&](int f) {
    PlainCutRow(ma, mb, options, align, f, cut_row);
    return std::span<const double>(cut_row);
  });
  if (options.measure_sources) {
    r.quality.source_a_peak = PeakAngularAcceleration(a, 0, ma.frames - 1);
    r.quality.source_b_peak = PeakAngularAcceleration(b, 0, mb.frames - 1);
  }
  return Status::Ok();
}

Result<Clip> PlainCut(const Clip& a, const Clip& b, const BlendOptions& options) {
  MOTIONDB_RETURN_IF_ERROR(ValidateWindow(a, b, options));
  MOTIONDB_RETURN_IF_ERROR(CheckBlendCompatible(a, b));
  const RootAlignment align = AlignRoot(a, b, options);
  Clip cut;
  cut.skeleton = a.skeleton;
  Motion& m = cut.motion;
  m.frames = options.cut_a + b.motion.frames - options.cut_b;
  m.channels = a.motion.channels;
  m.frame_time = a.motion.frame_time;
  m.values.resize(static_cast<std::size_t>(m.frames) * m.channels);
  for (int f = 0; f < m.frames; ++f) PlainCutRow(a.motion, b.motion, options, align, f, m.frame(f));
  // As for Blend: root alignment can move B's root outside the rule for numbers.
  if (Status numbers = ValidateClipNumbers(cut, "the plain cut"); !numbers.ok()) {
    return FailedPrecondition(numbers.message());
  }
  return cut;
}

}  // namespace motiondb
