// A short float vector per clip whose Euclidean distance approximates the fused ranking
// distance (ranking.h), so a general nearest-neighbour index (hnswlib) can propose candidates
// that are then re-ranked exactly with FusedDistance.
//
// How: each feature group is divided by the median Euclidean distance of that group over a
// sample of the library and multiplied by its weight (kGroupWeights, ranking.h), as the fused
// sum weighs it,
// then the weighted vector is centred and projected on its first `dims` principal components
// (computed from the sample's covariance by Jacobi rotations). The fused distance is a sum of
// per-group distances (one of them L1), not a Euclidean one, so the embedding only ranks
// roughly; callers take several times more candidates than they return.
//
// The embedding also carries a one-byte-per-feature code of the full feature vector (each
// feature mapped linearly from the sample's [min, max], widened by 5 % each side, onto 0..255;
// values outside clamp), so an index can keep every clip's features in memory at 213 bytes
// instead of 1,704 and compute an approximate fused distance (ApproxFusedDistance) for its
// candidates without reading them back; the callers re-rank the best few exactly.
//
// Contract: Fit is deterministic for a given sample; Project, Encode and ApproxFusedDistance
// are pure and thread-safe; an embedding round-trips through Serialize/Deserialize exactly.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/motion_features.h"
#include "engine/ranking.h"
#include "engine/status.h"

namespace motiondb {

class CandidateEmbedding {
 public:
  CandidateEmbedding() = default;

  // Fits on `sample` (feature vectors of FlatFeatureSize(); at least 2). dims in 1..size.
  // The ranking scales (LibraryScales of the sample) are kept too: they are what the exact
  // re-rank divides by, frozen with the embedding.
  static Result<CandidateEmbedding> Fit(std::span<const std::vector<double>> sample, int dims);

  // The embedded vector (dims() floats). Features shorter than the layout count 0 where absent.
  std::vector<float> Project(std::span<const double> features) const;
  void ProjectInto(std::span<const double> features, std::span<float> out) const;

  // The feature code: code_size() bytes (FlatFeatureSize()). Features shorter than the layout
  // count 0 where absent, as in Project.
  int code_size() const { return size_; }
  void Encode(std::span<const double> features, std::span<std::uint8_t> code) const;
  // The features a code stands for (each within half a code step of the original unless it
  // was clamped); out has code_size() values.
  void Decode(std::span<const std::uint8_t> code, std::span<double> out) const;
  // FusedDistance(query, Decode(code), scales()), in double (the reference for ApproxQuery).
  double ApproxFusedDistance(std::span<const double> query,
                             std::span<const std::uint8_t> code) const;

  // The same approximate distance for many codes against one query: what can be is computed
  // once per query (the query minus each feature's code_lo, the code steps, both divided by
  // their group's scale), then each code is scored in float32 with independent accumulators
  // that the compiler vectorises. It agrees with ApproxFusedDistance to float rounding (within
  // 1e-4 relative on corpus features, engine test CandidateEmbeddingTest.ApproxQuery*); it only
  // chooses what is re-ranked exactly, so float suffices. A query of another feature layout
  // falls back to ApproxFusedDistance. Immutable, thread-safe; valid while the embedding lives.
  class ApproxQuery {
   public:
    double Distance(std::span<const std::uint8_t> code) const;

   private:
    friend class CandidateEmbedding;
    const CandidateEmbedding* embedding_ = nullptr;
    std::vector<double> query_;  // for the fallback (another layout, a short code)
    std::vector<float>
        offset_;               // (query - code_lo) / scale of the feature's group; empty: fall back
    std::vector<float> step_;  // code_step / scale of the feature's group
  };
  ApproxQuery PrepareApprox(std::span<const double> query) const;

  int dims() const { return dims_; }
  const RankingScales& scales() const { return scales_; }

  std::string Serialize() const;
  static Result<CandidateEmbedding> Deserialize(std::string_view bytes);

 private:
  int dims_ = 0;
  int size_ = 0;                                           // input length (FlatFeatureSize())
  RankingScales scales_;                                   // fused-distance scales of the sample
  std::array<double, kFeatureGroupCount> group_weight_{};  // 1 / median group L2 distance
  std::vector<double> mean_;                               // size_, of the weighted vectors
  std::vector<double> basis_;                              // dims_ x size_, row-major
  std::vector<double> code_lo_, code_step_;                // size_ each: value = lo + step * c
};

}  // namespace motiondb
