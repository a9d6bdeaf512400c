// The analysis flags shared by the local commands that analyse a clip (analyze, plot energy):
// --energy, --normalize, --clusters and --limits, and their translation into AnalysisOptions.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "engine/signature.h"
#include "engine/status.h"

namespace motiondb::cli {

struct AnalysisFlags {
  std::string energy = "rotvec";
  std::string normalize = "per-second";
  std::string clusters = "auto";  // "auto" or a positive integer K
  std::string limits;             // range-of-motion file, "" for none

  // Adds the four options to `cmd`; `limits_help` describes --limits for this command.
  void Register(CLI::App* cmd, const std::string& limits_help);

  // The options these flags ask for. Errors name the flag ("--energy: ...") or, for a
  // malformed range-of-motion file, the file and its line and column ("FILE:LINE:COL: ...").
  Result<AnalysisOptions> ToOptions() const;
};

}  // namespace motiondb::cli
