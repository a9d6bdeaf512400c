// motiondb blend --plain-cut through a real daemon and with --local, on the server fixtures:
// the output is the engine's plain cut (engine/blend.h, PlainCut), the report the blend's, and
// --store keeps the plain cut with provenance "plain_cut".
#include <nlohmann/json.hpp>

#include "engine/blend.h"
#include "engine/bvh_reader.h"
#include "engine/bvh_writer.h"
#include "tests/integration/daemon_harness.h"

namespace motiondb::testing {
namespace {

using nlohmann::json;

std::vector<std::string> Args(std::vector<std::string> head, std::vector<std::string> tail) {
  head.insert(head.end(), tail.begin(), tail.end());
  return head;
}

TEST(BlendCommand, PlainCutIsTheEnginesThroughTheServerAndLocally) {
  TempDir dir("blend_plain_cut");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start());
  const fs::path walk = TestDataDir() / "server/chain_walk.bvh";
  const fs::path sway = TestDataDir() / "server/chain_sway.bvh";
  for (const fs::path& p : {walk, sway}) {
    CliResult up = RunCli(d.address(), {"upload", p.string()}, dir.path());
    ASSERT_EQ(up.exit_code, 0) << up.err;
  }
  auto a = ReadBvhFile(walk);
  auto b = ReadBvhFile(sway);
  ASSERT_TRUE(a.ok() && b.ok());
  BlendOptions options;
  options.cut_a = 6;
  options.cut_b = 4;
  options.before = 2;
  options.after = 3;
  auto engine_cut = PlainCut(*a, *b, options);
  ASSERT_TRUE(engine_cut.ok()) << engine_cut.status().ToString();
  const std::string want = WriteBvh(*engine_cut);

  const std::vector<std::string> cut = {"--cut-a",  "6", "--cut-b", "4",
                                        "--before", "2", "--after", "3"};
  const std::vector<std::string> remote = {"blend", "chain_walk.bvh", "chain_sway.bvh"};
  const std::vector<std::string> local = {"blend", "--local", walk.string(), sway.string()};
  const fs::path blend_out = dir.path() / "blend.bvh", remote_out = dir.path() / "remote.bvh",
                 local_out = dir.path() / "local.bvh";
  json blended = RunJson(d, Args(Args(remote, cut), {"-o", blend_out.string()}), dir.path());
  json remote_cut =
      RunJson(d, Args(Args(remote, cut), {"--plain-cut", "-o", remote_out.string()}), dir.path());
  json local_cut =
      RunJson(d, Args(Args(local, cut), {"--plain-cut", "-o", local_out.string()}), dir.path());
  EXPECT_EQ(ReadFile(remote_out), want);
  EXPECT_EQ(ReadFile(local_out), want);
  EXPECT_NE(ReadFile(blend_out), want);
  EXPECT_EQ(remote_cut["plain_cut"], true);
  EXPECT_EQ(local_cut["plain_cut"], true);
  EXPECT_EQ(blended["plain_cut"], false);
  EXPECT_EQ(remote_cut["frames"], 6 + (12 - 4));
  // The figures are the blend's.
  EXPECT_EQ(remote_cut["quality"], blended["quality"]);
  EXPECT_EQ(remote_cut["t2"], blended["t2"]);
  EXPECT_EQ(local_cut["quality"]["cut_peak"], blended["quality"]["cut_peak"]);

  CliResult human = RunCli(
      d.address(), Args(Args(remote, cut), {"--plain-cut", "-o", remote_out.string()}), dir.path());
  ASSERT_EQ(human.exit_code, 0) << human.err;
  EXPECT_NE(human.out.find("output: the plain cut, 14 frames"), std::string::npos) << human.out;

  // --store keeps the plain cut under the server's name for it.
  json stored = RunJson(d, Args(Args(remote, cut), {"--plain-cut", "--store", ""}), dir.path());
  const std::string id = stored["stored_id"];
  ASSERT_FALSE(id.empty());
  json shown = RunJson(d, {"show", id}, dir.path());
  EXPECT_EQ(shown["clip"]["name"], "cut(chain_walk.bvh,chain_sway.bvh)");
  EXPECT_EQ(shown["clip"]["provenance"]["operation"], "plain_cut");
  const fs::path downloaded = dir.path() / "stored.bvh";
  CliResult dl = RunCli(d.address(), {"download", id, "-o", downloaded.string()}, dir.path());
  ASSERT_EQ(dl.exit_code, 0) << dl.err;
  EXPECT_EQ(ReadFile(downloaded), want);
}

}  // namespace
}  // namespace motiondb::testing
