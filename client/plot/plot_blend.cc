#include "client/plot/plot_blend.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "engine/rotation.h"

namespace motiondb::cli {
namespace {

// Series in plot order and colour: A, B, plain cut, blend.
constexpr Rgb kColorA = kPalette[1];
constexpr Rgb kColorB = kPalette[2];
constexpr Rgb kColorCut = {0.45, 0.45, 0.45};
constexpr Rgb kColorBlend = kPalette[0];

using Series = std::vector<std::optional<double>>;  // per output frame; nullopt = no sample

// Each step of a rotation curve replaced by its equivalent in (-180, 180]: continuous curves.
void Unwrap(Series& s) {
  std::optional<double> prev_raw, prev_out;
  for (auto& v : s) {
    if (!v) continue;
    if (prev_raw) {
      const double raw = *v;
      *v = *prev_out + WrapDegrees(raw - *prev_raw);
      prev_raw = raw;
    } else {
      prev_raw = *v;
    }
    prev_out = *v;
  }
}

// Shifts s by whole turns so that its value at index i is within 180 of target.
void Align(Series& s, std::size_t i, double target) {
  if (i >= s.size() || !s[i]) return;
  const double turns = std::round((target - *s[i]) / 360.0);
  for (auto& v : s) {
    if (v) *v += turns * 360.0;
  }
}

}  // namespace

Result<BlendPlotInfo> PlotBlend(const Clip& a, const Clip& b, const BlendOptions& blend,
                                const BlendPlotOptions& o, const std::string& path) {
  if (o.width < 400 || o.height < 300) {
    return InvalidArgument("blend plot: size must be at least 400 x 300 pixels");
  }
  BlendPlotInfo info;
  auto r = Blend(a, b, blend);
  if (!r.ok()) return r.status();
  info.result = std::move(r).value();
  const BlendResult& res = info.result;
  const Skeleton& sk = a.skeleton;

  // Which joint and channel.
  int joint = -1;
  if (!o.joint.empty()) {
    joint = sk.FindJoint(o.joint);
    if (joint < 0) {
      std::string names;
      for (std::size_t j = 0; j < sk.joints.size() && j < 12; ++j) {
        names += (j ? ", " : "") + sk.joints[j].name;
      }
      return InvalidArgument("--joint: no joint named '" + o.joint + "' in A (joints: " + names +
                             (sk.joints.size() > 12 ? ", ..." : "") + ")");
    }
  }
  auto pick_channel = [&](int j) -> int {  // column, or -1
    const Joint& jt = sk.joints[j];
    if (jt.channels.empty()) return -1;
    if (!o.channel.empty()) {
      for (std::size_t c = 0; c < jt.channels.size(); ++c) {
        if (o.channel == ChannelName(jt.channels[c])) return jt.first_channel + static_cast<int>(c);
      }
      return -1;
    }
    for (std::size_t c = 0; c < jt.channels.size(); ++c) {
      if (IsRotation(jt.channels[c])) return jt.first_channel + static_cast<int>(c);
    }
    return jt.first_channel;
  };
  int column = -1;
  if (joint >= 0) {
    column = pick_channel(joint);
    if (column < 0) {
      std::string have;
      for (ChannelType c : sk.joints[joint].channels)
        have += std::string(have.empty() ? "" : ", ") + ChannelName(c);
      return InvalidArgument("--channel: joint '" + o.joint + "' has no channel '" + o.channel +
                             "' (it has: " + (have.empty() ? "none" : have) + ")");
    }
  } else {
    // Default: the joint whose pose jumps most at a plain cut (where the blend matters),
    // measured as a rotation (the angle between A's local rotation at cut_a and B's at cut_b),
    // so Euler artefacts near gimbal lock do not choose it; with --channel, the channel's own
    // jump. Then, of its rotation channels, the one that jumps most, unless the middle angle
    // is near +-90 degrees in A or B (gimbal lock: the outer two angles swing without the
    // rotation doing so): then the middle one.
    double best = -1;
    for (std::size_t j = 0; j < sk.joints.size(); ++j) {
      const int col = pick_channel(static_cast<int>(j));
      if (col < 0) continue;
      const Joint& jt = sk.joints[j];
      double jump = 0;
      if (!o.channel.empty() || !IsRotation(jt.channels[col - jt.first_channel])) {
        const double d = b.motion.at(blend.cut_b, col) - a.motion.at(blend.cut_a, col);
        jump = std::abs(IsRotation(jt.channels[col - jt.first_channel]) ? WrapDegrees(d) : d);
      } else {
        const Quat qa = JointRotation(sk, static_cast<int>(j), a.motion.frame(blend.cut_a));
        const Quat qb = JointRotation(sk, static_cast<int>(j), b.motion.frame(blend.cut_b));
        const Vec3 w = RotationVectorDegrees(Multiply(qb, Conjugate(qa)));
        jump = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      }
      if (jump > best) {
        best = jump;
        joint = static_cast<int>(j);
        column = col;
      }
    }
    if (joint >= 0 && o.channel.empty()) {
      const Joint& jt = sk.joints[joint];
      std::vector<int> rot;  // columns of the rotation channels, in order
      for (std::size_t c = 0; c < jt.channels.size(); ++c) {
        if (IsRotation(jt.channels[c])) rot.push_back(jt.first_channel + static_cast<int>(c));
      }
      if (rot.size() == 3) {
        auto near_lock = [&](const Motion& m, int frame) {
          return std::abs(std::abs(WrapDegrees(m.at(frame, rot[1]))) - 90.0) < 20.0;
        };
        if (near_lock(a.motion, blend.cut_a) || near_lock(b.motion, blend.cut_b)) {
          column = rot[1];
        } else {
          double biggest = -1;
          for (int col : rot) {
            const double d = std::abs(
                WrapDegrees(b.motion.at(blend.cut_b, col) - a.motion.at(blend.cut_a, col)));
            if (d > biggest) {
              biggest = d;
              column = col;
            }
          }
        }
      }
    }
    if (joint < 0) {
      return InvalidArgument("--channel: no joint of A has a channel '" + o.channel + "'");
    }
  }
  info.joint = sk.joints[joint].name;
  ChannelType type = ChannelType::kXrotation;
  {
    const Joint& jt = sk.joints[joint];
    type = jt.channels[column - jt.first_channel];
  }
  info.channel = ChannelName(type);
  const bool rotation = IsRotation(type);

  const int t0 = res.t0, t1 = res.t1, t2 = res.t2;
  const int margin = o.margin >= 0 ? o.margin : 2 * std::max(blend.before, blend.after);
  info.first_frame = std::max(0, t1 - margin);
  info.last_frame = std::min(res.clip.motion.frames - 1, t2 + margin);
  const int n = info.last_frame - info.first_frame + 1;

  // Root alignment moved B's horizontal root channels by root_offset.
  double b_shift = 0;
  if (res.root_joint == joint && IsPosition(type) && AxisOf(type) != blend.up_axis) {
    b_shift = res.root_offset[AxisOf(type)];
  }
  Series sa(n), sb(n), scut(n), sblend(n);
  for (int i = 0; i < n; ++i) {
    const int f = info.first_frame + i;
    if (f < a.motion.frames) sa[i] = a.motion.at(f, column);
    const int fb = blend.cut_b + f - t0;
    if (fb >= 0 && fb < b.motion.frames) sb[i] = b.motion.at(fb, column) + b_shift;
    scut[i] = f < t0 ? sa[i] : sb[i];
    sblend[i] = res.clip.motion.at(f, column);
  }
  const std::size_t i0 = static_cast<std::size_t>(t0 - info.first_frame);
  if (rotation) {
    for (Series* s : {&sa, &sb, &scut, &sblend}) Unwrap(*s);
    // A at t0 is the reference; the others follow by whole turns.
    std::optional<double> ref = i0 < sa.size() ? sa[i0] : std::nullopt;
    if (ref) {
      Align(sb, i0, *ref);
      Align(scut, i0 > 0 ? i0 - 1 : i0, *ref);
      Align(sblend, i0, *ref);
    }
  }

  double lo = INFINITY, hi = -INFINITY;
  for (const Series* s : {&sa, &sb, &scut, &sblend}) {
    for (const auto& v : *s) {
      if (v) lo = std::min(lo, *v), hi = std::max(hi, *v);
    }
  }
  if (!(hi > lo)) lo -= 1, hi += 1;
  const double pad = (hi - lo) * 0.08;

  Canvas canvas(o.width, o.height);
  cairo_t* cr = canvas.cr();
  Frame f{90,
          60,
          o.width - 300.0,
          o.height - 60.0 - 60,
          static_cast<double>(info.first_frame),
          static_cast<double>(std::max(info.last_frame, info.first_frame + 1)),
          lo - pad,
          hi + pad};

  // The blend window, shaded, with t1 / t0 / t2 marked.
  canvas.SetColor({1.0, 0.93, 0.75});
  cairo_rectangle(cr, f.X(t1), f.top, f.X(t2) - f.X(t1), f.height);
  cairo_fill(cr);
  const std::string unit = rotation ? "degrees" : "file length units";
  DrawAxes(canvas, f,
           "output frame (" + std::to_string(res.clip.motion.frame_time).substr(0, 7) +
               " s per frame; t0 = cut_a = " + std::to_string(t0) + ")",
           info.joint + " " + info.channel + ", " + unit);
  const double dash[] = {4, 3};
  for (const auto& [frame, label] : {std::pair{t1, "t1"}, {t0, "t0"}, {t2, "t2"}}) {
    const double x = std::round(f.X(frame)) + 0.5;
    canvas.SetColor({0.5, 0.4, 0.2});
    cairo_set_line_width(cr, 1);
    cairo_set_dash(cr, dash, 2, 0);
    cairo_move_to(cr, x, f.top);
    cairo_line_to(cr, x, f.top + f.height);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    canvas.Text(label, x, f.top - 3, 11, 0.5, 1);
  }

  auto draw = [&](const Series& s, const Rgb& color, double width, bool dashed) {
    canvas.SetColor(color);
    cairo_set_line_width(cr, width);
    const double d[] = {7, 4};
    if (dashed) cairo_set_dash(cr, d, 2, 0);
    bool pen = false;
    for (int i = 0; i < n; ++i) {
      if (!s[i]) {
        pen = false;
        continue;
      }
      const double x = f.X(info.first_frame + i), y = f.Y(*s[i]);
      if (pen) {
        cairo_line_to(cr, x, y);
      } else {
        cairo_move_to(cr, x, y);
        pen = true;
      }
    }
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
  };
  // The sources last, thin and dashed: the cut and the blend coincide with them outside the
  // window and would hide them.
  draw(scut, kColorCut, 2.5, false);
  draw(sblend, kColorBlend, 3, false);
  draw(sa, kColorA, 1.5, true);
  draw(sb, kColorB, 1.5, true);

  canvas.SetColor({0.1, 0.1, 0.1});
  canvas.Text(o.title.empty() ? "blend" : o.title, f.left, 12, 15, 0, 0, true);
  char sub[256];
  std::snprintf(sub, sizeof sub,
                "cut_a %d, cut_b %d, before %d, after %d, root %s; peak angular acceleration "
                "(deg/s^2): blend %.0f, plain cut %.0f",
                blend.cut_a, blend.cut_b, blend.before, blend.after,
                blend.align_root ? "aligned" : "not aligned", res.quality.blend_peak,
                res.quality.cut_peak);
  canvas.Text(sub, f.left, 34, 12);

  const double lx = f.left + f.width + 20;
  double ly = f.top + 4;
  struct Entry {
    const char* label;
    Rgb color;
    double width;
    bool dashed;
  };
  for (const Entry& e :
       {Entry{"A", kColorA, 1.5, true}, Entry{"B (from cut_b at t0)", kColorB, 1.5, true},
        Entry{"plain cut", kColorCut, 2.5, false}, Entry{"blend", kColorBlend, 3, false}}) {
    canvas.SetColor(e.color);
    cairo_set_line_width(cr, e.width);
    const double d[] = {7, 4};
    if (e.dashed) cairo_set_dash(cr, d, 2, 0);
    cairo_move_to(cr, lx, ly + 7);
    cairo_line_to(cr, lx + 30, ly + 7);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    canvas.SetColor({0.1, 0.1, 0.1});
    canvas.Text(e.label, lx + 38, ly + 7, 12, 0, 0.5);
    ly += 22;
  }
  canvas.SetColor({1.0, 0.93, 0.75});
  cairo_rectangle(cr, lx, ly, 30, 14);
  cairo_fill(cr);
  canvas.SetColor({0.1, 0.1, 0.1});
  canvas.Text("blend window t1..t2", lx + 38, ly + 7, 12, 0, 0.5);
  if (rotation) canvas.Text("(angles unwrapped for display)", lx, ly + 30, 11);
  if (b_shift != 0) canvas.Text("(B moved by the root alignment)", lx, ly + 46, 11);

  if (Status st = canvas.WritePng(path); !st.ok()) return st;
  return info;
}

}  // namespace motiondb::cli
