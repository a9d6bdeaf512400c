// What the three plots share (plot_energy, plot_blend, plot_skeleton): an RAII cairo image
// surface written as PNG, a fixed palette, text, and a linear 2-D axis with ticks and labels.
// Drawing is cairo's (Debian libcairo2-dev); nothing here rasterises by hand.
#pragma once

#include <cairo.h>

#include <array>
#include <string>
#include <vector>

#include "engine/status.h"

namespace motiondb::cli {

struct Rgb {
  double r, g, b;
};

// Cluster / series colours, each an exact 8-bit colour so tests can count them in the PNG
// (fills are not antialiased inside). Index 0 = the major group.
inline constexpr std::array<Rgb, 6> kPalette = {{
    {0xd6 / 255.0, 0x27 / 255.0, 0x28 / 255.0},  // red
    {0x1f / 255.0, 0x77 / 255.0, 0xb4 / 255.0},  // blue
    {0x2c / 255.0, 0xa0 / 255.0, 0x2c / 255.0},  // green
    {0xff / 255.0, 0x7f / 255.0, 0x0e / 255.0},  // orange
    {0x94 / 255.0, 0x67 / 255.0, 0xbd / 255.0},  // purple
    {0x8c / 255.0, 0x56 / 255.0, 0x4b / 255.0},  // brown
}};

// An ARGB32 image with a white background. Move-only; frees the cairo handles.
class Canvas {
 public:
  Canvas(int width, int height);
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  cairo_t* cr() const { return cr_; }
  int width() const { return width_; }
  int height() const { return height_; }
  // Writes the PNG; an error names the path and cairo's reason.
  Status WritePng(const std::string& path) const;

  void SetColor(const Rgb& c, double alpha = 1.0) const;
  // Text with its anchor at (x, y): ax, ay in {0 left/top, 0.5 centre, 1 right/bottom}.
  void Text(const std::string& s, double x, double y, double size, double ax = 0, double ay = 0,
            bool bold = false, double angle_rad = 0) const;

 private:
  cairo_surface_t* surface_ = nullptr;
  cairo_t* cr_ = nullptr;
  int width_, height_;
};

// "Nice" tick values covering [lo, hi] (1, 2, 5 x 10^n steps), about `count` of them.
std::vector<double> NiceTicks(double lo, double hi, int count = 6);
std::string TickLabel(double v, double step);

// A rectangle of the canvas mapped to data ranges [x0, x1] x [y0, y1] (y up).
struct Frame {
  double left, top, width, height;  // pixels
  double x0, x1, y0, y1;            // data

  double X(double x) const { return left + (x - x0) / (x1 - x0) * width; }
  double Y(double y) const { return top + height - (y - y0) / (y1 - y0) * height; }
};

// Draws the frame's box, grid lines, ticks with labels and the two axis titles.
// x_ticks false: no x tick labels (the caller labels the categories itself).
void DrawAxes(const Canvas& canvas, const Frame& f, const std::string& x_title,
              const std::string& y_title, bool x_ticks = true);

}  // namespace motiondb::cli
