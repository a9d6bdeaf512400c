// The skeleton plot: one frame's pose from forward kinematics (engine/kinematics.h), drawn as
// two orthographic views side by side in the character's own frame: front (horizontal = the
// moving root's lateral axis, i.e. its rest X turned by the pose, looking at the character's
// front) and side (horizontal = its facing), the up axis vertical. A root that never moves
// while the body does (Bandai's joint_Root at the origin) is not drawn. Bones are lines from each
// joint to its parent and to its End Sites, joints are dots (the roots in kPalette[0], the others
// in kPalette[1]), names optional. Both views share one scale (the pose's bounding box fitted to a
// panel), so lengths compare between them; a ground line marks the lowest point.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "client/plot/plot_canvas.h"
#include "engine/clip.h"

namespace motiondb::cli {

struct SkeletonPlotOptions {
  int width = 1000;
  int height = 600;
  std::string title;
  int frame = 0;
  int up_axis = 1;  // 1 = Y up (BVH's usual), 2 = Z up
  bool labels = false;
};

// Where each joint landed, in pixels, for --json and tests.
struct SkeletonPlotInfo {
  std::vector<std::array<double, 2>> front;  // per joint
  std::vector<std::array<double, 2>> side;
  double scale = 0;  // pixels per file length unit
};

// kInvalidArgument for a frame outside [0, frames - 1] (naming the range), a clip without
// joints, an up axis other than 1 or 2, or a size below 400 x 300.
Result<SkeletonPlotInfo> PlotSkeleton(const Clip& clip, const SkeletonPlotOptions& options,
                                      const std::string& path);

}  // namespace motiondb::cli
