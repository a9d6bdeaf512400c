#include "storage/signature_codec.h"

#include "storage/byte_io.h"

namespace motiondb {

namespace {
Status Corrupt() { return Internal("corrupt signature blob"); }

void WriteInts(ByteWriter& w, const std::vector<int>& v) {
  w.U32(static_cast<std::uint32_t>(v.size()));
  for (int x : v) w.I32(x);
}
std::vector<int> ReadInts(ByteReader& r) {
  std::vector<int> v(r.Count(4));
  for (int& x : v) x = r.I32();
  return v;
}
}  // namespace

std::string EncodeSignature(const Signature& s) {
  ByteWriter w;
  w.U8(kSignatureCodecVersion);
  w.I32(s.version);
  w.U8(static_cast<std::uint8_t>(s.mode));
  w.U8(static_cast<std::uint8_t>(s.normalization));
  w.I32(s.requested_clusters);
  w.I32(s.frames);
  w.F64(s.frame_time);
  w.I32(s.height);
  w.U32(static_cast<std::uint32_t>(s.joint_names.size()));
  for (const std::string& n : s.joint_names) w.Str(n);
  w.Str(s.mapping.rig);
  w.U32(static_cast<std::uint32_t>(s.mapping.canonical.size()));
  for (const std::string& n : s.mapping.canonical) w.Str(n);
  w.U32(static_cast<std::uint32_t>(s.joints.size()));
  for (const JointEnergy& j : s.joints) {
    w.I32(j.depth);
    w.I32(j.weight);
    w.F64(j.energy);
    for (double v : j.per_axis) w.F64(v);
  }
  WriteInts(w, s.grouping.cluster_of_joint);
  w.U32(static_cast<std::uint32_t>(s.grouping.clusters.size()));
  for (const Cluster& c : s.grouping.clusters) {
    WriteInts(w, c.joints);
    w.F64(c.energy);
    w.F64(c.stddev);
  }
  w.U32(static_cast<std::uint32_t>(s.grouping.limits.size()));
  for (const EditLimit& l : s.grouping.limits) {
    w.F64(l.lower);
    w.F64(l.upper);
    w.F64(l.may_rise);
    w.F64(l.may_fall);
  }
  w.U32(static_cast<std::uint32_t>(s.features.size()));
  w.F64s(s.features);
  w.U32(static_cast<std::uint32_t>(s.missing_slots.size()));
  for (const std::string& n : s.missing_slots) w.Str(n);
  return w.Take();
}

Result<Signature> DecodeSignature(std::string_view blob) {
  ByteReader r(blob);
  const int codec = r.U8();
  if (!r.ok()) return Corrupt();
  if (codec < 1 || codec > kSignatureCodecVersion) {
    return FailedPrecondition("signature blob has codec version " + std::to_string(codec) +
                              ", this build reads versions 1 to " +
                              std::to_string(kSignatureCodecVersion));
  }
  Signature s;
  s.version = r.I32();
  const int mode = r.U8();
  const int normalization = r.U8();
  if (mode > static_cast<int>(EnergyMode::kPaper) ||
      normalization > static_cast<int>(EnergyNormalization::kNone)) {
    return Corrupt();
  }
  s.mode = static_cast<EnergyMode>(mode);
  s.normalization = static_cast<EnergyNormalization>(normalization);
  s.requested_clusters = r.I32();
  s.frames = r.I32();
  s.frame_time = r.F64();
  s.height = r.I32();
  s.joint_names.resize(r.Count(4));
  for (std::string& n : s.joint_names) n = r.Str();
  s.mapping.rig = r.Str();
  s.mapping.canonical.resize(r.Count(4));
  for (std::string& n : s.mapping.canonical) n = r.Str();
  s.joints.resize(r.Count(4 + 4 + 8 * 4));
  for (JointEnergy& j : s.joints) {
    j.depth = r.I32();
    j.weight = r.I32();
    j.energy = r.F64();
    for (double& v : j.per_axis) v = r.F64();
  }
  s.grouping.cluster_of_joint = ReadInts(r);
  s.grouping.clusters.resize(r.Count(4 + 16));
  for (Cluster& c : s.grouping.clusters) {
    c.joints = ReadInts(r);
    c.energy = r.F64();
    c.stddev = r.F64();
  }
  s.grouping.limits.resize(r.Count(32));
  for (EditLimit& l : s.grouping.limits) {
    l.lower = r.F64();
    l.upper = r.F64();
    l.may_rise = r.F64();
    l.may_fall = r.F64();
  }
  const std::uint32_t features = r.Count(8);
  r.F64s(features, s.features);
  if (codec >= 2) {
    s.missing_slots.resize(r.Count(4));
    for (std::string& n : s.missing_slots) n = r.Str();
  }
  if (!r.ok() || !r.AtEnd()) return Corrupt();
  return s;
}

std::string EncodeFeatures(std::span<const double> features) {
  ByteWriter w;
  w.F64s(features);
  return w.Take();
}

Result<std::vector<double>> DecodeFeatures(std::string_view blob) {
  if (blob.size() % sizeof(double) != 0) return Internal("corrupt feature blob");
  ByteReader r(blob);
  std::vector<double> out;
  r.F64s(blob.size() / sizeof(double), out);
  return out;
}

}  // namespace motiondb
