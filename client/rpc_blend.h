// The remote half of `motiondb blend A B`: A and B are stored clip ids, the server blends
// (docs/method.md §5) and returns the BVH (written to -o) and the quality figures, and stores
// the result when --store NAME is given. Called from blend_command.cc (which keeps --local).
#pragma once

#include <string>

#include "client/commands.h"

namespace motiondb::cli {

struct RemoteBlendArgs {
  std::string clip_a;  // ids
  std::string clip_b;
  int cut_a = 0;
  int cut_b = 0;
  int before = 10;
  int after = 10;
  bool align = true;
  std::string output;      // -o: where to write the BVH; empty = do not write
  std::string store_name;  // --store NAME: store the result under this name
};

// Prints a human summary or, with --json, {t1, t0, t2, frames, frame_time, quality: {...},
// output, stored_id}. Returns the exit code.
int RunRemoteBlend(const RemoteBlendArgs& args, const GlobalOptions& global);

}  // namespace motiondb::cli
