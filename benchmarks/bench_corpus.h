// Finding and loading the shared corpus for benchmarks ($MOTIONDB_CORPUS or ../shared/corpus),
// and the synthetic long clips the blend and kinematics benchmarks run on.
#pragma once

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "engine/bvh_reader.h"
#include "engine/clip.h"

namespace motiondb::bench {

inline std::filesystem::path CorpusDir() {
  const char* env = std::getenv("MOTIONDB_CORPUS");
  std::filesystem::path dir = (env && *env) ? env : MOTIONDB_DEFAULT_CORPUS_DIR;
  std::error_code ec;
  return std::filesystem::is_directory(dir, ec) ? dir : std::filesystem::path();
}

inline std::vector<std::filesystem::path> CorpusFiles(const std::string& subdir) {
  std::vector<std::filesystem::path> out;
  const auto root = CorpusDir();
  if (root.empty()) return out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root / subdir)) {
    if (e.is_regular_file() && e.path().extension() == ".bvh") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

inline std::string ReadAll(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A corpus clip by its path under the corpus root; exits with a message when it is missing
// (a benchmark without its input has nothing to measure).
inline Clip LoadCorpusClip(const std::string& relative) {
  const auto root = CorpusDir();
  if (root.empty()) {
    std::fprintf(stderr, "corpus not found (set MOTIONDB_CORPUS); nothing to measure\n");
    std::exit(1);
  }
  auto clip = ReadBvhFile(root / relative);
  if (!clip.ok()) {
    std::fprintf(stderr, "%s: %s\n", relative.c_str(), clip.status().ToString().c_str());
    std::exit(1);
  }
  return std::move(clip).value();
}

// The ~60-joint corpus clip the long-clip benchmarks are made from: 65 joints (Mixamo rig,
// 6 root channels + 3 per joint = 198 channels), 250 frames.
inline constexpr const char* kSixtyJointClip = "variety/games105_mixamo_65joint_xyz.bvh";

// `frames` frames of `src` played forwards and backwards (0..n-1, n-2..1, 0..), starting at
// frame `phase`: a long clip with the source's skeleton and no jumps between repetitions.
inline Clip LongClip(const Clip& src, int frames, int phase = 0) {
  Clip out;
  out.skeleton = src.skeleton;
  out.motion.frames = frames;
  out.motion.channels = src.motion.channels;
  out.motion.frame_time = src.motion.frame_time;
  out.motion.values.resize(static_cast<std::size_t>(frames) * src.motion.channels);
  const int n = src.motion.frames;
  const int period = n > 1 ? 2 * (n - 1) : 1;
  for (int f = 0; f < frames; ++f) {
    int k = (f + phase) % period;
    if (k >= n) k = period - k;
    std::copy_n(src.motion.frame(k).data(), src.motion.channels, out.motion.frame(f).data());
  }
  return out;
}

}  // namespace motiondb::bench
