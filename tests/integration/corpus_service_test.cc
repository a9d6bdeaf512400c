// The whole shared corpus through the real daemon and CLI: upload (twice), list, show,
// similar, recommend, blend (remote == local), download (== uploaded bytes), delete, restart.
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "tests/integration/daemon_harness.h"

namespace motiondb::testing {
namespace {

using nlohmann::json;

std::vector<json> JsonLines(const std::string& text) {
  std::vector<json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) out.push_back(json::parse(line));
  }
  return out;
}

// The default order: nearest first by ranking distance.
void ExpectRanked(const json& results) {
  for (std::size_t i = 1; i < results.size(); ++i) {
    EXPECT_LE(results[i - 1]["distance"].get<double>(), results[i]["distance"].get<double>())
        << results.dump();
  }
}

TEST(CorpusService, EndToEnd) {
  MOTIONDB_REQUIRE_CORPUS();
  const fs::path corpus = CorpusDir();
  const auto files = CorpusFiles();
  const auto labelled = CorpusFiles("labelled");
  ASSERT_FALSE(files.empty());
  TempDir dir("corpus");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start());

  // Upload: the labelled set tagged, then everything (the labelled files are then "exists").
  auto t0 = std::chrono::steady_clock::now();
  CliResult up1 = RunCli(d.address(),
                         {"--json", "upload", "--recursive", "--jobs", "2", "--tag", "set=labelled",
                          (corpus / "labelled").string()},
                         dir.path());
  ASSERT_EQ(up1.exit_code, 0) << up1.err;
  CliResult up2 = RunCli(
      d.address(), {"--json", "upload", "--recursive", "--jobs", "2", corpus.string()}, dir.path());
  ASSERT_EQ(up2.exit_code, 0) << up2.err;
  const double upload_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ measured ] corpus upload of %zu files: %.2f s\n", files.size(), upload_s);

  std::map<std::string, std::string> id_of;  // path -> id
  int created = 0, exists = 0;
  for (const json& l : JsonLines(up1.out)) {
    EXPECT_EQ(l["status"], "created") << l.dump();
    id_of[l["path"]] = l["id"];
  }
  for (const json& l : JsonLines(up2.out)) {
    ASSERT_NE(l["status"], "error") << l.dump();
    l["status"] == "created" ? ++created : ++exists;
    if (id_of.count(l["path"])) {
      EXPECT_EQ(id_of[l["path"]], l["id"]);
    }
    id_of[l["path"]] = l["id"];
  }
  EXPECT_EQ(id_of.size(), files.size());
  EXPECT_EQ(static_cast<std::size_t>(exists), labelled.size());
  EXPECT_EQ(static_cast<std::size_t>(created), files.size() - labelled.size());
  std::set<std::string> ids;
  for (const auto& [p, id] : id_of) ids.insert(id);
  const std::size_t distinct = ids.size();  // identical files share one id

  json stats = RunJson(d, {"stats"}, dir.path());
  EXPECT_EQ(stats["clips"], distinct);

  json page = RunJson(d, {"list"}, dir.path());  // one page, saying more match
  EXPECT_EQ(page["clips"].size(), 50u);
  EXPECT_EQ(page["more"], true);
  EXPECT_FALSE(page.contains("total"));
  json counted = RunJson(d, {"list", "--count"}, dir.path());  // the page, and the whole count
  EXPECT_EQ(counted["clips"].size(), 50u);
  EXPECT_EQ(counted["total"], distinct);
  EXPECT_EQ(RunJson(d, {"list", "--count", "--tag", "set=labelled"}, dir.path())["total"],
            labelled.size());
  json all = RunJson(d, {"list", "--all"}, dir.path());
  EXPECT_EQ(all["clips"].size(), distinct);
  EXPECT_EQ(all["more"], false);
  for (std::size_t i = 1; i < all["clips"].size(); ++i) {
    EXPECT_LE(all["clips"][i - 1]["name"].get<std::string>(),
              all["clips"][i]["name"].get<std::string>());
  }
  EXPECT_EQ(RunJson(d, {"list", "--limit", "7"}, dir.path())["clips"].size(), 7u);
  EXPECT_EQ(RunJson(d, {"list", "--all", "--tag", "set=labelled"}, dir.path())["clips"].size(),
            labelled.size());
  json walks = RunJson(d, {"list", "--name-prefix", "dataset-1_walk_"}, dir.path());
  EXPECT_EQ(walks["clips"].size(), 15u);

  const fs::path walk = corpus / "labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh";
  // Blend a pair that shares one hierarchy exactly (the Bandai clips come in a few End Site
  // variants; walk_normal and run_normal differ in Head's End Site).
  const fs::path walk_b = corpus / "labelled/bandai-namco-1/dataset-1_walk_angry_001.bvh";
  const fs::path run = corpus / "labelled/bandai-namco-1/dataset-1_run_angry_001.bvh";
  const std::string walk_id = id_of.at(walk.string());
  const std::string walk_b_id = id_of.at(walk_b.string());
  const std::string run_id = id_of.at(run.string());

  // show: metadata and a signature with one entry per joint.
  json shown = RunJson(d, {"show", walk_id}, dir.path());
  EXPECT_EQ(shown["clip"]["id"], walk_id);
  EXPECT_EQ(shown["clip"]["joints"], 22);
  EXPECT_EQ(shown["signature"]["joints"].size(), 22u);
  EXPECT_FALSE(shown["signature"]["major_joints"].empty());
  EXPECT_EQ(shown["signature"]["rig"], "bandai");

  // similar by id: ranked, the query excluded.
  json sim = RunJson(d, {"similar", walk_id, "--limit", "10"}, dir.path());
  EXPECT_EQ(sim["query"], walk_id);
  ASSERT_EQ(sim["results"].size(), 10u);
  for (const json& r : sim["results"]) EXPECT_NE(r["id"], walk_id);
  ExpectRanked(sim["results"]);
  // similar by file: the stored twin comes first at distance 0.
  json by_file = RunJson(d, {"similar", "--file", walk.string(), "--limit", "3"}, dir.path());
  ASSERT_FALSE(by_file["results"].empty());
  EXPECT_EQ(by_file["results"][0]["id"], walk_id);
  EXPECT_EQ(by_file["results"][0]["distance"], 0.0);
  EXPECT_EQ(by_file["results"][0]["similar"], true);

  // How good the ranking is on the labelled set, measured here (docs/method.md section 4).
  {
    int same = 0, total = 0;
    // Every third labelled clip as a query (both Bandai sessions, every action) keeps this
    // quick.
    for (std::size_t qi = 0; qi < labelled.size(); qi += 3) {
      const fs::path& p = labelled[qi];
      const std::string name = p.filename().string();  // dataset-N_<action>_<style>_<take>.bvh
      const std::string action = name.substr(10, name.find('_', 10) - 10);
      json r = RunJson(d, {"similar", id_of.at(p.string()), "--limit", "5"}, dir.path());
      for (const json& hit : r["results"]) {
        const std::string hn = hit["name"];
        if (hn.rfind("dataset-", 0) != 0) continue;
        ++total;
        if (hn.substr(10, hn.find('_', 10) - 10) == action) ++same;
      }
    }
    std::printf(
        "[ measured ] similar --limit 5 for %zu labelled queries: %d of %d results share "
        "the query's action (%.2f)\n",
        (labelled.size() + 2) / 3, same, total, total ? double(same) / total : 0.0);
    EXPECT_GT(total, 0);
  }

  // recommend: the joints split into major and minor.
  json rec = RunJson(d, {"recommend", walk_id}, dir.path());
  EXPECT_EQ(rec["major_joints"].size() + rec["minor_joints"].size(), 22u);
  EXPECT_EQ(rec["major_joints"], shown["signature"]["major_joints"]);

  // blend through the server == blend --local on the same files.
  const fs::path remote_out = dir.path() / "remote.bvh";
  const fs::path local_out = dir.path() / "local.bvh";
  json rb = RunJson(d,
                    {"blend", walk_b_id, run_id, "--cut-a", "60", "--cut-b", "10", "--before", "8",
                     "--after", "6", "-o", remote_out.string(), "--store", "walk-to-run"},
                    dir.path());
  json lb = RunJson(d,
                    {"blend", "--local", walk_b.string(), run.string(), "--cut-a", "60", "--cut-b",
                     "10", "--before", "8", "--after", "6", "-o", local_out.string()},
                    dir.path());
  EXPECT_EQ(ReadFile(remote_out), ReadFile(local_out));
  EXPECT_FALSE(ReadFile(remote_out).empty());
  EXPECT_EQ(rb["frames"], lb["frames"]);
  EXPECT_EQ(rb["t1"], 52);
  EXPECT_EQ(rb["t2"], 66);
  EXPECT_DOUBLE_EQ(rb["quality"]["blend_peak"].get<double>(),
                   lb["quality"]["blend_peak"].get<double>());
  const std::string blend_id = rb["stored_id"];
  ASSERT_FALSE(blend_id.empty());
  json blend_clip = RunJson(d, {"show", blend_id}, dir.path());
  EXPECT_EQ(blend_clip["clip"]["name"], "walk-to-run");
  EXPECT_EQ(blend_clip["clip"]["provenance"]["parent_ids"], json::array({walk_b_id, run_id}));

  // download: every clip comes back byte for byte.
  for (const auto& p : files) {
    const fs::path out = dir.path() / "download.bvh";
    CliResult r =
        RunCli(d.address(), {"download", id_of.at(p.string()), "-o", out.string()}, dir.path());
    ASSERT_EQ(r.exit_code, 0) << p << ": " << r.err;
    EXPECT_TRUE(ReadFile(out) == ReadFile(p)) << p;
  }

  // delete one; restart on the same database; everything else is still there. run is a
  // parent of the stored blend: refused, naming it, unless --force.
  CliResult refused = RunCli(d.address(), {"delete", run_id}, dir.path());
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("FAILED_PRECONDITION"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find(blend_id.substr(0, 12) + " (walk-to-run)"), std::string::npos)
      << refused.err;
  CliResult del = RunCli(d.address(), {"delete", "--force", run_id}, dir.path());
  ASSERT_EQ(del.exit_code, 0) << del.err;
  CliResult gone = RunCli(d.address(), {"show", run_id}, dir.path());
  EXPECT_EQ(gone.exit_code, 2);
  EXPECT_EQ(gone.err.rfind("error: NOT_FOUND: ", 0), 0u) << gone.err;
  json before = RunJson(d, {"list", "--all"}, dir.path());
  EXPECT_EQ(before["clips"].size(), distinct);  // one deleted, one blend stored

  EXPECT_EQ(d.Stop(SIGTERM), 0) << d.LogText();
  ASSERT_TRUE(d.Start());
  EXPECT_EQ(RunJson(d, {"list", "--all"}, dir.path()), before);
  json sim2 = RunJson(d, {"similar", walk_id, "--limit", "10"}, dir.path());
  for (const json& r : sim2["results"]) EXPECT_NE(r["id"], run_id);
  const fs::path again = dir.path() / "again.bvh";
  CliResult dl = RunCli(d.address(), {"download", blend_id, "-o", again.string()}, dir.path());
  ASSERT_EQ(dl.exit_code, 0) << dl.err;
  EXPECT_EQ(ReadFile(again), ReadFile(remote_out));
  EXPECT_EQ(d.Stop(SIGTERM), 0);
}

}  // namespace
}  // namespace motiondb::testing
