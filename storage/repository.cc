#include "storage/repository.h"

#include <algorithm>

namespace motiondb {

namespace {
// Spelled here rather than through EnergyModeName so that a persisted key never changes if the
// engine's display names do.
const char* ModeKey(EnergyMode m) {
  switch (m) {
    case EnergyMode::kRotvec:
      return "rotvec";
    case EnergyMode::kEuler:
      return "euler";
    case EnergyMode::kPaper:
      return "paper";
  }
  return "?";
}
const char* NormalizationKey(EnergyNormalization n) {
  switch (n) {
    case EnergyNormalization::kPerSecond:
      return "per-second";
    case EnergyNormalization::kNone:
      return "none";
  }
  return "?";
}
}  // namespace

std::string SignatureSettings::Key() const {
  return "v" + std::to_string(version) + ";" + ModeKey(mode) + ";" +
         NormalizationKey(normalization) + ";k" + std::to_string(requested_clusters);
}

// Defaults of the candidate-index methods: a backend that does not provide them.
namespace {
Status NoIndexSupport() {
  return FailedPrecondition("this repository backend does not support candidate indexes");
}
}  // namespace

std::vector<Result<PutResult>> Repository::PutClips(std::span<const NewClip> clips) {
  std::vector<Result<PutResult>> out;
  out.reserve(clips.size());
  for (const NewClip& clip : clips) out.push_back(PutClip(clip));
  return out;
}

Result<std::int64_t> Repository::CountSignatures(const SignatureSettings&) {
  return NoIndexSupport();
}
Result<std::int64_t> Repository::CountSignaturesUpTo(const SignatureSettings& settings,
                                                     std::int64_t at_most) {
  Result<std::int64_t> n = CountSignatures(settings);
  if (!n.ok()) return n;
  return std::min(*n, at_most);
}
Result<std::int64_t> Repository::ForEachFeaturesWithSeq(
    const SignatureSettings&, const std::function<Status(const FeatureRow&)>&) {
  return NoIndexSupport();
}
Result<Repository::FeatureChanges> Repository::FeatureChangesSince(const SignatureSettings&,
                                                                   std::int64_t) {
  return NoIndexSupport();
}
Result<std::vector<std::optional<std::vector<double>>>> Repository::GetFeatures(
    const SignatureSettings&, std::span<const std::string>) {
  return NoIndexSupport();
}
Result<std::vector<std::optional<StoredClip>>> Repository::GetClipsWithSignature(
    std::span<const std::string>, const SignatureSettings&) {
  return NoIndexSupport();
}
Status Repository::ForEachMajor(const SignatureSettings&,
                                const std::function<Status(const MajorRow&)>&) {
  return NoIndexSupport();
}
Result<std::vector<std::optional<MajorRow>>> Repository::GetMajors(const SignatureSettings&,
                                                                   std::span<const std::string>) {
  return NoIndexSupport();
}
Result<std::vector<PaperCandidate>> Repository::FindPaperSimilarTop(const Signature&, MajorMatch,
                                                                    int) {
  return NoIndexSupport();
}

}  // namespace motiondb
