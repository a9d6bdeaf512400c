// motiondb similar ID | --file FILE [--limit N] [--rule joints|cardinality]
//                     [--order verdict-first|distance] [--tag K=V]... [--include-derived]
//                     [--mirrored]
// Clips ranked by the server's ranking distance: by default strictly similar (the paper's
// verdict) first, then the rest; --order distance ranks by distance alone. --tag keeps clips
// with every K=V tag (as list --tag), --include-derived keeps stored blends (left out by
// default), --mirrored also searches with the left/right mirror of the query (those results
// are marked "mirror").
// --json: {query, results: [{id, name, similar, delta_energy, distance, mapping, mirrored}]},
// best first; query is the clip id, or the file path with --file.
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "client/commands.h"
#include "client/rpc_client.h"

namespace motiondb::cli {
namespace {

struct SimilarArgs {
  std::string id;
  std::string file;
  int limit = 10;
  std::string rule = "joints";
  std::string order = "verdict-first";
  std::vector<std::string> tags;
  bool include_derived = false;
  bool mirrored = false;
};

int RunSimilar(const SimilarArgs& args, const GlobalOptions& global) {
  if (args.id.empty() == args.file.empty()) {
    return ReportUsageError("give either a clip ID or --file FILE");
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
    std::ifstream in(args.file, std::ios::binary);
    if (!in) return ReportUsageError("cannot open " + args.file);
    std::ostringstream ss;
    ss << in.rdbuf();
    req.set_bvh(ss.str());
    query = args.file;
  } else {
    req.set_clip_id(args.id);
  }
  auto stub = MakeStub(global);
  v1::FindSimilarResponse resp;
  auto ctx = MakeContext();
  grpc::Status st = stub->FindSimilar(ctx.get(), req, &resp);
  if (!st.ok()) return ReportRpcError(st, global);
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
                                    r.clip().name(),
                                    r.clip().id()};
    if (args.mirrored) row.insert(row.begin() + 2, r.mirrored() ? "mirror" : "");
    rows.push_back(std::move(row));
  }
  std::vector<std::string> header = {"#", "SIMILAR", "DELTA_E", "DISTANCE", "NAME", "ID"};
  if (args.mirrored) header.insert(header.begin() + 2, "FOUND_BY");
  std::printf("query: %s\n", query.c_str());
  std::fputs(FormatTable(header, rows).c_str(), stdout);
  return 0;
}

}  // namespace

void RegisterSimilarCommand(CLI::App& app, GlobalOptions& global) {
  auto args = std::make_shared<SimilarArgs>();
  auto* cmd = app.add_subcommand("similar", "Find stored clips similar to a clip or a file");
  cmd->add_option("id", args->id, "Stored clip id");
  cmd->add_option("--file", args->file, "A BVH file to compare instead (not stored)");
  cmd->add_option("--limit", args->limit, "Number of results (default 10)");
  cmd->add_option("--rule", args->rule, "joints (the paper) or cardinality");
  cmd->add_option("--order", args->order,
                  "verdict-first (default: strictly similar first) or distance");
  cmd->add_option("--tag", args->tags, "Only clips with tag K=V (repeatable; all must match)");
  cmd->add_flag("--include-derived", args->include_derived,
                "Also return stored blends (clips with parent clips)");
  cmd->add_flag("--mirrored", args->mirrored,
                "Also search with the left/right mirror of the query (results marked mirror)");
  cmd->callback([args, &global] { global.exit_code = RunSimilar(*args, global); });
}

}  // namespace motiondb::cli
