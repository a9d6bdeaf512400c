// How motiondb-fill draws synthetic clips from corpus templates (fill_library.cc says how and
// why); header-only so the scale tests draw the same way without the tool.
#pragma once

#include <cmath>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "engine/bvh_reader.h"
#include "engine/bvh_writer.h"
#include "engine/motion_features.h"
#include "engine/signature.h"
#include "storage/byte_io.h"
#include "storage/content_id.h"
#include "storage/motion_codec.h"

namespace motiondb::fill {

struct Template {
  std::string name;
  Clip tiny;  // 2 frames
  Signature signature;
  std::string hierarchy, skeleton_id, canonical;
};

inline std::string EncodeCanonical(const std::vector<std::string>& names) {
  ByteWriter w;
  w.U32(static_cast<std::uint32_t>(names.size()));
  for (const std::string& n : names) w.Str(n);
  return w.Take();
}

inline Signature Perturb(const Template& a, const Template& b, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 0.5);
  std::normal_distribution<double> n01(0, 1);
  const double intensity = std::exp(0.3 * n01(rng));
  Signature s = a.signature;
  s.frames = a.tiny.motion.frames;
  std::vector<double>& f = s.features;
  const std::vector<double>& fb = b.signature.features;
  for (int g = 0; g < kFeatureGroupCount; ++g) {
    const double t = u(rng);
    const int off = GroupOffset(static_cast<FeatureGroup>(g));
    for (int k = off; k < off + kGroupSizes[g]; ++k) f[k] = (1 - t) * f[k] + t * fb[k];
  }
  const int e0 = GroupOffset(FeatureGroup::kEnergy), d0 = GroupOffset(FeatureGroup::kDistribution);
  double sum = 0;
  for (int k = 0; k < kGroupSizes[0]; ++k) {
    f[e0 + k] *= intensity * std::exp(0.25 * n01(rng));
    sum += f[e0 + k];
  }
  for (int k = 0; k < kGroupSizes[1]; ++k) f[d0 + k] = sum > 0 ? std::sqrt(f[e0 + k] / sum) : 0;
  const int t0 = GroupOffset(FeatureGroup::kTravel);
  for (int k = 0; k < kGroupSizes[2]; ++k) f[t0 + k] *= std::exp(0.2 * n01(rng));
  const int p0 = GroupOffset(FeatureGroup::kPose);
  for (int k = 0; k < kGroupSizes[3]; ++k) f[p0 + k] += 0.02 * n01(rng);
  const int q0 = GroupOffset(FeatureGroup::kTimeProfile);
  for (int k = 0; k < kGroupSizes[4]; ++k) f[q0 + k] += std::abs(0.03 * n01(rng));
  for (JointEnergy& j : s.joints) {
    j.energy *= intensity;
    j.per_axis = {j.per_axis[0] * intensity, j.per_axis[1] * intensity, j.per_axis[2] * intensity};
  }
  for (Cluster& c : s.grouping.clusters) {
    c.energy *= intensity;
    c.stddev *= intensity;
  }
  return s;
}

// A template from a corpus file: nullopt when it does not parse, has fewer than 2 frames or
// its signature lacks the current feature layout.
inline std::optional<Template> MakeTemplate(const std::filesystem::path& path) {
  Result<Clip> clip = ReadBvhFile(path);
  if (!clip.ok() || clip->motion.frames < 2) return std::nullopt;
  Result<Signature> sig = Analyze(*clip);
  if (!sig.ok() || static_cast<int>(sig->features.size()) != FlatFeatureSize()) return std::nullopt;
  Template t;
  t.name = path.stem().string();
  t.tiny.skeleton = clip->skeleton;
  t.tiny.motion.frames = 2;
  t.tiny.motion.channels = clip->motion.channels;
  t.tiny.motion.frame_time = clip->motion.frame_time;
  t.tiny.motion.values.assign(clip->motion.values.begin(),
                              clip->motion.values.begin() + 2 * clip->motion.channels);
  t.signature = std::move(*sig);
  t.hierarchy = EncodeHierarchy(t.tiny.skeleton);
  t.skeleton_id = ContentId(t.hierarchy);
  t.canonical = EncodeCanonical(t.signature.mapping.canonical);
  return t;
}

// Clip i of a fill with this seed: A's tiny clip with the root's first channel moved so the
// bytes (and the id) are unique.
inline Clip SyntheticClip(const Template& a, long long i, unsigned long long seed) {
  Clip clip = a.tiny.Copy();
  clip.motion.values[0] += 1e-4 * static_cast<double>(i + 1) + 1e-9 * static_cast<double>(seed);
  return clip;
}

}  // namespace motiondb::fill
