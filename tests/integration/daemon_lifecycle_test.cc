// motiondbd as a process, without the corpus: start, health, CLI round trip on the hand-made
// fixtures, caps from flags, JSON logs, SIGTERM -> exit 0, restart on the same database.
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "motiondb/v1/motiondb.grpc.pb.h"
#include "tests/integration/daemon_harness.h"

namespace motiondb::testing {
namespace {

using nlohmann::json;

fs::path FixturePath(const std::string& name) { return TestDataDir() / "server" / name; }

std::vector<json> JsonLines(const std::string& text) {
  std::vector<json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) out.push_back(json::parse(line));
  }
  return out;
}

TEST(DaemonLifecycle, UploadRestartKeepsEverythingAndSigtermExitsZero) {
  TempDir dir("lifecycle");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start({"--log-format", "json"}));

  CliResult up = RunCli(d.address(),
                        {"--json", "upload", FixturePath("chain_walk.bvh").string(),
                         FixturePath("two_joint_other.bvh").string(), "--tag", "kind=fixture"},
                        dir.path());
  ASSERT_EQ(up.exit_code, 0) << up.err;
  auto lines = JsonLines(up.out);
  ASSERT_EQ(lines.size(), 2u) << up.out;
  EXPECT_EQ(lines[0]["status"], "created");
  EXPECT_EQ(lines[0]["name"], "chain_walk.bvh");
  const std::string walk_id = lines[0]["id"];

  CliResult list1 = RunCli(d.address(), {"list", "--json"}, dir.path());
  ASSERT_EQ(list1.exit_code, 0) << list1.err;
  const json before = json::parse(list1.out);
  ASSERT_EQ(before["clips"].size(), 2u);
  EXPECT_EQ(before["clips"][0]["tags"]["kind"], "fixture");

  EXPECT_EQ(d.Stop(SIGTERM), 0) << d.LogText();
  // The JSON log has one object per line: per call (method, code, latency) and lifecycle.
  bool saw_upload = false, saw_stopped = false;
  for (const json& l : JsonLines(d.LogText())) {
    // Two files in one `motiondb upload` go as one UploadClips (batch) call.
    if (l.value("event", "") == "call" && l.value("method", "") == "UploadClips") {
      saw_upload = true;
      EXPECT_EQ(l["code"], "OK");
      EXPECT_TRUE(l["latency_ms"].is_number());
      EXPECT_TRUE(l["id"].is_string());
    }
    if (l.value("event", "") == "stopped") saw_stopped = true;
  }
  EXPECT_TRUE(saw_upload) << d.LogText();
  EXPECT_TRUE(saw_stopped) << d.LogText();

  ASSERT_TRUE(d.Start());
  CliResult list2 = RunCli(d.address(), {"list", "--json"}, dir.path());
  ASSERT_EQ(list2.exit_code, 0) << list2.err;
  EXPECT_EQ(json::parse(list2.out), before);
  const fs::path out = dir.path() / "walk.bvh";
  CliResult dl = RunCli(d.address(), {"download", walk_id, "-o", out.string()}, dir.path());
  ASSERT_EQ(dl.exit_code, 0) << dl.err;
  EXPECT_EQ(ReadFile(out), ReadFile(FixturePath("chain_walk.bvh")));
  EXPECT_EQ(d.Stop(SIGINT), 0);
}

TEST(DaemonLifecycle, BadUploadIsInvalidArgumentWithLineAndColumn) {
  TempDir dir("bad");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start());
  CliResult up = RunCli(d.address(),
                        {"upload", "--json", FixturePath("bad_channel.bvh").string(),
                         FixturePath("chain_walk.bvh").string()},
                        dir.path());
  EXPECT_EQ(up.exit_code, 1);  // one failed, the other went on
  auto lines = JsonLines(up.out);
  ASSERT_EQ(lines.size(), 2u) << up.out;
  EXPECT_EQ(lines[0]["status"], "error");
  const std::string error = lines[0]["error"];
  EXPECT_TRUE(std::regex_search(error, std::regex("^INVALID_ARGUMENT: 9:\\d+: "))) << error;
  EXPECT_EQ(lines[1]["status"], "created");

  // Human mode: the failure goes to stderr naming the file, the summary to stdout.
  CliResult human =
      RunCli(d.address(), {"upload", FixturePath("bad_channel.bvh").string()}, dir.path());
  EXPECT_EQ(human.exit_code, 1);
  EXPECT_NE(human.err.find("bad_channel.bvh: error: INVALID_ARGUMENT: 9:"), std::string::npos)
      << human.err;
  EXPECT_NE(human.out.find("1 failed"), std::string::npos) << human.out;

  CliResult stats = RunCli(d.address(), {"stats", "--json"}, dir.path());
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_EQ(json::parse(stats.out)["clips"], 1);

  // A single-RPC command's error: "error: CODE: message" and exit 2 for bad input.
  CliResult show = RunCli(d.address(), {"show", std::string(64, 'f')}, dir.path());
  EXPECT_EQ(show.exit_code, 2);
  EXPECT_EQ(show.err.rfind("error: NOT_FOUND: ", 0), 0u) << show.err;
  CliResult unknown = RunCli(d.address(), {"show", "nope"}, dir.path());
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_EQ(unknown.err.rfind("error: NOT_FOUND: id: no clip has the name or id prefix", 0), 0u)
      << unknown.err;
  CliResult malformed = RunCli(d.address(), {"show", ""}, dir.path());
  EXPECT_EQ(malformed.exit_code, 2);
  EXPECT_EQ(malformed.err.rfind("error: INVALID_ARGUMENT: ", 0), 0u) << malformed.err;
  EXPECT_EQ(d.Stop(), 0);
}

// The help names each setting's environment variable as the daemon reads it: MOTIONDB_ and
// the key in upper case (MOTIONDB_TOKENS_FILE; MOTIONDB_tokens_file is not read, and following
// such a help once turned authentication off). The variable named for log_format is then
// shown to take effect.
// A spool folder the daemon cannot write is said at start, not found at the first large
// upload; a writable one is not mentioned.
TEST(DaemonLifecycle, AnUnwritableSpoolFolderIsWarnedAboutAtStart) {
  TempDir dir("spool_dir");
  for (bool writable : {true, false}) {
    Daemon d(dir.path() / "db.sqlite", dir.path() / (writable ? "ok.log" : "bad.log"));
    const fs::path spool = writable ? dir.path() : dir.path() / "missing";
    ASSERT_TRUE(d.Start({"--upload-spool-dir", spool.string()}));
    EXPECT_EQ(d.LogText().find("upload_spool_dir_unwritable") != std::string::npos, !writable)
        << d.LogText();
    EXPECT_EQ(d.Stop(), 0);
  }
}

TEST(DaemonLifecycle, HelpNamesTheEnvironmentVariablesThatAreRead) {
  TempDir dir("help");
  const std::string out_file = (dir.path() / "help.txt").string();
  const std::string cmd =
      ShellQuote((BinDir() / "motiondbd").string()) + " --help >" + ShellQuote(out_file) + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string help = ReadFile(out_file);
  const std::regex env_re("MOTIONDB_[A-Za-z_]+");
  int named = 0;
  for (auto it = std::sregex_iterator(help.begin(), help.end(), env_re);
       it != std::sregex_iterator(); ++it) {
    const std::string name = it->str();
    ++named;
    for (char c : name) {
      EXPECT_FALSE(c >= 'a' && c <= 'z') << name << " is not read (only upper case is)";
    }
  }
  EXPECT_GE(named, 19) << help;
  for (const char* name : {"MOTIONDB_TOKENS_FILE", "MOTIONDB_LISTEN", "MOTIONDB_MAX_CLIP_BYTES",
                           "MOTIONDB_INSECURE", "MOTIONDB_UPLOAD_IDLE_TIMEOUT_SECONDS"}) {
    EXPECT_NE(help.find(name), std::string::npos) << name << "\n" << help;
  }
  // The name the help gives is the one read.
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  d.set_env("MOTIONDB_LOG_FORMAT", "json");
  ASSERT_TRUE(d.Start());
  EXPECT_NE(d.LogText().find("{\""), std::string::npos) << d.LogText();
  EXPECT_EQ(d.Stop(), 0);
}

TEST(DaemonLifecycle, UnreachableServerIsExitOne) {
  TempDir dir("unreachable");
  // Port 1 on loopback: nothing listens there.
  CliResult r = RunCli("127.0.0.1:1", {"stats"}, dir.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err.rfind("error: UNAVAILABLE: ", 0), 0u) << r.err;
}

// A file named on the command line that cannot be read is bad input: exit 2 and the operating
// system's reason, for every command that takes a file, before anything reaches the server.
TEST(DaemonLifecycle, UnreadableInputFileIsExitTwoWithTheSystemsReason) {
  TempDir dir("unreadable_input");
  const std::string missing = (dir.path() / "missing.bvh").string();
  const std::string folder = dir.path().string();
  const std::vector<std::vector<std::string>> commands = {
      {"upload", missing},
      {"similar", "--file", missing},
      {"analyze", missing},
      {"blend", "--local", missing, missing, "--cut-a", "1", "--cut-b", "1", "-o",
       (dir.path() / "out.bvh").string()},
      {"plot", "energy", missing, "-o", (dir.path() / "out.png").string()},
  };
  // Port 1: nothing listens, so a command that tried the server would fail another way.
  for (const auto& args : commands) {
    CliResult r = RunCli("127.0.0.1:1", args, dir.path());
    EXPECT_EQ(r.exit_code, 2) << args[0] << ": " << r.err;
    EXPECT_NE(r.err.find("missing.bvh: No such file or directory"), std::string::npos)
        << args[0] << ": " << r.err;
  }
  CliResult similar_folder = RunCli("127.0.0.1:1", {"similar", "--file", folder}, dir.path());
  EXPECT_EQ(similar_folder.exit_code, 2) << similar_folder.err;
  EXPECT_NE(similar_folder.err.find(folder + ": Is a directory"), std::string::npos)
      << similar_folder.err;
}

// A synthetic clip far past gRPC's default 4 MB message size goes up in 1 MiB chunks and comes
// back byte for byte; past --max-clip-bytes the upload is RESOURCE_EXHAUSTED.
TEST(DaemonLifecycle, FiftyMegabyteClipStreamsThroughAndCapsApply) {
  std::string bvh =
      "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition "
      "Zrotation Xrotation Yrotation\n";
  const int joints = 20;
  for (int j = 1; j < joints; ++j) {
    bvh += "  JOINT J" + std::to_string(j) +
           "\n  {\n    OFFSET 0 1 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n";
  }
  bvh += "    End Site\n    {\n      OFFSET 0 1 0\n    }\n";
  for (int j = 1; j < joints; ++j) bvh += "  }\n";
  bvh += "}\nMOTION\n";
  std::string rows;
  int frames = 0;
  while (rows.size() < (50u << 20)) {
    std::string row;
    for (int c = 0; c < 6 + 3 * (joints - 1); ++c) {
      row += std::to_string(((frames * 7 + c * 13) % 3600) / 10.0 - 180.0) + " ";
    }
    row.back() = '\n';
    rows += row;
    ++frames;
  }
  bvh += "Frames: " + std::to_string(frames) + "\nFrame Time: 0.0333333\n" + rows;
  ASSERT_GT(bvh.size(), 50u << 20);

  TempDir dir("large");
  const fs::path file = dir.path() / "large.bvh";
  {
    std::ofstream out(file, std::ios::binary);
    out << bvh;
  }
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start());
  const auto t0 = std::chrono::steady_clock::now();
  CliResult up = RunCli(d.address(), {"upload", "--json", file.string()}, dir.path());
  const double upload_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(up.exit_code, 0) << up.err << up.out;
  auto line = json::parse(up.out);
  ASSERT_EQ(line["status"], "created") << up.out;
  const fs::path back = dir.path() / "back.bvh";
  CliResult dl = RunCli(d.address(), {"download", line["id"], "-o", back.string()}, dir.path());
  ASSERT_EQ(dl.exit_code, 0) << dl.err;
  EXPECT_TRUE(ReadFile(back) == bvh);
  std::printf("[ measured ] %zu-byte clip (%d frames) uploaded in %.2f s\n", bvh.size(), frames,
              upload_s);
  EXPECT_EQ(d.Stop(), 0);

  TempDir dir2("capped");
  Daemon capped(dir2.path() / "db.sqlite", dir2.path() / "daemon.log");
  ASSERT_TRUE(capped.Start({"--max-clip-bytes", "1000000"}));
  CliResult over = RunCli(capped.address(), {"upload", "--json", file.string()}, dir2.path());
  EXPECT_EQ(over.exit_code, 1);
  auto o = json::parse(over.out);
  EXPECT_EQ(o["status"], "error");
  EXPECT_EQ(o["error"].get<std::string>().rfind("RESOURCE_EXHAUSTED: ", 0), 0u) << over.out;
  EXPECT_EQ(capped.Stop(), 0);
}

}  // namespace
}  // namespace motiondb::testing
