#include "client/signature_report.h"

#include "engine/grouping.h"

#include <cstdio>

#include "client/rpc_client.h"

namespace motiondb::cli {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// "unbounded" for +infinity, "-" for undefined, else fixed `digits`.
std::string Figure(double v, int digits) {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return "unbounded";
  return FormatDouble(v, digits);
}

}  // namespace

JointLimits LimitsOf(const SignatureView& s, const SignatureView::Joint& j) {
  JointLimits out;
  const double duration = s.frames > 1 ? (s.frames - 1) * s.frame_time : 0;
  double speed = 0;
  if (j.weight > 0) {
    for (int k = 0; k < 3; ++k) speed += j.energy_xyz[k] * j.range_of_motion[k] / j.weight;
    if (s.normalization == "none") speed = duration > 0 ? speed / duration : 0;
  }
  out.speed = speed;
  if (!(j.energy > 0)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    out.scale_min = out.scale_max = out.speed_min = out.speed_max = nan;
    return out;
  }
  out.scale_min = j.lower / j.energy;
  out.scale_max = std::isinf(j.upper) ? kInf : j.upper / j.energy;
  out.speed_min = out.scale_min * speed;
  out.speed_max = std::isinf(out.scale_max) ? kInf : out.scale_max * speed;
  return out;
}

std::string EnergyModeText(int v) {
  switch (v) {
    case 1:
      return "rotvec";
    case 2:
      return "euler";
    case 3:
      return "paper";
    default:
      return "default";
  }
}

std::string NormalizationText(int v) {
  switch (v) {
    case 1:
      return "per-second";
    case 2:
      return "none";
    default:
      return "default";
  }
}

void PrintSignatureReport(const SignatureView& s) {
  std::printf("%s\n", s.title.c_str());
  std::printf("frames:           %d at %s s per frame (%s s)\n", s.frames,
              FormatDouble(s.frame_time, 6).c_str(),
              FormatDouble(s.frames > 1 ? (s.frames - 1) * s.frame_time : 0, 3).c_str());
  std::printf("character height: %s units (frame 0, along Y)\n",
              FormatDouble(s.character_height, 2).c_str());
  std::printf("joint tree depth: %d (H; joint weight w = H - depth)\n", s.tree_depth);
  std::printf("rig:              %s\n", s.rig.empty() ? "-" : s.rig.c_str());
  std::printf("signature:        v%d, energy %s, normalisation %s, %zu clusters\n\n", s.version,
              s.energy_mode.c_str(), s.normalization.c_str(), s.clusters.size());
  const bool per_second = s.normalization != "none";
  std::vector<std::vector<std::string>> rows;
  for (std::size_t c = 0; c < s.clusters.size(); ++c) {
    for (const std::string& name : s.clusters[c].joints) {
      const SignatureView::Joint* j = nullptr;
      for (const auto& x : s.joints) {
        if (x.name == name) j = &x;
      }
      if (j == nullptr) continue;
      const JointLimits l = LimitsOf(s, *j);
      rows.push_back({j->name, j->canonical.empty() ? "-" : j->canonical, std::to_string(j->depth),
                      std::to_string(j->weight), FormatDouble(j->energy, 4),
                      std::to_string(j->cluster) + (j->cluster == 0 ? " major" : ""),
                      FormatDouble(j->lower, 4) + ".." + Figure(j->upper, 4),
                      Figure(l.scale_min, 2) + ".." + Figure(l.scale_max, 2),
                      FormatDouble(l.speed, 1),
                      Figure(l.speed_min, 1) + ".." + Figure(l.speed_max, 1)});
    }
  }
  std::fputs(
      FormatTable({"JOINT", "CANONICAL", "DEPTH", "W", "ENERGY", "CLUSTER", "ENERGY_RANGE",
                   "MOTION_SCALE", per_second ? "DEG_PER_S" : "DEG_PER_S(mean)", "DEG_PER_S_RANGE"},
                  rows)
          .c_str(),
      stdout);
  std::printf(
      "\nEdit limits: a joint stays in its group while its energy stays in ENERGY_RANGE, i.e. "
      "while its motion is\nscaled by a factor in MOTION_SCALE (energy is proportional to angular "
      "speed) or its mean angular speed\nstays in DEG_PER_S_RANGE.\n");
  if (!s.motion) {
    std::printf("no motion: every joint energy is at most %g, so there is no major group\n",
                kNoMotionEnergy);
  }
  for (std::size_t i = 0; i < s.clusters.size(); ++i) {
    const auto& cl = s.clusters[i];
    std::printf("cluster %zu%s: EC %s, sigma %s, %zu joints\n", i,
                i == 0 && s.motion ? " (major)" : "",
                FormatDouble(cl.energy, 4).c_str(), FormatDouble(cl.stddev, 4).c_str(),
                cl.joints.size());
  }
}

std::vector<std::pair<std::string, double>> LimitsFields(const SignatureView& s,
                                                         const SignatureView::Joint& j) {
  const JointLimits l = LimitsOf(s, j);
  return {{"lower", j.lower},         {"upper", j.upper},         {"speed", l.speed},
          {"scale_min", l.scale_min}, {"scale_max", l.scale_max}, {"speed_min", l.speed_min},
          {"speed_max", l.speed_max}};
}

}  // namespace motiondb::cli
