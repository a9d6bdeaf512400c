// The remote half of `motiondb blend A B` (A and B are stored clip handles: id, id prefix or
// name; the server blends, docs/method.md section 5), and the one report both the local and the
// remote blend print, so they say the same things the same way. Called from blend_command.cc.
#pragma once

#include <optional>
#include <string>

#include "client/commands.h"

namespace motiondb::cli {

struct CutRangeArg {
  bool set = false;
  int first = 0;
  int last = 0;
};

struct RemoteBlendArgs {
  std::string clip_a;  // handles
  std::string clip_b;
  int cut_a = 0;
  int cut_b = 0;
  int before = 10;
  int after = 10;
  bool align = true;
  bool plain_cut = false;  // --plain-cut: the output (and a stored clip) is the plain cut
  bool auto_cut = false;
  CutRangeArg cut_a_range, cut_b_range;
  std::string output;      // -o: where to write the BVH; empty = do not write
  std::string store_name;  // --store NAME: store the result under this name
  bool store = false;      // --store given (a NAME of "" lets the server name it)
  bool no_parent_tags = false;
};

// What a blend reports, local or remote.
struct BlendReport {
  std::string a, b;  // human labels: "<12-digit id> <name>" (remote) or the file paths (local)
  std::string a_id, b_id;  // full ids (remote), "" for files
  int cut_a = 0, cut_b = 0, before = 0, after = 0;
  bool align = true;
  bool plain_cut = false;  // the output is the plain cut, the figures the blend's
  int frames = 0;
  double frame_time = 0;
  int t1 = 0, t0 = 0, t2 = 0;
  double blend_peak = 0, cut_peak = 0, source_a_peak = 0, source_b_peak = 0;  // deg/s^2
  double max_offset_difference = 0;                                           // file length units
  std::string max_offset_joint;
  struct AutoCut {
    double cost = 0;  // file length units (engine/auto_cut.h)
    long long pairs_compared = 0;
  };
  std::optional<AutoCut> auto_cut;
  std::string output;
  std::string stored_id;  // remote with --store
  std::string stored_name;
  bool created = false;
};

// --json: {a, b, a_id, b_id, cut_a, cut_b, before, after, align, plain_cut, frames, frame_time,
// t1, t0, t2, quality: {blend_peak, cut_peak, source_a_peak, source_b_peak},
// max_offset_difference, max_offset_joint, auto_cut: {cut_a, cut_b, cost, pairs_compared} | null,
// output, stored_id}.
// Human: the same figures, one per line.
void PrintBlendReport(const BlendReport& r, const GlobalOptions& global);

// Returns the exit code.
int RunRemoteBlend(const RemoteBlendArgs& args, const GlobalOptions& global);

}  // namespace motiondb::cli
