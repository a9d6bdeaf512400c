#include "client/plot/plot_skeleton.h"

#include <algorithm>
#include <cmath>

#include "engine/kinematics.h"

namespace motiondb::cli {

Result<SkeletonPlotInfo> PlotSkeleton(const Clip& clip, const SkeletonPlotOptions& o,
                                      const std::string& path) {
  const Skeleton& sk = clip.skeleton;
  if (sk.joints.empty()) return InvalidArgument("skeleton plot: the clip has no joints");
  if (o.frame < 0 || o.frame >= clip.motion.frames) {
    return InvalidArgument("--frame " + std::to_string(o.frame) +
                           " is outside the clip's frames 0.." +
                           std::to_string(clip.motion.frames - 1));
  }
  if (o.up_axis != 1 && o.up_axis != 2) return InvalidArgument("--up must be y or z");
  if (o.width < 400 || o.height < 300) {
    return InvalidArgument("skeleton plot: size must be at least 400 x 300 pixels");
  }
  const WorldPose pose = ComputeWorldPose(clip, o.frame);

  // View axes, in the character's own frame: front shows (lateral, up), side shows
  // (forward, up). lateral is the moving root's rest X axis as the pose turns it, laid on the
  // floor; forward = lateral x up (Y up: +Z at rest; Z up: -Y). A character walking in any
  // direction is thus drawn from its front and its side, not along fixed world axes.
  const int up = o.up_axis;
  const int moving_root = std::max(0, MovingRootJoint(clip));
  Vec3 lateral = Rotate(pose.joint_rotations[moving_root], Vec3{1, 0, 0});
  lateral[up] = 0;
  double lateral_len =
      std::sqrt(lateral[0] * lateral[0] + lateral[1] * lateral[1] + lateral[2] * lateral[2]);
  if (lateral_len < 0.2) {  // the root's X points (nearly) up: fall back to world X
    lateral = {1, 0, 0};
    lateral_len = 1;
  }
  for (double& v : lateral) v /= lateral_len;
  Vec3 up_dir{0, 0, 0};
  up_dir[up] = 1;
  const Vec3 forward{lateral[1] * up_dir[2] - lateral[2] * up_dir[1],
                     lateral[2] * up_dir[0] - lateral[0] * up_dir[2],
                     lateral[0] * up_dir[1] - lateral[1] * up_dir[0]};
  auto dot = [](const Vec3& p, const Vec3& d) { return p[0] * d[0] + p[1] * d[1] + p[2] * d[2]; };
  auto right = [&](const Vec3& p) { return dot(p, lateral); };
  auto depth = [&](const Vec3& p) { return dot(p, forward); };
  auto height = [&](const Vec3& p) { return p[up]; };
  // A root that never moves while the body does (Bandai's joint_Root, constant at the origin
  // while the clip walks away) is left out of the view: drawn, it would shrink the body to a
  // corner. Listed in the subtitle.
  std::vector<bool> shown(sk.joints.size(), true);
  std::string hidden;
  for (std::size_t j = 0; j < sk.joints.size(); ++j) {
    if (sk.joints[j].parent >= 0 || static_cast<int>(j) == moving_root) continue;
    bool has_children = false;
    for (const Joint& other : sk.joints) has_children = has_children || other.parent == int(j);
    if (!has_children) continue;
    shown[j] = false;
    hidden += (hidden.empty() ? "" : ", ") + sk.joints[j].name;
  }

  // End Site positions in kinematics.h's order: joint order, then file order.
  std::vector<std::pair<int, Vec3>> ends;  // (parent joint, position)
  {
    std::size_t e = 0;
    for (std::size_t j = 0; j < sk.joints.size(); ++j) {
      for (std::size_t k = 0; k < sk.joints[j].end_sites.size(); ++k, ++e) {
        if (e < pose.end_site_positions.size())
          ends.push_back({static_cast<int>(j), pose.end_site_positions[e]});
      }
    }
  }
  double r0 = INFINITY, r1 = -INFINITY, d0 = INFINITY, d1 = -INFINITY, h0 = INFINITY,
         h1 = -INFINITY;
  auto extend = [&](const Vec3& p) {
    r0 = std::min(r0, right(p)), r1 = std::max(r1, right(p));
    d0 = std::min(d0, depth(p)), d1 = std::max(d1, depth(p));
    h0 = std::min(h0, height(p)), h1 = std::max(h1, height(p));
  };
  for (std::size_t j = 0; j < sk.joints.size(); ++j) {
    if (shown[j]) extend(pose.joint_positions[j]);
  }
  for (const auto& [j, p] : ends) extend(p);
  const double span_h = std::max(h1 - h0, 1e-9);
  const double span_r = std::max(r1 - r0, 1e-9);
  const double span_d = std::max(d1 - d0, 1e-9);

  const double top = 60, bottom = 40, gap = 30, side_margin = 40;
  const double panel_w = (o.width - 2 * side_margin - gap) / 2.0;
  const double panel_h = o.height - top - bottom;
  const double scale = 0.9 * std::min({panel_h / span_h, panel_w / span_r, panel_w / span_d});
  const double left_front = side_margin, left_side = side_margin + panel_w + gap;
  const double cy = top + panel_h / 2;
  auto front_px = [&](const Vec3& p) -> std::array<double, 2> {
    return {left_front + panel_w / 2 + (right(p) - (r0 + r1) / 2) * scale,
            cy - (height(p) - (h0 + h1) / 2) * scale};
  };
  auto side_px = [&](const Vec3& p) -> std::array<double, 2> {
    return {left_side + panel_w / 2 + (depth(p) - (d0 + d1) / 2) * scale,
            cy - (height(p) - (h0 + h1) / 2) * scale};
  };

  SkeletonPlotInfo info;
  info.scale = scale;
  for (const Vec3& p : pose.joint_positions) {
    info.front.push_back(front_px(p));
    info.side.push_back(side_px(p));
  }

  Canvas canvas(o.width, o.height);
  cairo_t* cr = canvas.cr();
  canvas.SetColor({0.1, 0.1, 0.1});
  canvas.Text(o.title.empty() ? "pose" : o.title, side_margin, 12, 15, 0, 0, true);
  char sub[200];
  std::snprintf(sub, sizeof sub, "frame %d of %d (t = %.3f s), %zu joints, %s up, orthographic",
                o.frame, clip.motion.frames, o.frame * clip.motion.frame_time, sk.joints.size(),
                up == 1 ? "Y" : "Z");
  canvas.Text(sub + (hidden.empty() ? std::string() : "; static root " + hidden + " not drawn"),
              side_margin, 34, 12);

  const double ground = cy - (h0 - (h0 + h1) / 2) * scale;
  const char* view_names[2] = {"front (facing the character)", "side (the character facing right)"};
  const double panel_left[2] = {left_front, left_side};
  for (int v = 0; v < 2; ++v) {
    canvas.SetColor({0.97, 0.97, 0.97});
    cairo_rectangle(cr, panel_left[v], top, panel_w, panel_h);
    cairo_fill(cr);
    canvas.SetColor({0.6, 0.6, 0.6});
    cairo_set_line_width(cr, 1);
    cairo_move_to(cr, panel_left[v] + 10, std::round(ground) + 0.5);
    cairo_line_to(cr, panel_left[v] + panel_w - 10, std::round(ground) + 0.5);
    cairo_stroke(cr);
    canvas.SetColor({0.2, 0.2, 0.2});
    canvas.Text(view_names[v], panel_left[v] + panel_w / 2, top + panel_h + 8, 12, 0.5, 0);
  }
  // Scale bar: a round length in file units.
  {
    const double target = span_h / 4;
    const double mag = std::pow(10.0, std::floor(std::log10(target)));
    double len = mag;
    for (double m : {1.0, 2.0, 5.0}) {
      if (m * mag <= target) len = m * mag;
    }
    const double x = left_front + 12, y = top + panel_h - 14;
    canvas.SetColor({0.2, 0.2, 0.2});
    cairo_set_line_width(cr, 2);
    cairo_move_to(cr, x, y);
    cairo_line_to(cr, x + len * scale, y);
    cairo_stroke(cr);
    canvas.Text(TickLabel(len, len) + " units", x + len * scale + 6, y, 11, 0, 0.5);
  }

  for (int v = 0; v < 2; ++v) {
    auto px = [&](const Vec3& p) { return v == 0 ? front_px(p) : side_px(p); };
    cairo_set_line_width(cr, 2.5);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    canvas.SetColor({0.25, 0.25, 0.25});
    for (std::size_t j = 0; j < sk.joints.size(); ++j) {
      const int parent = sk.joints[j].parent;
      if (parent < 0 || !shown[parent] || !shown[j]) continue;
      const auto a = px(pose.joint_positions[parent]);
      const auto b = px(pose.joint_positions[j]);
      cairo_move_to(cr, a[0], a[1]);
      cairo_line_to(cr, b[0], b[1]);
      cairo_stroke(cr);
    }
    canvas.SetColor({0.55, 0.55, 0.55});
    cairo_set_line_width(cr, 1.5);
    for (const auto& [j, p] : ends) {
      const auto a = px(pose.joint_positions[j]);
      const auto b = px(p);
      cairo_move_to(cr, a[0], a[1]);
      cairo_line_to(cr, b[0], b[1]);
      cairo_stroke(cr);
    }
    // Roots last, so a child at the root's position does not hide it.
    for (std::size_t idx = 0; idx < 2 * sk.joints.size(); ++idx) {
      const std::size_t j = idx % sk.joints.size();
      if ((sk.joints[j].parent < 0) != (idx >= sk.joints.size()) || !shown[j]) continue;
      const auto c = px(pose.joint_positions[j]);
      canvas.SetColor(sk.joints[j].parent < 0 ? kPalette[0] : kPalette[1]);
      cairo_arc(cr, c[0], c[1], sk.joints[j].parent < 0 ? 5 : 3.5, 0, 2 * M_PI);
      cairo_fill(cr);
    }
    if (o.labels) {
      canvas.SetColor({0.1, 0.1, 0.1});
      for (std::size_t j = 0; j < sk.joints.size(); ++j) {
        if (!shown[j]) continue;
        const auto c = px(pose.joint_positions[j]);
        canvas.Text(sk.joints[j].name, c[0] + 5, c[1] - 2, 8, 0, 1);
      }
    }
  }
  if (Status st = canvas.WritePng(path); !st.ok()) return st;
  return info;
}

}  // namespace motiondb::cli
