#include "server/proto_convert.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

namespace motiondb::server {

Result<AnalysisOptions> FromProto(const v1::AnalysisSettings& settings) {
  AnalysisOptions options;
  switch (settings.energy_mode()) {
    case v1::ENERGY_MODE_UNSPECIFIED:
    case v1::ENERGY_MODE_ROTVEC:
      options.energy.mode = EnergyMode::kRotvec;
      break;
    case v1::ENERGY_MODE_EULER:
      options.energy.mode = EnergyMode::kEuler;
      break;
    case v1::ENERGY_MODE_PAPER:
      options.energy.mode = EnergyMode::kPaper;
      break;
    default:
      return InvalidArgument("settings.energy_mode: unknown value " +
                             std::to_string(settings.energy_mode()));
  }
  switch (settings.normalization()) {
    case v1::NORMALIZATION_UNSPECIFIED:
    case v1::NORMALIZATION_PER_SECOND:
      options.energy.normalization = EnergyNormalization::kPerSecond;
      break;
    case v1::NORMALIZATION_NONE:
      options.energy.normalization = EnergyNormalization::kNone;
      break;
    default:
      return InvalidArgument("settings.normalization: unknown value " +
                             std::to_string(settings.normalization()));
  }
  if (settings.clusters() < 0 || settings.clusters() > 64) {
    return InvalidArgument("settings.clusters: must be 0 (automatic) to 64, got " +
                           std::to_string(settings.clusters()));
  }
  options.grouping.clusters = settings.clusters();
  return options;
}

Result<SimilarityRule> FromProto(v1::SimilarityRule rule) {
  switch (rule) {
    case v1::SIMILARITY_RULE_UNSPECIFIED:
    case v1::SIMILARITY_RULE_JOINTS:
      return SimilarityRule::kJoints;
    case v1::SIMILARITY_RULE_CARDINALITY:
      return SimilarityRule::kCardinality;
    default:
      return InvalidArgument("rule: unknown value " + std::to_string(rule));
  }
}

v1::AnalysisSettings ToProtoSettings(const Signature& signature) {
  v1::AnalysisSettings s;
  switch (signature.mode) {
    case EnergyMode::kRotvec:
      s.set_energy_mode(v1::ENERGY_MODE_ROTVEC);
      break;
    case EnergyMode::kEuler:
      s.set_energy_mode(v1::ENERGY_MODE_EULER);
      break;
    case EnergyMode::kPaper:
      s.set_energy_mode(v1::ENERGY_MODE_PAPER);
      break;
  }
  s.set_normalization(signature.normalization == EnergyNormalization::kNone
                          ? v1::NORMALIZATION_NONE
                          : v1::NORMALIZATION_PER_SECOND);
  s.set_clusters(signature.requested_clusters);
  return s;
}

void ToProto(const ClipInfo& info, v1::ClipInfo* out) {
  out->set_id(info.id);
  out->set_name(info.name);
  for (const auto& [k, v] : info.tags) (*out->mutable_tags())[k] = v;
  out->set_frames(info.frames);
  out->set_frame_time(info.frame_time);
  out->set_duration_seconds(info.frames > 1 ? (info.frames - 1) * info.frame_time : 0.0);
  out->set_joints(info.joints);
  out->set_channels(info.channels);
  out->set_skeleton_id(info.skeleton_id);
  out->set_size_bytes(info.byte_size);
  out->set_created_unix_ms(info.created_unix_ms);
  if (info.provenance) {
    auto* p = out->mutable_provenance();
    for (const auto& id : info.provenance->parent_ids) p->add_parent_ids(id);
    // Parameters are stored as a JSON object; scalar members become strings here, and
    // "operation" is lifted into its own field.
    auto j = nlohmann::json::parse(info.provenance->parameters_json, nullptr, false);
    if (j.is_object()) {
      for (auto it = j.begin(); it != j.end(); ++it) {
        std::string value =
            it.value().is_string() ? it.value().get<std::string>() : it.value().dump();
        if (it.key() == "operation") {
          p->set_operation(value);
        } else {
          (*p->mutable_parameters())[it.key()] = value;
        }
      }
    }
  }
}

void ToProto(const EditLimit& limit, v1::EditLimit* out) {
  out->set_lower(limit.lower);
  out->set_upper(limit.upper);
  out->set_may_rise(limit.may_rise);
  out->set_may_fall(limit.may_fall);
}

void ToProto(const Signature& sig, v1::Signature* out) {
  out->set_version(sig.version);
  *out->mutable_settings() = ToProtoSettings(sig);
  out->set_frames(sig.frames);
  out->set_frame_time(sig.frame_time);
  out->set_height(sig.height);
  out->set_rig(sig.mapping.rig);
  for (std::size_t j = 0; j < sig.joints.size(); ++j) {
    auto* js = out->add_joints();
    if (j < sig.joint_names.size()) js->set_name(sig.joint_names[j]);
    if (j < sig.mapping.canonical.size()) js->set_canonical(sig.mapping.canonical[j]);
    const JointEnergy& e = sig.joints[j];
    js->set_depth(e.depth);
    js->set_weight(e.weight);
    js->set_energy(e.energy);
    js->set_energy_x(e.per_axis[0]);
    js->set_energy_y(e.per_axis[1]);
    js->set_energy_z(e.per_axis[2]);
    if (j < sig.grouping.cluster_of_joint.size()) js->set_cluster(sig.grouping.cluster_of_joint[j]);
    if (j < sig.grouping.limits.size()) ToProto(sig.grouping.limits[j], js->mutable_limit());
  }
  for (const Cluster& c : sig.grouping.clusters) {
    auto* pc = out->add_clusters();
    for (int j : c.joints) {
      if (j >= 0 && static_cast<std::size_t>(j) < sig.joint_names.size()) {
        pc->add_joints(sig.joint_names[j]);
      }
    }
    pc->set_energy(c.energy);
    pc->set_stddev(c.stddev);
  }
  for (const auto& name : sig.MajorJointNames()) out->add_major_joints(name);  // none if still
}

void ToProto(const BlendQuality& q, v1::BlendQuality* out) {
  out->set_blend_peak(q.blend_peak);
  out->set_cut_peak(q.cut_peak);
  out->set_source_a_peak(q.source_a_peak);
  out->set_source_b_peak(q.source_b_peak);
}

std::string RecommendationText(const Signature& sig) {
  std::ostringstream out;
  if (sig.grouping.clusters.empty()) return "no joint groups: nothing to recommend";
  if (!sig.HasMotion()) {
    return "no motion: every joint energy is at most 1e-9, so the clip has no major group and "
           "its joints are one group; any edit makes a different motion";
  }
  const auto major = sig.MajorJointNames();
  out << "To get a DIFFERENT motion, edit the major joints (" << major.size() << "):";
  for (const auto& n : major) out << " " << n;
  out << ".\nTo get a SIMILAR motion, edit only minor joints, each within its limits "
         "(energy may rise / fall by):";
  int minors = 0;
  for (std::size_t j = 0; j < sig.joints.size() && j < sig.grouping.cluster_of_joint.size(); ++j) {
    if (sig.grouping.cluster_of_joint[j] == 0) continue;
    ++minors;
    const EditLimit& l = sig.grouping.limits[j];
    out << "\n  " << sig.joint_names[j] << ": +";
    if (std::isinf(l.may_rise)) {
      out << "inf";
    } else {
      out << l.may_rise;
    }
    out << " / -" << l.may_fall;
  }
  if (minors == 0) out << " none (every joint is in the major group)";
  return out.str();
}

}  // namespace motiondb::server
