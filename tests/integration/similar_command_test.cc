// motiondb similar's filters and mirrored search through the real daemon and CLI, on corpus
// clips, on the exact path (a small library) and on the candidate index (forced on with
// MOTIONDB_ANN_MIN_CLIPS=1): --tag keeps `--limit` clips having the tag, a stored blend is left
// out unless --include-derived, --mirrored marks what the mirror found and never repeats a clip.
#include <nlohmann/json.hpp>
#include <set>

#include "tests/integration/daemon_harness.h"

namespace motiondb::testing {
namespace {

using nlohmann::json;

std::set<std::string> Ids(const json& similar) {
  std::set<std::string> out;
  for (const json& r : similar["results"]) out.insert(r["id"].get<std::string>());
  return out;
}

void CheckFiltersAndMirror(bool index) {
  MOTIONDB_REQUIRE_CORPUS();
  const fs::path corpus = CorpusDir();
  TempDir dir(index ? "similar_index" : "similar_exact");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  if (index) d.set_env("MOTIONDB_ANN_MIN_CLIPS", "1");
  ASSERT_TRUE(d.Start());
  CliResult up = RunCli(d.address(),
                        {"upload", "--recursive", "--tag", "set=b1",
                         (corpus / "labelled" / "bandai-namco-1").string()},
                        dir.path());
  ASSERT_EQ(up.exit_code, 0) << up.err;
  up = RunCli(d.address(), {"upload", "--recursive", (corpus / "variety").string()}, dir.path());
  ASSERT_EQ(up.exit_code, 0) << up.err;
  std::set<std::string> tagged;
  const json listed = RunJson(d, {"list", "--tag", "set=b1", "--limit", "1000"}, dir.path());
  for (const json& c : listed["clips"]) tagged.insert(c["id"].get<std::string>());
  ASSERT_EQ(tagged.size(), 90u);
  const std::string q = *tagged.begin();

  // --tag: --limit results, every one tagged.
  const json by_tag = RunJson(d, {"similar", q, "--limit", "20", "--tag", "set=b1"}, dir.path());
  ASSERT_EQ(by_tag["results"].size(), 20u) << by_tag.dump();
  for (const std::string& id : Ids(by_tag)) EXPECT_TRUE(tagged.count(id)) << id;
  const json none = RunJson(d, {"similar", q, "--tag", "set=nothing"}, dir.path());
  EXPECT_TRUE(none["results"].empty());
  CliResult bad = RunCli(d.address(), {"similar", q, "--tag", "novalue"}, dir.path());
  EXPECT_EQ(bad.exit_code, 2) << bad.err;

  // A stored blend of the query with another clip: left out unless --include-derived.
  const std::string other = *std::next(tagged.begin());
  const json blend = RunJson(d,
                             {"blend", q, other, "--cut-a", "30", "--cut-b", "10", "--store",
                              "blend-of-q", "-o", (dir.path() / "blend.bvh").string()},
                             dir.path());
  const std::string blend_id = blend["stored_id"];
  ASSERT_FALSE(blend_id.empty());
  const std::vector<std::string> wide = {"similar", q, "--limit", "1000", "--order", "distance"};
  EXPECT_FALSE(Ids(RunJson(d, wide, dir.path())).count(blend_id));
  std::vector<std::string> with = wide;
  with.push_back("--include-derived");
  EXPECT_TRUE(Ids(RunJson(d, with, dir.path())).count(blend_id));

  // --mirrored: each clip once, never the query, sorted by distance, the mirror's finds marked.
  const json plain = RunJson(d, {"similar", q, "--limit", "10", "--order", "distance"}, dir.path());
  for (const json& r : plain["results"]) EXPECT_FALSE(r["mirrored"].get<bool>());
  const json mirrored =
      RunJson(d, {"similar", q, "--limit", "10", "--order", "distance", "--mirrored"}, dir.path());
  ASSERT_EQ(mirrored["results"].size(), 10u);
  EXPECT_EQ(Ids(mirrored).size(), 10u);
  EXPECT_FALSE(Ids(mirrored).count(q));
  int found_by_mirror = 0;
  double last = 0;
  for (const json& r : mirrored["results"]) {
    found_by_mirror += r["mirrored"].get<bool>();
    EXPECT_GE(r["distance"].get<double>(), last);
    last = r["distance"].get<double>();
  }
  // Merging can only bring results nearer: the best is at most the plain best.
  EXPECT_LE(mirrored["results"][0]["distance"].get<double>(),
            plain["results"][0]["distance"].get<double>());
  std::printf("[ measured ] %s path: %d of 10 mirrored-search results found by the mirror\n",
              index ? "index" : "exact", found_by_mirror);
  // A rig without left/right joints cannot be mirrored.
  const json tiny = RunJson(d, {"list", "--limit", "1000"}, dir.path());
  std::string sides_free;
  for (const json& c : tiny["clips"]) {
    if (c["name"].get<std::string>().find("fairmotion_sinusoidal_4joint") != std::string::npos)
      sides_free = c["id"];
  }
  if (!sides_free.empty()) {
    CliResult no = RunCli(d.address(), {"similar", sides_free, "--mirrored"}, dir.path());
    EXPECT_NE(no.exit_code, 0);
    EXPECT_NE(no.err.find("INVALID_ARGUMENT"), std::string::npos) << no.err;
  }
  EXPECT_EQ(d.Stop(SIGTERM), 0) << d.LogText();
}

TEST(SimilarCommand, FiltersAndMirroredOnTheExactPath) { CheckFiltersAndMirror(false); }
TEST(SimilarCommand, FiltersAndMirroredOnTheCandidateIndex) { CheckFiltersAndMirror(true); }

}  // namespace
}  // namespace motiondb::testing
