// The energy plot (the paper's Fig. 2): a clip's joint energies sorted from highest to lowest,
// one bar per joint coloured by its cluster (kPalette[c], c = 0 the major group), the major
// group marked, each joint's edit limits [lower, upper] (grouping.h EditLimit) drawn as a
// whisker, and the cluster boundaries as dashed lines.
#pragma once

#include <string>

#include "client/plot/plot_canvas.h"
#include "engine/signature.h"

namespace motiondb::cli {

struct EnergyPlotOptions {
  int width = 1200;
  int height = 700;
  std::string title;  // e.g. the file or clip name
};

// Draws into a new canvas and writes the PNG to `path`. kInvalidArgument for a signature with
// no joints or a size below 400 x 300 pixels.
Status PlotEnergy(const Signature& s, const EnergyPlotOptions& options, const std::string& path);

}  // namespace motiondb::cli
