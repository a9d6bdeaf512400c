// Versioned compact binary codec for a Signature (engine/signature.h), as stored in the
// signatures table. Every field is persisted; doubles are bit-exact (an edit limit's +infinity
// included).
//
// Layout, little-endian, strings as u32 length + bytes, lists as u32 count + items:
//   u8 codec version (kSignatureCodecVersion = 2; version 1 blobs, which lack missing_slots,
//      are still read, with missing_slots empty)
//   i32 signature version, u8 mode (EnergyMode), u8 normalization, i32 requested_clusters
//   i32 frames, f64 frame_time, i32 height
//   list<str> joint_names
//   str mapping.rig, list<str> mapping.canonical
//   list<joint energy: i32 depth, i32 weight, f64 energy, 3 x f64 per_axis>
//   list<i32> grouping.cluster_of_joint
//   list<cluster: list<i32> joints, f64 energy, f64 stddev>
//   list<limit: f64 lower, f64 upper, f64 may_rise, f64 may_fall>
//   list<f64> features
//   list<str> missing_slots                      (version 2 on)
// Decoding checks lengths and enum ranges (kInternal "corrupt signature blob"); a newer codec
// version is kFailedPrecondition. Features are also stored alone (EncodeFeatures) for cheap scans.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/signature.h"
#include "engine/status.h"

namespace motiondb {

inline constexpr int kSignatureCodecVersion = 2;

std::string EncodeSignature(const Signature& signature);
Result<Signature> DecodeSignature(std::string_view blob);

// A plain little-endian float64 array (no header: its length is the blob's size / 8).
std::string EncodeFeatures(std::span<const double> features);
Result<std::vector<double>> DecodeFeatures(std::string_view blob);

}  // namespace motiondb
