// motiondb similar ID | --file FILE [--limit N] [--rule joints|cardinality]
//                     [--order distance|verdict-first] [--tag K=V]... [--include-derived]
//                     [--mirrored]
// Clips ranked by the server's ranking distance, nearest first (--order distance, the
// default); --order verdict-first puts strictly similar clips (the paper's verdict) first, then
// the rest. Every result says whether it passes the verdict. --tag keeps clips with every K=V
// tag (as list --tag), --include-derived keeps stored blends (left out by default),
// --mirrored also searches with the left/right mirror of the query (those results are marked
// "mirror").
// --json: {query, results: [{id, name, similar, delta_energy, distance, mapping, mirrored}]},
// best first; query is the clip's full id (the handle resolved), or the file path with --file.
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "client/commands.h"
#include "client/input_file.h"
#include "client/rpc_client.h"

namespace motiondb::cli {
namespace {

struct SimilarArgs {
  std::string id;
  std::string file;
  int limit = 10;
  std::string rule = "joints";
  std::string order = "distance";
  std::vector<std::string> tags;
  bool include_derived = false;
  bool mirrored = false;
};

int RunSimilar(const SimilarArgs& args, const GlobalOptions& global) {
  if (args.id.empty() == args.file.empty()) {
    return ReportUsageError("give either a stored clip (id, id prefix or name) or --file FILE");
  }
  if (args.limit < 1 || args.limit > 1000) return ReportUsageError("--limit must be 1..1000");
  v1::FindSimilarRequest req;
  req.set_limit(args.limit);
  if (args.rule == "joints") {
    req.set_rule(v1::SIMILARITY_RULE_JOINTS);
  } else if (args.rule == "cardinality") {
    req.set_rule(v1::SIMILARITY_RULE_CARDINALITY);
  } else {
    return ReportUsageError("--rule must be joints or cardinality");
  }
  if (args.order == "verdict-first") {
    req.set_order(v1::SIMILAR_ORDER_VERDICT_FIRST);
  } else if (args.order == "distance") {
    req.set_order(v1::SIMILAR_ORDER_DISTANCE);
  } else {
    return ReportUsageError("--order must be verdict-first or distance");
  }
  std::map<std::string, std::string> tags;
  std::string bad;
  if (!ParseTags(args.tags, &tags, &bad)) {
    return ReportUsageError("--tag expects K=V, got \"" + bad + "\"");
  }
  for (const auto& [k, v] : tags) (*req.mutable_tags())[k] = v;
  req.set_include_derived(args.include_derived);
  req.set_mirrored(args.mirrored);
  std::string query = args.id;
  if (!args.file.empty()) {
    std::string bytes, error;
    if (!ReadInputFile(args.file, &bytes, &error)) return ReportUsageError(error);
    req.set_bvh(std::move(bytes));
    query = args.file;
  } else {
    req.set_clip_id(args.id);
  }
  const bool by_handle = args.file.empty();
  auto stub = MakeStub(global);
  v1::FindSimilarResponse resp;
  auto ctx = MakeContext();
  grpc::Status st = stub->FindSimilar(ctx.get(), req, &resp);
  if (!st.ok()) return ReportRpcError(st, global);
  if (by_handle) query = resp.query();
  if (global.json) {
    nlohmann::json results = nlohmann::json::array();
    for (const auto& r : resp.results()) {
      results.push_back({{"id", r.clip().id()},
                         {"name", r.clip().name()},
                         {"similar", r.similar()},
                         {"delta_energy", Num(r.delta_energy())},
                         {"distance", Num(r.distance())},
                         {"mapping", r.mapping()},
                         {"mirrored", r.mirrored()}});
    }
    std::printf("%s\n", nlohmann::json{{"query", query}, {"results", results}}.dump(2).c_str());
    return 0;
  }
  std::vector<std::vector<std::string>> rows;
  int rank = 0;
  for (const auto& r : resp.results()) {
    std::vector<std::string> row = {std::to_string(++rank),
                                    r.similar() ? "yes" : "no",
                                    FormatDouble(r.delta_energy()),
                                    FormatDouble(r.distance()),
                                    ShortId(r.clip().id()),
                                    r.clip().name()};
    if (args.mirrored) row.insert(row.begin() + 2, r.mirrored() ? "mirror" : "");
    rows.push_back(std::move(row));
  }
  if (by_handle) {
    // The query's name, for the reader (a handle may have been an id prefix).
    v1::GetClipRequest get;
    get.set_id(query);
    v1::GetClipResponse info;
    auto c2 = MakeContext();
    const bool named = stub->GetClip(c2.get(), get, &info).ok();
    std::printf("query: %s\n",
                named ? ClipLabel(query, info.clip().name()).c_str() : ShortId(query).c_str());
  } else {
    std::printf("query: %s\n", query.c_str());
  }
  std::vector<std::string> header = {"#", "SIMILAR", "DELTA_E", "DISTANCE", "ID", "NAME"};
  if (args.mirrored) header.insert(header.begin() + 2, "FOUND_BY");
  std::fputs(FormatTable(header, rows).c_str(), stdout);
  return 0;
}

}  // namespace

void RegisterSimilarCommand(CLI::App& app, GlobalOptions& global) {
  auto args = std::make_shared<SimilarArgs>();
  auto* cmd = app.add_subcommand("similar", "Find stored clips similar to a clip or a file");
  cmd->add_option("clip", args->id,
                  "A stored clip: its id, an id prefix (>= 6 hex digits) or its name");
  cmd->add_option("--file", args->file, "A BVH file to compare instead (not stored)");
  cmd->add_option("--limit", args->limit, "Number of results (default 10)");
  cmd->add_option("--rule", args->rule, "joints (the paper) or cardinality");
  cmd->add_option("--order", args->order,
                  "distance (default: nearest first) or verdict-first (strictly similar first)");
  cmd->add_option("--tag", args->tags, "Only clips with tag K=V (repeatable; all must match)");
  cmd->add_flag("--include-derived", args->include_derived,
                "Also return stored blends (clips with parent clips)");
  cmd->add_flag("--mirrored", args->mirrored,
                "Also search with the left/right mirror of the query (results marked mirror)");
  cmd->callback([args, &global] { global.exit_code = RunSimilar(*args, global); });
}

}  // namespace motiondb::cli
