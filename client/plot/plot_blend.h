// The blend plot (the paper's Fig. 4/7): one channel of one joint around the splice, in the
// output's timeline (frame t0 = cut_a): A, B (shifted so that B's cut_b plays at t0, and moved
// by the root alignment offset when the channel is one it moves), a plain cut (A up to
// cut_a - 1, then B) and the blend, with the window [t1, t2] shaded.
// Rotation curves are unwrapped for display (each continuous, B, cut and blend shifted by whole
// turns to within 180 degrees of A at t0), as the blend itself unwraps them (docs/method.md §5).
#pragma once

#include <string>

#include "client/plot/plot_canvas.h"
#include "engine/blend.h"
#include "engine/clip.h"

namespace motiondb::cli {

struct BlendPlotOptions {
  int width = 1200;
  int height = 600;
  std::string title;
  std::string joint;    // empty: the joint whose chosen channel changes most across the window
  std::string channel;  // "Xrotation" ...; empty: the joint's first rotation channel (else first)
  int margin = -1;      // frames shown on each side of the window; -1: 2 x max(before, after)
};

// What the plot showed, for --json and tests.
struct BlendPlotInfo {
  std::string joint;
  std::string channel;
  int first_frame = 0, last_frame = 0;  // output frames on the x axis
  BlendResult result;                   // the blend that was drawn
};

// Blends A and B with `blend` (engine/blend.h) and plots. Errors: the blend's own, or
// kInvalidArgument naming an unknown joint or channel (and listing what exists).
Result<BlendPlotInfo> PlotBlend(const Clip& a, const Clip& b, const BlendOptions& blend,
                                const BlendPlotOptions& options, const std::string& path);

}  // namespace motiondb::cli
