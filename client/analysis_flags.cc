#include "client/analysis_flags.h"

#include <charconv>

#include "engine/energy.h"

namespace motiondb::cli {

void AnalysisFlags::Register(CLI::App* cmd, const std::string& limits_help) {
  cmd->add_option("--energy", energy, "Energy mode: rotvec, euler or paper")->capture_default_str();
  cmd->add_option("--normalize", normalize, "Normalisation: per-second or none")
      ->capture_default_str();
  cmd->add_option("--clusters", clusters, "Number of clusters K, or auto")->capture_default_str();
  cmd->add_option("--limits", limits, limits_help);
}

Result<AnalysisOptions> AnalysisFlags::ToOptions() const {
  AnalysisOptions options;
  auto mode = ParseEnergyMode(energy);
  if (!mode.ok()) return InvalidArgument("--energy: " + mode.status().message());
  options.energy.mode = *mode;
  auto norm = ParseNormalization(normalize);
  if (!norm.ok()) return InvalidArgument("--normalize: " + norm.status().message());
  options.energy.normalization = *norm;
  if (clusters != "auto") {
    int k = 0;
    const auto [ptr, ec] = std::from_chars(clusters.data(), clusters.data() + clusters.size(), k);
    if (ec != std::errc() || ptr != clusters.data() + clusters.size() || k < 1) {
      return InvalidArgument("--clusters: expected a positive integer or auto, found '" + clusters +
                             "'");
    }
    options.grouping.clusters = k;
  }
  if (!limits.empty()) {
    auto rom = RangeOfMotion::ReadFile(limits);
    if (!rom.ok()) {
      const Status& st = rom.status();
      if (st.has_location()) return Status(st.code(), limits + ":" + st.ToString());
      if (st.message().find(limits) != std::string::npos) return st;
      return Status(st.code(), limits + ": " + st.message());
    }
    options.energy.range_of_motion = std::move(rom).value();
  }
  return options;
}

}  // namespace motiondb::cli
