#include "client/commands.h"

namespace motiondb::cli {

void RegisterAll(CLI::App& app, GlobalOptions& global) {
  // Local commands (no server needed).
  RegisterAnalyzeCommand(app, global);
  RegisterBlendCommand(app, global);
}

}  // namespace motiondb::cli
