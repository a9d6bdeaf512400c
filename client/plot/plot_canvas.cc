#include "client/plot/plot_canvas.h"

#include <cmath>
#include <cstdio>

namespace motiondb::cli {

Canvas::Canvas(int width, int height) : width_(width), height_(height) {
  surface_ = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height);
  cr_ = cairo_create(surface_);
  cairo_set_source_rgb(cr_, 1, 1, 1);
  cairo_paint(cr_);
}

Canvas::~Canvas() {
  if (cr_) cairo_destroy(cr_);
  if (surface_) cairo_surface_destroy(surface_);
}

Status Canvas::WritePng(const std::string& path) const {
  cairo_surface_flush(surface_);
  const cairo_status_t st = cairo_surface_write_to_png(surface_, path.c_str());
  if (st != CAIRO_STATUS_SUCCESS) {
    return Unavailable("cannot write " + path + ": " + cairo_status_to_string(st));
  }
  return Status();
}

void Canvas::SetColor(const Rgb& c, double alpha) const {
  cairo_set_source_rgba(cr_, c.r, c.g, c.b, alpha);
}

void Canvas::Text(const std::string& s, double x, double y, double size, double ax, double ay,
                  bool bold, double angle_rad) const {
  cairo_save(cr_);
  cairo_select_font_face(cr_, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr_, size);
  cairo_text_extents_t ext;
  cairo_text_extents(cr_, s.c_str(), &ext);
  cairo_font_extents_t fext;
  cairo_font_extents(cr_, &fext);
  cairo_translate(cr_, x, y);
  cairo_rotate(cr_, angle_rad);
  // Anchor on the advance width and the font's ascent, so labels line up whatever their glyphs.
  cairo_move_to(cr_, -ax * ext.x_advance, -ay * (fext.ascent + fext.descent) + fext.ascent);
  cairo_show_text(cr_, s.c_str());
  cairo_restore(cr_);
}

std::vector<double> NiceTicks(double lo, double hi, int count) {
  std::vector<double> out;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return {lo};
  const double raw = (hi - lo) / std::max(1, count);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) {
    out.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  }
  return out;
}

std::string TickLabel(double v, double step) {
  char buf[32];
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  if (std::abs(v) >= 1e6 || (v != 0 && std::abs(v) < 1e-4)) {
    std::snprintf(buf, sizeof buf, "%.2g", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  }
  return buf;
}

void DrawAxes(const Canvas& canvas, const Frame& f, const std::string& x_title,
              const std::string& y_title, bool x_ticks) {
  cairo_t* cr = canvas.cr();
  const Rgb grid{0.88, 0.88, 0.88}, ink{0.15, 0.15, 0.15};
  cairo_set_line_width(cr, 1);
  const auto yt = NiceTicks(f.y0, f.y1);
  const double ystep = yt.size() > 1 ? yt[1] - yt[0] : 1;
  for (double v : yt) {
    const double y = std::round(f.Y(v)) + 0.5;
    canvas.SetColor(grid);
    cairo_move_to(cr, f.left, y);
    cairo_line_to(cr, f.left + f.width, y);
    cairo_stroke(cr);
    canvas.SetColor(ink);
    canvas.Text(TickLabel(v, ystep), f.left - 6, y, 11, 1, 0.5);
  }
  if (x_ticks) {
    const auto xt = NiceTicks(f.x0, f.x1, 8);
    const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1;
    for (double v : xt) {
      const double x = std::round(f.X(v)) + 0.5;
      canvas.SetColor(grid);
      cairo_move_to(cr, x, f.top);
      cairo_line_to(cr, x, f.top + f.height);
      cairo_stroke(cr);
      canvas.SetColor(ink);
      canvas.Text(TickLabel(v, xstep), x, f.top + f.height + 5, 11, 0.5, 0);
    }
  }
  canvas.SetColor(ink);
  cairo_rectangle(cr, std::round(f.left) + 0.5, std::round(f.top) + 0.5, std::round(f.width),
                  std::round(f.height));
  cairo_stroke(cr);
  canvas.Text(x_title, f.left + f.width / 2, f.top + f.height + (x_ticks ? 24 : 4), 13, 0.5, 0);
  canvas.Text(y_title, f.left - 58, f.top + f.height / 2, 13, 0.5, 0.5, false, -M_PI / 2);
}

}  // namespace motiondb::cli
