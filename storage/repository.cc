#include "storage/repository.h"

#include <algorithm>

#include "storage/source_spool.h"

namespace motiondb {

Result<std::unique_ptr<SourceSpool>> Repository::SpoolSource(const std::string& spool_dir) {
  return SourceSpool::Create(spool_dir, /*adoptable=*/false, /*sync=*/false);
}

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

std::vector<Result<PutResult>> Repository::PutClips(std::span<const NewClip> clips,
                                                    const CancelCheck& cancelled) {
  std::vector<Result<PutResult>> out;
  out.reserve(clips.size());
  for (const NewClip& clip : clips) out.push_back(PutClip(clip, cancelled));
  return out;
}

}  // namespace motiondb
