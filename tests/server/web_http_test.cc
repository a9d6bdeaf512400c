// GetPoses (server/poses_handler.cc) and the web viewer's HTTP edge (server/web_http.cc) in
// process: a real Daemon with web_listen on loopback, called over gRPC and over HTTP.
#include "server/web_http.h"

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <spdlog/sinks/ostream_sink.h>
#include <zlib.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/bvh_reader.h"
#include "engine/kinematics.h"
#include "server/server.h"
#include "tests/integration/security_support.h"
#include "tests/test_support.h"

namespace motiondb::server {
namespace {

namespace fs = std::filesystem;
using ::motiondb::testing::ReadFile;
using ::motiondb::testing::TestDataDir;

std::string Fixture(const std::string& name) { return ReadFile(TestDataDir() / "server" / name); }

class WebHttpTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("motiondb_web_http_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    daemon_.reset();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  Result<std::unique_ptr<Daemon>> Start(ServerConfig config) {
    config.listen = "127.0.0.1:0";
    config.db = (dir_ / "db.sqlite").string();
    if (config.web_root.empty()) config.web_root = (TestDataDir() / ".." / ".." / "web").string();
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(log_lines_);
    log_ = std::make_unique<Log>(std::make_shared<spdlog::logger>("test", sink), false);
    return Daemon::Start(config, *log_);
  }

  void StartWeb() {
    ServerConfig config;
    config.web_listen = "127.0.0.1:0";
    auto d = Start(config);
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    daemon_ = std::move(d).value();
    ASSERT_GT(daemon_->web_port(), 0);
    stub_ = v1::MotionDb::NewStub(grpc::CreateChannel(
        "127.0.0.1:" + std::to_string(daemon_->port()), grpc::InsecureChannelCredentials()));
    http_ = std::make_unique<httplib::Client>("127.0.0.1", daemon_->web_port());
  }

  std::string Upload(const std::string& name, const std::string& bytes) {
    grpc::ClientContext ctx;
    v1::UploadClipResponse resp;
    auto w = stub_->UploadClip(&ctx, &resp);
    v1::UploadClipRequest m;
    m.mutable_header()->set_name(name);
    w->Write(m);
    m.set_chunk(bytes);
    w->Write(m);
    w->WritesDone();
    EXPECT_TRUE(w->Finish().ok());
    return resp.id();
  }

  fs::path dir_;
  std::ostringstream log_lines_;
  std::unique_ptr<Log> log_;
  std::unique_ptr<Daemon> daemon_;
  std::unique_ptr<v1::MotionDb::Stub> stub_;
  std::unique_ptr<httplib::Client> http_;
};

float FloatAt(const std::string& bytes, std::size_t index) {
  float f;
  std::memcpy(&f, bytes.data() + index * sizeof f, sizeof f);
  return f;
}

TEST_F(WebHttpTest, GetPosesAnswersTheEnginesWorldPositions) {
  StartWeb();
  const std::string bvh = Fixture("chain_walk.bvh");
  const std::string id = Upload("walk", bvh);
  auto clip = ReadBvh(bvh, {});
  ASSERT_TRUE(clip.ok());
  grpc::ClientContext ctx;
  v1::GetPosesRequest req;
  req.set_clip_id(id);
  req.set_first_frame(1);
  req.set_stride(2);
  req.add_channels(0);
  v1::GetPosesResponse resp;
  ASSERT_TRUE(stub_->GetPoses(&ctx, req, &resp).ok());
  const int frames = clip->motion.frames;
  const int points = resp.joint_count() + resp.end_site_count();
  EXPECT_EQ(resp.total_frames(), frames);
  EXPECT_EQ(resp.frame_count(), (frames - 2) / 2 + 1);
  EXPECT_EQ(resp.joint_count(), static_cast<int>(clip->skeleton.joints.size()));
  EXPECT_EQ(resp.parents_size(), points);
  ASSERT_EQ(resp.positions().size(), 12u * resp.frame_count() * points);
  ASSERT_EQ(resp.channel_values_size(), resp.frame_count());
  for (int i = 0; i < resp.frame_count(); ++i) {
    const int f = 1 + 2 * i;
    const WorldPose pose = ComputeWorldPose(*clip, f);
    for (int j = 0; j < resp.joint_count(); ++j) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_FLOAT_EQ(FloatAt(resp.positions(), (i * points + j) * 3 + k),
                        static_cast<float>(pose.joint_positions[j][k]));
      }
    }
    for (std::size_t e = 0; e < pose.end_site_positions.size(); ++e) {
      EXPECT_FLOAT_EQ(FloatAt(resp.positions(), (i * points + resp.joint_count() + e) * 3 + 1),
                      static_cast<float>(pose.end_site_positions[e][1]));
    }
    EXPECT_FLOAT_EQ(resp.channel_values(i), static_cast<float>(clip->motion.at(f, 0)));
  }
  EXPECT_EQ(resp.root_joint(), MovingRootJoint(*clip));
}

TEST_F(WebHttpTest, GetPosesValidityMatrix) {
  StartWeb();
  const std::string id = Upload("walk", Fixture("chain_walk.bvh"));
  const auto call = [&](auto edit) {
    grpc::ClientContext ctx;
    v1::GetPosesRequest req;
    req.set_clip_id(id);
    edit(req);
    v1::GetPosesResponse resp;
    return stub_->GetPoses(&ctx, req, &resp);
  };
  using R = v1::GetPosesRequest;
  EXPECT_EQ(call([](R& r) { r.clear_clip_id(); }).error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(call([](R& r) { r.set_first_frame(-1); }).error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(call([](R& r) { r.set_first_frame(1 << 30); }).error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(call([](R& r) { r.set_frame_count(-1); }).error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(call([](R& r) { r.set_stride(-2); }).error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(call([](R& r) { r.add_channels(100000); }).error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(call([](R& r) { r.set_clip_id(std::string(64, 'a')); }).error_code(), grpc::NOT_FOUND);
  const grpc::Status bad = call([](R& r) { r.set_bvh("HIERARCHY\nROOT"); });
  EXPECT_EQ(bad.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_NE(bad.error_message().find("bvh: 2:"), std::string::npos) << bad.error_message();
  EXPECT_TRUE(call([](R& r) { r.set_frame_count(1); }).ok());
}

TEST_F(WebHttpTest, ServesThePagesAndThree) {
  StartWeb();
  auto index = http_->Get("/");
  ASSERT_TRUE(index);
  EXPECT_EQ(index->status, 200);
  EXPECT_NE(index->body.find("js/app.js"), std::string::npos);
  EXPECT_NE(index->get_header_value("Content-Security-Policy").find("default-src 'self'"),
            std::string::npos);
  auto app = http_->Get("/js/app.js");
  ASSERT_TRUE(app);
  EXPECT_EQ(app->status, 200);
  EXPECT_EQ(app->get_header_value("Content-Type"), "text/javascript");
  if (fs::exists("/usr/share/javascript/three/build/three.module.js")) {
    auto three = http_->Get("/three/build/three.module.js");
    ASSERT_TRUE(three);
    EXPECT_EQ(three->status, 200);
  }
  auto escape = http_->Get("/../../etc/passwd");
  ASSERT_TRUE(escape);
  EXPECT_NE(escape->status, 200);
}

// The inflated bytes of a gzip body, or "" when they are not gzip.
std::string Gunzip(const std::string& gz) {
  z_stream z{};
  if (inflateInit2(&z, 15 + 16) != Z_OK) return "";
  std::string out;
  char buf[1 << 16];
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(gz.data()));
  z.avail_in = static_cast<uInt>(gz.size());
  int rc = Z_OK;
  while (rc == Z_OK) {
    z.next_out = reinterpret_cast<Bytef*>(buf);
    z.avail_out = sizeof buf;
    rc = inflate(&z, Z_NO_FLUSH);
    out.append(buf, sizeof buf - z.avail_out);
  }
  inflateEnd(&z);
  return rc == Z_STREAM_END ? out : "";
}

// Files carry an ETag and a revalidation with it is answered 304 without the bytes; a browser
// that accepts gzip gets gzip (never brotli, which httplib would make on every request at its
// slowest quality); JSON answers are gzipped the same way.
TEST_F(WebHttpTest, FilesAreRevalidatedAndSentGzipped) {
  StartWeb();
  http_->set_decompress(false);  // the bytes as sent
  const std::string app = ReadFile(TestDataDir() / ".." / ".." / "web" / "js" / "app.js");
  auto plain = http_->Get("/js/app.js");
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->status, 200);
  EXPECT_EQ(plain->body, app);
  EXPECT_FALSE(plain->has_header("Content-Encoding"));
  EXPECT_EQ(plain->get_header_value_count("Content-Type"), 1u);
  EXPECT_EQ(plain->get_header_value("Content-Type"), "text/javascript");
  const std::string etag = plain->get_header_value("ETag");
  ASSERT_FALSE(etag.empty());

  auto again = http_->Get("/js/app.js", {{"If-None-Match", etag}});
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 304);
  EXPECT_TRUE(again->body.empty());
  auto stale = http_->Get("/js/app.js", {{"If-None-Match", "\"0-0\""}});
  ASSERT_TRUE(stale);
  EXPECT_EQ(stale->status, 200);
  EXPECT_EQ(stale->body, app);

  for (int i = 0; i < 2; ++i) {  // made once, then served from the cache
    auto zipped = http_->Get("/js/app.js", {{"Accept-Encoding", "gzip, deflate, br"}});
    ASSERT_TRUE(zipped);
    EXPECT_EQ(zipped->status, 200);
    EXPECT_EQ(zipped->get_header_value("Content-Encoding"), "gzip");
    EXPECT_EQ(zipped->get_header_value("ETag"), etag);
    EXPECT_LT(zipped->body.size(), app.size());
    EXPECT_EQ(Gunzip(zipped->body), app);
  }

  const std::string id = Upload("walk", Fixture("chain_walk.bvh"));
  auto json =
      http_->Post("/api/v1/GetClip", {{"Accept-Encoding", "gzip, deflate, br"}},
                  "{\"id\": \"" + id + "\", \"include_signature\": true}", "application/json");
  ASSERT_TRUE(json);
  ASSERT_EQ(json->status, 200);
  EXPECT_EQ(json->get_header_value("Content-Encoding"), "gzip");
  EXPECT_EQ(nlohmann::json::parse(Gunzip(json->body))["clip"]["id"], id);
}

TEST_F(WebHttpTest, JsonCallsAreTheGrpcMethods) {
  StartWeb();
  const std::string id = Upload("walk", Fixture("chain_walk.bvh"));
  auto list = http_->Post("/api/v1/ListClips", R"({"page_size": 10, "include_total": true})",
                          "application/json");
  ASSERT_TRUE(list);
  ASSERT_EQ(list->status, 200) << list->body;
  const auto j = nlohmann::json::parse(list->body);
  ASSERT_EQ(j["clips"].size(), 1u);
  EXPECT_EQ(j["clips"][0]["id"], id);
  EXPECT_EQ(j["clips"][0]["name"], "walk");
  EXPECT_EQ(j["total_clips"], "1");  // proto3 JSON writes 64-bit integers as strings
  auto uncounted = http_->Post("/api/v1/ListClips", R"({"page_size": 10})", "application/json");
  ASSERT_TRUE(uncounted);
  EXPECT_EQ(nlohmann::json::parse(uncounted->body)["total_clips"], "0") << "counted only if asked";

  auto missing = http_->Post("/api/v1/GetClip", "{\"id\": \"" + std::string(64, 'a') + "\"}",
                             "application/json");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  EXPECT_EQ(nlohmann::json::parse(missing->body)["code_name"], "NOT_FOUND");

  auto typo = http_->Post("/api/v1/ListClips", R"({"page_sise": 10})", "application/json");
  ASSERT_TRUE(typo);
  EXPECT_EQ(typo->status, 400);

  auto unknown = http_->Post("/api/v1/Analyze", "{}", "application/json");
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->status, 404);

  // GetPoses: u32 length, JSON, float32 positions equal to the gRPC answer's bytes.
  auto poses =
      http_->Post("/api/v1/GetPoses", R"({"clip_id": ")" + id + R"("})", "application/json");
  ASSERT_TRUE(poses);
  ASSERT_EQ(poses->status, 200) << poses->body;
  std::uint32_t n = 0;
  std::memcpy(&n, poses->body.data(), 4);
  ASSERT_EQ(n % 4, 0u);
  const auto meta = nlohmann::json::parse(poses->body.substr(4, n));
  grpc::ClientContext ctx;
  v1::GetPosesRequest req;
  req.set_clip_id(id);
  v1::GetPosesResponse direct;
  ASSERT_TRUE(stub_->GetPoses(&ctx, req, &direct).ok());
  EXPECT_EQ(meta["frame_count"], direct.frame_count());
  EXPECT_EQ(poses->body.substr(4 + n), direct.positions());

  // UploadClip: a bad file's LINE:COL reaches the page; DownloadClip returns the bytes.
  auto bad =
      http_->Post("/api/v1/UploadClip?name=bad.bvh", "HIERARCHY\nROOT", "application/octet-stream");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_NE(nlohmann::json::parse(bad->body)["message"].get<std::string>().find("2:"),
            std::string::npos);
  const std::string sway = Fixture("chain_sway.bvh");
  auto up = http_->Post("/api/v1/UploadClip?name=sway.bvh&tag=set%3Dweb", sway,
                        "application/octet-stream");
  ASSERT_TRUE(up);
  ASSERT_EQ(up->status, 200) << up->body;
  const auto stored = nlohmann::json::parse(up->body);
  EXPECT_EQ(stored["clip"]["tags"]["set"], "web");
  auto down = http_->Get("/api/v1/DownloadClip?id=" + stored["id"].get<std::string>());
  ASSERT_TRUE(down);
  EXPECT_EQ(down->status, 200);
  EXPECT_EQ(down->body, sway);
  EXPECT_NE(down->get_header_value("Content-Disposition").find("sway.bvh"), std::string::npos);

  // Blend with plain_cut (the blend page's plain cut): the JSON field reaches the handler.
  const std::string sway_id = stored["id"].get<std::string>();
  v1::BlendRequest blend;
  blend.set_clip_a_id(id);
  blend.set_clip_b_id(sway_id);
  blend.set_cut_a(6);
  blend.set_cut_b(4);
  blend.set_before(2);
  blend.set_after(3);
  blend.set_plain_cut(true);
  std::string blend_json;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(blend, &blend_json).ok());
  auto over_http = http_->Post("/api/v1/Blend", blend_json, "application/json");
  ASSERT_TRUE(over_http);
  ASSERT_EQ(over_http->status, 200) << over_http->body;
  grpc::ClientContext blend_ctx;
  v1::BlendResponse direct_cut;
  ASSERT_TRUE(stub_->Blend(&blend_ctx, blend, &direct_cut).ok());
  std::string direct_json;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(direct_cut, &direct_json).ok());
  EXPECT_EQ(nlohmann::json::parse(over_http->body)["bvh"],
            nlohmann::json::parse(direct_json)["bvh"]);
  blend.set_plain_cut(false);
  grpc::ClientContext blended_ctx;
  v1::BlendResponse direct_blend;
  ASSERT_TRUE(stub_->Blend(&blended_ctx, blend, &direct_blend).ok());
  EXPECT_NE(direct_blend.bvh(), direct_cut.bvh()) << "the JSON call asked for the plain cut";
}

// A tokens file with one read token (`secret`) in dir.
fs::path WriteReadToken(const fs::path& dir, const std::string& secret) {
  const fs::path tokens = dir / "tokens.json";
  std::ofstream f(tokens);
  f << nlohmann::json{{"tokens",
                       {{{"name", "viewer"}, {"role", "read"}, {"sha256", TokenHashHex(secret)}}}}}
           .dump();
  return tokens;
}

TEST_F(WebHttpTest, TokensAndRolesAreTheGrpcOnes) {
  const std::string read_secret = "mdb_read_secret_for_web_test";
  const fs::path tokens = WriteReadToken(dir_, read_secret);
  ServerConfig config;
  config.web_listen = "127.0.0.1:0";
  config.tokens_file = tokens.string();
  auto d = Start(config);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  daemon_ = std::move(d).value();
  httplib::Client http("127.0.0.1", daemon_->web_port());
  auto refused = http.Post("/api/v1/ListClips", "{}", "application/json");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 401);
  http.set_bearer_token_auth(read_secret);
  auto listed = http.Post("/api/v1/ListClips", "{}", "application/json");
  ASSERT_TRUE(listed);
  EXPECT_EQ(listed->status, 200);
  auto upload = http.Post("/api/v1/UploadClip?name=a.bvh", Fixture("chain_walk.bvh"),
                          "application/octet-stream");
  ASSERT_TRUE(upload);
  EXPECT_EQ(upload->status, 403);
  EXPECT_NE(log_lines_.str().find("viewer"), std::string::npos) << log_lines_.str();
}

TEST_F(WebHttpTest, NonLoopbackNeedsTlsAndTokensLikeTheGrpcPort) {
  if (!motiondb::testing::HaveOpenssl())
    MOTIONDB_SKIP_MISSING("the openssl command is not installed");
  const auto pki = motiondb::testing::MakeTestPki(dir_);
  ASSERT_TRUE(pki.ok()) << pki.error;
  const std::string tokens = WriteReadToken(dir_, "mdb_read_secret_for_web_test").string();
  struct Case {
    bool tls, tokens, insecure;
    std::string missing;  // "" = the daemon starts
  };
  const std::vector<Case> cases = {
      {false, false, false, "without TLS (tls_cert, tls_key) and tokens (tokens_file)"},
      {true, false, false, "without tokens (tokens_file)"},
      {false, true, false, "without TLS (tls_cert, tls_key)"},
      {true, true, false, ""},
      {false, false, true, ""},  // --insecure serves anyway, as for listen
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(::testing::Message()
                 << "tls " << c.tls << " tokens " << c.tokens << " insecure " << c.insecure);
    ServerConfig config;
    config.web_listen = "0.0.0.0:0";
    if (c.tls) {
      config.tls_cert = pki.server_cert.string();
      config.tls_key = pki.server_key.string();
    }
    if (c.tokens) config.tokens_file = tokens;
    config.insecure = c.insecure;
    auto d = Start(config);
    if (c.missing.empty()) {
      ASSERT_TRUE(d.ok()) << d.status().ToString();
      EXPECT_GT((*d)->web_port(), 0);
      continue;
    }
    ASSERT_FALSE(d.ok());
    EXPECT_EQ(d.status().code(), StatusCode::kFailedPrecondition);
    EXPECT_NE(d.status().message().find("web_listen: refusing to listen on non-loopback address "
                                        "0.0.0.0:0 " +
                                        c.missing),
              std::string::npos)
        << d.status().message();
  }
}

// With TLS on, the pages and the API are served over HTTPS with the daemon's certificate (and
// only over HTTPS); tokens work as over HTTP; tls_client_ca asks for a client certificate.
TEST_F(WebHttpTest, ServesHttpsWithTheDaemonsCertificate) {
  if (!motiondb::testing::HaveOpenssl())
    MOTIONDB_SKIP_MISSING("the openssl command is not installed");
  const auto pki = motiondb::testing::MakeTestPki(dir_);
  ASSERT_TRUE(pki.ok()) << pki.error;
  const std::string secret = "mdb_read_secret_for_web_test";
  ServerConfig config;
  config.web_listen = "127.0.0.1:0";
  config.tls_cert = pki.server_cert.string();
  config.tls_key = pki.server_key.string();
  config.tokens_file = WriteReadToken(dir_, secret).string();
  auto d = Start(config);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  daemon_ = std::move(d).value();

  httplib::SSLClient https("127.0.0.1", daemon_->web_port());
  https.set_ca_cert_path(pki.ca_cert.string().c_str());
  https.enable_server_certificate_verification(true);
  auto index = https.Get("/");
  ASSERT_TRUE(index) << httplib::to_string(index.error());
  EXPECT_EQ(index->status, 200);
  EXPECT_NE(index->body.find("js/app.js"), std::string::npos);
  auto refused = https.Post("/api/v1/ListClips", "{}", "application/json");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 401);
  https.set_bearer_token_auth(secret);
  auto listed = https.Post("/api/v1/ListClips", "{}", "application/json");
  ASSERT_TRUE(listed);
  EXPECT_EQ(listed->status, 200) << listed->body;
  EXPECT_TRUE(nlohmann::json::parse(listed->body)["clips"].empty()) << listed->body;

  // A client that does not trust the daemon's CA is refused by its own check.
  httplib::SSLClient untrusting("127.0.0.1", daemon_->web_port());
  untrusting.set_ca_cert_path(pki.rogue_ca_cert.string().c_str());
  untrusting.enable_server_certificate_verification(true);
  EXPECT_FALSE(untrusting.Get("/"));
  // Plain HTTP on the HTTPS port gets no page.
  httplib::Client plain("127.0.0.1", daemon_->web_port());
  plain.set_read_timeout(5, 0);
  auto cleartext = plain.Get("/");
  EXPECT_TRUE(!cleartext || cleartext->status != 200);
  daemon_.reset();

  // tls_client_ca: only clients with a certificate of that CA are served.
  config.tls_client_ca = pki.ca_cert.string();
  d = Start(config);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  daemon_ = std::move(d).value();
  httplib::SSLClient anonymous("127.0.0.1", daemon_->web_port());
  anonymous.set_ca_cert_path(pki.ca_cert.string().c_str());
  anonymous.enable_server_certificate_verification(true);
  EXPECT_FALSE(anonymous.Get("/"));
  httplib::SSLClient with_cert("127.0.0.1", daemon_->web_port(), pki.client_cert.string(),
                               pki.client_key.string());
  with_cert.set_ca_cert_path(pki.ca_cert.string().c_str());
  with_cert.enable_server_certificate_verification(true);
  auto served = with_cert.Get("/");
  ASSERT_TRUE(served) << httplib::to_string(served.error());
  EXPECT_EQ(served->status, 200);
}

TEST_F(WebHttpTest, AWebRootWithoutPagesIsRefused) {
  ServerConfig config;
  config.web_listen = "127.0.0.1:0";
  config.web_root = dir_.string();
  auto d = Start(config);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().code(), StatusCode::kInvalidArgument);
}

TEST(HttpStatusOfTest, FollowsGoogleRpcsMapping) {
  EXPECT_EQ(HttpStatusOf(0), 200);
  EXPECT_EQ(HttpStatusOf(grpc::INVALID_ARGUMENT), 400);
  EXPECT_EQ(HttpStatusOf(grpc::UNAUTHENTICATED), 401);
  EXPECT_EQ(HttpStatusOf(grpc::PERMISSION_DENIED), 403);
  EXPECT_EQ(HttpStatusOf(grpc::NOT_FOUND), 404);
  EXPECT_EQ(HttpStatusOf(grpc::RESOURCE_EXHAUSTED), 429);
  EXPECT_EQ(HttpStatusOf(grpc::UNAVAILABLE), 503);
  EXPECT_EQ(HttpStatusOf(grpc::INTERNAL), 500);
}

}  // namespace
}  // namespace motiondb::server
