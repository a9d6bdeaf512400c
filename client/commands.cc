#include "client/commands.h"

namespace motiondb::cli {

void RegisterAll(CLI::App& app, GlobalOptions& global) {
  // Local commands (no server needed).
  RegisterAnalyzeCommand(app, global);
  RegisterBlendCommand(app, global);
  RegisterEvalRetrievalCommand(app, global);
  RegisterPlotCommand(app, global);
  // Remote commands (talk to motiondbd).
  RegisterUploadCommand(app, global);
  RegisterListCommand(app, global);
  RegisterShowCommand(app, global);
  RegisterDeleteCommand(app, global);
  RegisterDownloadCommand(app, global);
  RegisterStatsCommand(app, global);
  RegisterSimilarCommand(app, global);
  RegisterRecommendCommand(app, global);
  RegisterHealthCommand(app, global);
}

}  // namespace motiondb::cli
