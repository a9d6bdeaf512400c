// fk_dump: the engine's forward kinematics of a BVH file as JSON, for the checks that import
// the same file into other tools (Blender, three.js) and compare world joint positions.
//
//   fk_dump FILE.bvh [FRAME ...]
//
// Prints {"joints": [names, file order], "parents": [index or -1], "position_axes": [[x, y, z]
// per joint: true where the joint has that position channel], "end_sites": [joint index per
// End Site], "frames": N, "frame_time": seconds, "samples": [{"frame": F, "joints": [[x,y,z]
// per joint], "end_sites": [[x,y,z] per End Site]}]}; positions in the file's units, Y-up, as
// engine/kinematics.h computes them. Without FRAME arguments it samples frames 0, N/3, 2N/3
// and N-1. Exit 2 with "error: FILE:LINE:COL: message" on a file the reader rejects, or on a
// frame outside 0..N-1.
#include <charconv>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/bvh_reader.h"
#include "engine/kinematics.h"

namespace {

nlohmann::json Positions(const std::vector<motiondb::Vec3>& points) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& p : points) out.push_back({p[0], p[1], p[2]});
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: fk_dump FILE.bvh [FRAME ...]\n");
    return 2;
  }
  const std::string path = argv[1];
  auto clip = motiondb::ReadBvhFile(path);
  if (!clip.ok()) {
    std::fprintf(stderr, "error: %s:%s\n", path.c_str(), clip.status().ToString().c_str());
    return 2;
  }
  const int frames = clip->motion.frames;
  std::vector<int> sampled;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    int f = -1;
    auto [end, ec] = std::from_chars(arg.data(), arg.data() + arg.size(), f);
    if (ec != std::errc() || end != arg.data() + arg.size() || f < 0 || f >= frames) {
      std::fprintf(stderr, "error: frame '%s' is not in 0..%d\n", arg.c_str(), frames - 1);
      return 2;
    }
    sampled.push_back(f);
  }
  if (sampled.empty()) sampled = {0, frames / 3, 2 * frames / 3, frames - 1};

  nlohmann::json out;
  out["joints"] = nlohmann::json::array();
  out["parents"] = nlohmann::json::array();
  out["end_sites"] = nlohmann::json::array();
  out["position_axes"] = nlohmann::json::array();
  const auto& joints = clip->skeleton.joints;
  for (std::size_t j = 0; j < joints.size(); ++j) {
    out["joints"].push_back(joints[j].name);
    out["parents"].push_back(joints[j].parent);
    bool axes[3] = {false, false, false};
    for (auto c : joints[j].channels) {
      if (motiondb::IsPosition(c)) axes[motiondb::AxisOf(c)] = true;
    }
    out["position_axes"].push_back({axes[0], axes[1], axes[2]});
    for (std::size_t e = 0; e < joints[j].end_sites.size(); ++e) out["end_sites"].push_back(j);
  }
  out["frames"] = frames;
  out["frame_time"] = clip->motion.frame_time;
  out["samples"] = nlohmann::json::array();
  motiondb::WorldPose pose;
  for (int f : sampled) {
    motiondb::ComputeWorldPose(clip->skeleton, clip->motion.frame(f), pose);
    out["samples"].push_back({{"frame", f},
                              {"joints", Positions(pose.joint_positions)},
                              {"end_sites", Positions(pose.end_site_positions)}});
  }
  std::cout << out.dump() << "\n";
  return 0;
}
