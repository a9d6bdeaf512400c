#include "client/plot/plot_energy.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace motiondb::cli {
namespace {

std::string Fixed(double v, int digits = 3) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

}  // namespace

Status PlotEnergy(const Signature& s, const EnergyPlotOptions& o, const std::string& path) {
  const int n = static_cast<int>(s.joints.size());
  if (n == 0) return InvalidArgument("energy plot: the clip has no joints");
  if (o.width < 400 || o.height < 300) {
    return InvalidArgument("energy plot: size must be at least 400 x 300 pixels");
  }
  const JointGrouping& g = s.grouping;
  const int k = static_cast<int>(g.clusters.size());

  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return s.joints[a].energy > s.joints[b].energy; });

  double top = 0;
  for (const JointEnergy& e : s.joints) top = std::max(top, e.energy);
  if (!(top > 0)) top = 1;
  top *= 1.15;

  Canvas canvas(o.width, o.height);
  cairo_t* cr = canvas.cr();
  // Room below the bars for the rotated joint names, sized to the longest one (capped).
  std::size_t longest = 0;
  for (const auto& name : s.joint_names) longest = std::max(longest, name.size());
  const double slot_guess = (o.width - 350.0) / n;
  const double label_size = std::clamp(slot_guess * 0.8, 6.0, 11.0);
  const double label_room =
      std::min(200.0, 12 + 0.55 * label_size * std::min<std::size_t>(longest, 32));
  Frame f{80, 56, o.width - 350.0, o.height - 56.0 - label_room - 30, -0.5, n - 0.5, 0, top};

  const std::string unit = s.normalization == EnergyNormalization::kPerSecond
                               ? "joint energy E(j), 1/s"
                               : "joint energy E(j) (no unit)";
  DrawAxes(canvas, f, "", unit, /*x_ticks=*/false);
  canvas.SetColor({0.1, 0.1, 0.1});
  canvas.Text(o.title.empty() ? "joint energies" : o.title, f.left, 12, 15, 0, 0, true);
  canvas.Text(std::string("energy ") + EnergyModeName(s.mode) + ", " +
                  NormalizationName(s.normalization) + ", K = " + std::to_string(k) +
                  (s.requested_clusters == 0 ? " (auto)" : "") + ", " + std::to_string(n) +
                  " joints, " + std::to_string(s.frames) + " frames",
              f.left, 32, 12);
  canvas.Text("joints, sorted by energy", f.left + f.width / 2, o.height - 22, 13, 0.5, 0);

  const double slot = f.width / n;
  const double bar = std::max(1.0, std::floor(slot * 0.7));

  // The major group: a shaded band behind its bars and a bracket above them.
  int major_count = 0;
  for (int j = 0; j < n; ++j) major_count += g.is_major(j) ? 1 : 0;
  if (major_count > 0) {
    const double x0 = f.X(-0.5), x1 = f.X(major_count - 0.5);
    canvas.SetColor(kPalette[0], 0.08);
    cairo_rectangle(cr, x0 + 1, f.top + 1, x1 - x0 - 1, f.height - 1);
    cairo_fill(cr);
    canvas.SetColor({0.2, 0.2, 0.2});
    cairo_set_line_width(cr, 1.5);
    const double yb = f.top + 8;
    cairo_move_to(cr, x0 + 3, yb + 6);
    cairo_line_to(cr, x0 + 3, yb);
    cairo_line_to(cr, x1 - 3, yb);
    cairo_line_to(cr, x1 - 3, yb + 6);
    cairo_stroke(cr);
    // The label centred over the group, but kept inside the plot: over one or two bars at the
    // left edge it would otherwise run across the y axis and its tick labels.
    const std::string label = "major group (" + std::to_string(major_count) + ")";
    cairo_text_extents_t ext;
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr, 12);
    cairo_text_extents(cr, label.c_str(), &ext);
    const double half = ext.x_advance / 2 + 6;
    const double cx = std::clamp((x0 + x1) / 2, f.left + half, f.left + f.width - half);
    canvas.Text(label, cx, yb + 10, 12, 0.5, 0, true);
  }

  // Cluster boundaries: where a joint's energy would leave its cluster (the edit limits).
  std::vector<double> bounds;
  for (int c = 0; c + 1 < k; ++c)
    bounds.push_back((g.clusters[c].energy + g.clusters[c + 1].energy) / 2);
  const double dash[] = {6, 4};
  for (double b : bounds) {
    const double y = std::round(f.Y(b)) + 0.5;
    canvas.SetColor({0.35, 0.35, 0.35});
    cairo_set_line_width(cr, 1);
    cairo_set_dash(cr, dash, 2, 0);
    cairo_move_to(cr, f.left, y);
    cairo_line_to(cr, f.left + f.width, y);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    canvas.Text("boundary " + Fixed(b), f.left + f.width - 4, y - 2, 10, 1, 1);
  }

  // Bars: exact palette fills, pixel-aligned so their insides are the pure colour.
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
  for (int i = 0; i < n; ++i) {
    const int j = order[i];
    const int c = g.cluster_of_joint[j];
    const double x = std::round(f.X(i) - bar / 2);
    const double y = std::round(f.Y(s.joints[j].energy));
    const double base = std::round(f.Y(0));
    canvas.SetColor(kPalette[c % kPalette.size()]);
    cairo_rectangle(cr, x, y, bar, std::max(0.0, base - y));
    cairo_fill(cr);
  }
  // A strip under the axis in each joint's cluster colour: a joint with (near) zero energy has
  // no visible bar, but its cluster still shows.
  for (int i = 0; i < n; ++i) {
    const int j = order[i];
    canvas.SetColor(kPalette[g.cluster_of_joint[j] % kPalette.size()]);
    cairo_rectangle(cr, std::round(f.X(i) - bar / 2), std::round(f.top + f.height) + 2, bar, 8);
    cairo_fill(cr);
  }
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);

  // Edit limits: a whisker from lower to upper at each bar (an arrow when upper is unbounded).
  cairo_set_line_width(cr, 1.2);
  for (int i = 0; i < n; ++i) {
    const int j = order[i];
    const EditLimit& l = g.limits[j];
    const double x = std::round(f.X(i)) + 0.5;
    const double y_lo = f.Y(std::max(0.0, l.lower));
    const bool open = !std::isfinite(l.upper) || l.upper > top;
    const double y_hi = open ? f.top + 26 : f.Y(l.upper);
    const double cap = std::max(2.0, std::min(6.0, bar / 2));
    canvas.SetColor({0.1, 0.1, 0.1});
    cairo_move_to(cr, x, y_lo);
    cairo_line_to(cr, x, y_hi);
    cairo_stroke(cr);
    cairo_move_to(cr, x - cap, y_lo);
    cairo_line_to(cr, x + cap, y_lo);
    cairo_stroke(cr);
    if (open) {
      cairo_move_to(cr, x - cap, y_hi + cap);
      cairo_line_to(cr, x, y_hi);
      cairo_line_to(cr, x + cap, y_hi + cap);
      cairo_stroke(cr);
    } else {
      cairo_move_to(cr, x - cap, y_hi);
      cairo_line_to(cr, x + cap, y_hi);
      cairo_stroke(cr);
    }
  }

  // Joint names under the bars, rotated.
  canvas.SetColor({0.15, 0.15, 0.15});
  for (int i = 0; i < n; ++i) {
    std::string name = s.joint_names[order[i]];
    if (name.size() > 32) name = name.substr(0, 31) + "~";
    canvas.Text(name, f.X(i) + label_size * 0.35, f.top + f.height + 14, label_size, 1, 0, false,
                -M_PI / 3);
  }

  // Legend: one swatch per cluster with its size and mean energy EC, and the whisker's meaning.
  const double lx = f.left + f.width + 20;
  double ly = f.top + 4;
  canvas.SetColor({0.1, 0.1, 0.1});
  canvas.Text("clusters (exact 1-D k-means)", lx, ly, 12, 0, 0, true);
  ly += 22;
  for (int c = 0; c < k; ++c) {
    canvas.SetColor(kPalette[c % kPalette.size()]);
    cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
    cairo_rectangle(cr, std::round(lx), std::round(ly), 14, 14);
    cairo_fill(cr);
    cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);
    canvas.SetColor({0.1, 0.1, 0.1});
    canvas.Text(std::string(c == 0 ? "major" : "minor") + " " + std::to_string(c) + ": " +
                    std::to_string(g.clusters[c].joints.size()) + " joints, EC " +
                    Fixed(g.clusters[c].energy) + ", sd " + Fixed(g.clusters[c].stddev, 2),
                lx + 20, ly + 7, 11, 0, 0.5);
    ly += 20;
  }
  ly += 10;
  canvas.Text("whisker: edit limit, the energy", lx, ly, 11);
  canvas.Text("range a joint may take and stay", lx, ly + 14, 11);
  canvas.Text("in its cluster (arrow: unbounded)", lx, ly + 28, 11);
  canvas.Text("dashed: cluster boundaries", lx, ly + 48, 11);
  canvas.Text("(midpoints between cluster means)", lx, ly + 62, 11);
  canvas.Text("E(j) = w(j) x sum over axes of the", lx, ly + 82, 11);
  canvas.Text(s.normalization == EnergyNormalization::kPerSecond
                  ? "motion / range of motion, per second"
                  : "motion / range of motion (whole clip)",
              lx, ly + 96, 11);
  return canvas.WritePng(path);
}

}  // namespace motiondb::cli
