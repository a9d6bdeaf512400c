// Prometheus metrics (server/metrics*.cc) on a real motiondbd with --metrics-listen: a few CLI
// calls, then a scrape of GET /metrics over HTTP. The counts must match the calls made and the
// daemon's own JSON call log, line for line; the histogram must be consistent; the gauges must
// match GetStats.
#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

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
    if (!line.empty() && line.front() == '{') out.push_back(json::parse(line));
  }
  return out;
}

// "series{labels}" -> value, for every sample line of the text exposition format.
std::map<std::string, double> ParseExposition(const std::string& text) {
  std::map<std::string, double> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::size_t space = line.rfind(' ');
    EXPECT_NE(space, std::string::npos) << line;
    const std::string value = line.substr(space + 1);
    out[line.substr(0, space)] = value == "+Inf" ? INFINITY : std::stod(value);
  }
  return out;
}

std::string Scrape(const std::string& host, int port, const std::string& path, int* status) {
  httplib::Client client(host, port);
  client.set_connection_timeout(5);
  auto res = client.Get(path.c_str());
  if (!res) {
    *status = -1;
    return "";
  }
  *status = res->status;
  return res->body;
}

TEST(Metrics, ScrapeCountsMatchTheCallsMade) {
  TempDir dir("metrics");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start({"--log-format", "json", "--metrics-listen", "127.0.0.1:0"}));

  // The metrics address is logged as event metrics_listening.
  std::string host;
  int port = 0;
  for (const json& l : JsonLines(d.LogText())) {
    if (l.value("event", "") != "metrics_listening") continue;
    const std::string address = l["address"];
    host = address.substr(0, address.rfind(':'));
    port = std::stoi(address.substr(address.rfind(':') + 1));
  }
  ASSERT_GT(port, 0) << d.LogText();

  int status = 0;
  auto before = ParseExposition(Scrape(host, port, "/metrics", &status));
  ASSERT_EQ(status, 200);
  EXPECT_EQ(before["motiondb_clips"], 0);
  EXPECT_EQ(before.count("motiondb_build_info{version=\"" MOTIONDB_VERSION "\"}"), 1u);
  EXPECT_EQ(before["motiondb_build_info{version=\"" MOTIONDB_VERSION "\"}"], 1);

  // Two good uploads, one bad, a missing clip, a list and stats.
  CliResult r = RunCli(d.address(),
                       {"upload", FixturePath("chain_walk.bvh").string(),
                        FixturePath("two_joint_other.bvh").string()},
                       dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli(d.address(), {"upload", FixturePath("bad_channel.bvh").string()}, dir.path());
  EXPECT_NE(r.exit_code, 0);
  r = RunCli(d.address(), {"show", std::string(64, '0')}, dir.path());
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli(d.address(), {"list"}, dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = RunCli(d.address(), {"--json", "stats"}, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json stats = json::parse(r.out);

  const std::string text = Scrape(host, port, "/metrics", &status);
  ASSERT_EQ(status, 200);
  auto m = ParseExposition(text);
  const auto req = [&](const std::string& method, const std::string& code) {
    return m["motiondb_requests_total{method=\"" + method + "\",code=\"" + code + "\"}"];
  };
  // Two files in one `motiondb upload` go as one UploadClips call; one file as UploadClip.
  EXPECT_EQ(req("UploadClips", "OK"), 1) << text;
  EXPECT_EQ(req("UploadClip", "INVALID_ARGUMENT"), 1) << text;
  EXPECT_EQ(req("GetClip", "NOT_FOUND"), 1) << text;
  EXPECT_EQ(m["motiondb_request_errors_total{method=\"UploadClip\",code=\"INVALID_ARGUMENT\"}"], 1);
  EXPECT_EQ(m["motiondb_request_errors_total{method=\"GetClip\",code=\"NOT_FOUND\"}"], 1);
  EXPECT_EQ(m.count("motiondb_request_errors_total{method=\"UploadClip\",code=\"OK\"}"), 0u);
  EXPECT_GE(req("ListClips", "OK"), 1);
  EXPECT_GE(req("GetStats", "OK"), 1);

  // Every call the daemon logged is counted, and nothing else (the stats call is logged after
  // its reply; the scrape came later).
  std::map<std::pair<std::string, std::string>, int> logged;
  for (const json& l : JsonLines(d.LogText())) {
    if (l.value("event", "") == "call") ++logged[{l["method"], l["code"]}];
  }
  double total_metrics = 0;
  for (const auto& [series, v] : m) {
    if (series.rfind("motiondb_requests_total{", 0) == 0) total_metrics += v;
  }
  int total_logged = 0;
  for (const auto& [key, n] : logged) {
    EXPECT_EQ(req(key.first, key.second), n) << key.first << " " << key.second;
    total_logged += n;
  }
  EXPECT_EQ(total_metrics, total_logged);

  // Histograms: cumulative buckets, +Inf = _count = the method's calls.
  for (const std::string method : {"UploadClip", "GetClip", "ListClips", "GetStats"}) {
    SCOPED_TRACE(method);
    const std::string base = "motiondb_request_duration_seconds";
    const std::string lbl = "{method=\"" + method + "\"";
    double calls = 0;
    for (const auto& [key, n] : logged) calls += key.first == method ? n : 0;
    EXPECT_EQ(m[base + "_count" + lbl + "}"], calls);
    EXPECT_EQ(m[base + "_bucket" + lbl + ",le=\"+Inf\"}"], calls);
    EXPECT_GT(m[base + "_sum" + lbl + "}"], 0);
    double prev = 0;
    for (const std::string le : {"0.0005", "0.001", "0.01", "0.1", "1", "10"}) {
      const std::string key = base + "_bucket" + lbl + ",le=\"" + le + "\"}";
      ASSERT_EQ(m.count(key), 1u) << key << "\n" << text;
      EXPECT_GE(m[key], prev);
      prev = m[key];
    }
    EXPECT_LE(prev, calls);
  }

  EXPECT_EQ(m["motiondb_clips"], 2);
  EXPECT_EQ(m["motiondb_clips"], stats["clips"].get<double>());
  EXPECT_EQ(m["motiondb_database_size_bytes"], stats["database_bytes"].get<double>());
  EXPECT_GT(m["motiondb_database_size_bytes"], 0);
  EXPECT_GT(m["motiondb_uptime_seconds"], 0);
  EXPECT_EQ(m["motiondb_scrape_errors_total"], 0);
  EXPECT_NE(text.find("# TYPE motiondb_request_duration_seconds histogram"), std::string::npos);

  Scrape(host, port, "/other", &status);
  EXPECT_EQ(status, 404);
  EXPECT_EQ(d.Stop(SIGTERM), 0) << d.LogText();
}

TEST(Metrics, OffByDefaultAndABadAddressIsRefused) {
  TempDir dir("metrics_off");
  {
    Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
    ASSERT_TRUE(d.Start({"--log-format", "json"}));
    EXPECT_EQ(d.LogText().find("metrics_listening"), std::string::npos);
    EXPECT_EQ(d.Stop(SIGTERM), 0);
  }
  // A port already taken (a socket this test holds) makes the start fail loudly.
  const int sock = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(sock, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  ASSERT_EQ(::bind(sock, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(sock, 1), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(sock, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const std::string taken = "127.0.0.1:" + std::to_string(ntohs(addr.sin_port));
  const std::string bin = (BinDir() / "motiondbd").string();
  const std::string cmd = ShellQuote(bin) + " --listen 127.0.0.1:0 --db " +
                          ShellQuote((dir.path() / "db2.sqlite").string()) + " --metrics-listen " +
                          taken + " 2>" + ShellQuote((dir.path() / "second.log").string());
  const int rc = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 1) << rc;
  EXPECT_NE(ReadFile(dir.path() / "second.log").find("metrics_listen: cannot bind"),
            std::string::npos)
      << ReadFile(dir.path() / "second.log");
  ::close(sock);
}

}  // namespace
}  // namespace motiondb::testing
