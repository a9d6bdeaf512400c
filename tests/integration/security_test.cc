// Who may do what, end to end: a real motiondbd with TLS, mutual TLS and bearer tokens (a
// throwaway PKI made by `openssl`, tokens made by `motiondbd token new`), driven through the
// real CLI and raw stubs; the listening policy for non-loopback addresses; tokens on plaintext
// loopback. README "Security".
#include <stdlib.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "motiondb/v1/motiondb.grpc.pb.h"
#include "tests/integration/daemon_harness.h"
#include "tests/integration/security_support.h"

namespace motiondb::testing {
namespace {

using nlohmann::json;
namespace v1 = ::motiondb::v1;

fs::path FixturePath(const std::string& name) { return TestDataDir() / "server" / name; }

std::string Daemond() { return ShellQuote((BinDir() / "motiondbd").string()); }

struct Token {
  std::string secret;
  json entry;
};

// `motiondbd token new --json`, checked.
Token NewToken(const std::string& name, const std::string& role) {
  CommandResult r =
      RunCommand(Daemond() + " token new --json --name " + ShellQuote(name) + " --role " + role);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  Token t;
  if (r.exit_code != 0) return t;
  const json j = json::parse(r.output);
  t.secret = j["secret"];
  t.entry = j["entry"];
  return t;
}

// The security environment of the test process is cleared so RunCli sees only what a test
// passes (RunCli's child inherits the environment).
void ClearClientEnvironment() {
  for (const char* v : {"MOTIONDB_TOKEN", "MOTIONDB_CA_CERT", "MOTIONDB_CLIENT_CERT",
                        "MOTIONDB_CLIENT_KEY", "MOTIONDB_TLS_SERVER_NAME", "MOTIONDB_SERVER"}) {
    ::unsetenv(v);
  }
}

// What every test shares: one PKI, three tokens and a tokens file, made once.
class SecurityEnv {
 public:
  // Made on first use; destroyed (its folder removed) at exit.
  static SecurityEnv& Get() {
    static SecurityEnv env;
    return env;
  }
  TempDir dir{"security"};
  TestPki pki;
  Token reader, writer, admin;
  fs::path tokens_file;

 private:
  SecurityEnv() {
    if (!HaveOpenssl()) return;
    pki = MakeTestPki(dir.path());
    reader = NewToken("reader", "read");
    writer = NewToken("writer", "write");
    admin = NewToken("boss", "admin");
    tokens_file = dir.path() / "tokens.json";
    std::ofstream(tokens_file) << json{{"tokens", {reader.entry, writer.entry, admin.entry}}}.dump(
        2);
  }
};

std::shared_ptr<grpc::ChannelCredentials> Tls(const std::string& ca, const std::string& cert = "",
                                              const std::string& key = "") {
  grpc::SslCredentialsOptions o;
  o.pem_root_certs = ReadFile(ca);
  if (!cert.empty()) {
    o.pem_cert_chain = ReadFile(cert);
    o.pem_private_key = ReadFile(key);
  }
  return grpc::SslCredentials(o);
}

class SecureDaemon : public ::testing::Test {
 protected:
  void SetUp() override {
    ClearClientEnvironment();
    if (!HaveOpenssl()) MOTIONDB_SKIP_MISSING("the openssl command is not installed");
    ASSERT_TRUE(env().pki.ok()) << env().pki.error;
    ASSERT_FALSE(env().admin.secret.empty());
    daemon_ = std::make_unique<Daemon>(dir_.path() / "db.sqlite", dir_.path() / "daemon.log");
    daemon_->set_channel_credentials(Tls(pki().ca_cert, pki().client_cert, pki().client_key));
    ASSERT_TRUE(daemon_->Start(
        {"--tls-cert", pki().server_cert.string(), "--tls-key", pki().server_key.string(),
         "--tls-client-ca", pki().ca_cert.string(), "--tokens-file", env().tokens_file.string()}));
  }

  static SecurityEnv& env() { return SecurityEnv::Get(); }
  static const TestPki& pki() { return env().pki; }

  // The CLI with mutual TLS and, when non-empty, a token.
  CliResult Cli(std::vector<std::string> args, const std::string& token) {
    for (const std::string& a :
         {std::string("--ca-cert"), pki().ca_cert.string(), std::string("--client-cert"),
          pki().client_cert.string(), std::string("--client-key"), pki().client_key.string()}) {
      args.push_back(a);
    }
    if (!token.empty()) {
      args.push_back("--token");
      args.push_back(token);
    }
    return RunCli(daemon_->address(), args, dir_.path());
  }

  std::unique_ptr<v1::MotionDb::Stub> Stub(std::shared_ptr<grpc::ChannelCredentials> creds) {
    return v1::MotionDb::NewStub(grpc::CreateChannel(daemon_->address(), std::move(creds)));
  }
  std::unique_ptr<v1::MotionDb::Stub> MtlsStub() {
    return Stub(Tls(pki().ca_cert, pki().client_cert, pki().client_key));
  }
  static void Authorize(grpc::ClientContext* ctx, const std::string& secret) {
    ctx->AddMetadata("authorization", "Bearer " + secret);
    ctx->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  }
  grpc::Status Stats(v1::MotionDb::Stub& stub, const std::string& secret,
                     v1::GetStatsResponse* resp) {
    grpc::ClientContext ctx;
    if (!secret.empty()) Authorize(&ctx, secret);
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    return stub.GetStats(&ctx, {}, resp);
  }
  grpc::Status Upload(v1::MotionDb::Stub& stub, const std::string& secret,
                      const std::string& fixture, v1::UploadClipResponse* resp) {
    grpc::ClientContext ctx;
    Authorize(&ctx, secret);
    auto w = stub.UploadClip(&ctx, resp);
    v1::UploadClipRequest m;
    m.mutable_header()->set_name(fixture);
    w->Write(m);
    m.set_chunk(ReadFile(FixturePath(fixture)));
    w->Write(m);
    w->WritesDone();
    return w->Finish();
  }

  TempDir dir_{"security_daemon"};
  std::unique_ptr<Daemon> daemon_;
};

TEST_F(SecureDaemon, CliRolesFollowTheTokenTable) {
  const std::string walk = FixturePath("chain_walk.bvh").string();
  CliResult none = Cli({"list"}, "");
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.err.find("error: UNAUTHENTICATED: missing bearer token"), std::string::npos)
      << none.err;
  CliResult wrong = Cli({"list"}, "mdb_" + std::string(64, '0'));
  EXPECT_EQ(wrong.exit_code, 1);
  EXPECT_NE(wrong.err.find("error: UNAUTHENTICATED: unknown bearer token"), std::string::npos)
      << wrong.err;

  CliResult read_up = Cli({"upload", walk}, env().reader.secret);
  EXPECT_EQ(read_up.exit_code, 1);
  EXPECT_NE(read_up.err.find(
                "PERMISSION_DENIED: UploadClip needs role write; token \"reader\" has role read"),
            std::string::npos)
      << read_up.err;

  CliResult up = Cli({"--json", "upload", walk}, env().writer.secret);
  ASSERT_EQ(up.exit_code, 0) << up.err;
  const std::string id = json::parse(up.out)["id"];

  CliResult list = Cli({"list", "--json"}, env().reader.secret);
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_EQ(json::parse(list.out)["clips"].size(), 1u);
  const fs::path out = dir_.path() / "down.bvh";
  CliResult down = Cli({"download", id, "-o", out.string()}, env().reader.secret);
  ASSERT_EQ(down.exit_code, 0) << down.err;
  EXPECT_EQ(ReadFile(out), ReadFile(walk));

  for (const Token* t : {&env().reader, &env().writer}) {
    CliResult stats = Cli({"stats"}, t->secret);
    EXPECT_EQ(stats.exit_code, 1);
    EXPECT_NE(stats.err.find("PERMISSION_DENIED: GetStats needs role admin"), std::string::npos)
        << stats.err;
  }
  CliResult stats = Cli({"stats", "--json"}, env().admin.secret);
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_EQ(json::parse(stats.out)["clips"], 1);

  CliResult read_del = Cli({"delete", id}, env().reader.secret);
  EXPECT_NE(read_del.err.find("PERMISSION_DENIED: DeleteClip needs role write"), std::string::npos)
      << read_del.err;
  // MOTIONDB_TOKEN stands in for --token.
  ASSERT_EQ(::setenv("MOTIONDB_TOKEN", env().writer.secret.c_str(), 1), 0);
  CliResult del = Cli({"delete", id}, "");
  ::unsetenv("MOTIONDB_TOKEN");
  EXPECT_EQ(del.exit_code, 0) << del.err;

  // The call log names the token, never its secret.
  const std::string log = daemon_->LogText();
  EXPECT_NE(log.find("method=UploadClip code=OK"), std::string::npos) << log;
  EXPECT_NE(log.find("token=writer"), std::string::npos) << log;
  EXPECT_NE(log.find("token=reader"), std::string::npos) << log;
  for (const Token* t : {&env().reader, &env().writer, &env().admin}) {
    EXPECT_EQ(log.find(t->secret), std::string::npos) << "a secret is in the log";
    EXPECT_EQ(log.find(t->secret.substr(4)), std::string::npos) << "a secret is in the log";
  }
}

TEST_F(SecureDaemon, RawStubRolesBlendAndOpenHealth) {
  auto stub = MtlsStub();
  v1::GetStatsResponse stats;
  EXPECT_EQ(Stats(*stub, "", &stats).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(Stats(*stub, "not-a-token", &stats).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  grpc::Status denied = Stats(*stub, env().reader.secret, &stats);
  EXPECT_EQ(denied.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(denied.error_message(), "GetStats needs role admin; token \"reader\" has role read");

  v1::UploadClipResponse up;
  grpc::Status read_up = Upload(*stub, env().reader.secret, "chain_walk.bvh", &up);
  EXPECT_EQ(read_up.error_code(), grpc::StatusCode::PERMISSION_DENIED) << read_up.error_message();
  ASSERT_TRUE(Upload(*stub, env().writer.secret, "chain_walk.bvh", &up).ok());
  const std::string a = up.id();
  ASSERT_TRUE(Upload(*stub, env().admin.secret, "chain_sway.bvh", &up).ok());
  const std::string b = up.id();

  auto blend = [&](const std::string& secret, bool store, v1::BlendResponse* resp) {
    v1::BlendRequest req;
    req.set_clip_a_id(a);
    req.set_clip_b_id(b);
    req.set_cut_a(6);
    req.set_cut_b(4);
    req.set_before(2);
    req.set_after(3);
    req.set_store(store);
    grpc::ClientContext ctx;
    Authorize(&ctx, secret);
    return stub->Blend(&ctx, req, resp);
  };
  v1::BlendResponse resp;
  grpc::Status plain = blend(env().reader.secret, false, &resp);
  EXPECT_TRUE(plain.ok()) << "a reader may blend without storing: " << plain.error_message();
  EXPECT_FALSE(resp.bvh().empty());
  grpc::Status stored = blend(env().reader.secret, true, &resp);
  EXPECT_EQ(stored.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(stored.error_message(), "Blend needs role write; token \"reader\" has role read");
  v1::BlendResponse kept;
  ASSERT_TRUE(blend(env().writer.secret, true, &kept).ok());
  EXPECT_FALSE(kept.stored_clip_id().empty());
  ASSERT_TRUE(Stats(*stub, env().admin.secret, &stats).ok());
  EXPECT_EQ(stats.clips(), 3) << "2 uploads + 1 stored blend; the refused calls stored nothing";

  // Health answers without a token (over the same mutual TLS).
  EXPECT_TRUE(daemon_->Serving());
}

TEST_F(SecureDaemon, TransportIsEnforced) {
  const std::string admin = env().admin.secret;
  // Plaintext to the TLS port: the handshake never completes.
  v1::GetStatsResponse stats;
  auto plain = Stub(grpc::InsecureChannelCredentials());
  EXPECT_EQ(Stats(*plain, admin, &stats).error_code(), grpc::StatusCode::UNAVAILABLE);
  CliResult plain_cli = RunCli(daemon_->address(), {"stats", "--token", admin}, dir_.path());
  EXPECT_EQ(plain_cli.exit_code, 1);
  EXPECT_NE(plain_cli.err.find("UNAVAILABLE"), std::string::npos) << plain_cli.err;

  // TLS but no client certificate, or one from another CA: mutual TLS refuses the handshake.
  auto no_cert = Stub(Tls(pki().ca_cert));
  EXPECT_EQ(Stats(*no_cert, admin, &stats).error_code(), grpc::StatusCode::UNAVAILABLE);
  CliResult no_cert_cli =
      RunCli(daemon_->address(), {"stats", "--ca-cert", pki().ca_cert.string(), "--token", admin},
             dir_.path());
  EXPECT_EQ(no_cert_cli.exit_code, 1);
  EXPECT_NE(no_cert_cli.err.find("UNAVAILABLE"), std::string::npos) << no_cert_cli.err;
  auto rogue = Stub(Tls(pki().ca_cert, pki().rogue_client_cert, pki().rogue_client_key));
  EXPECT_EQ(Stats(*rogue, admin, &stats).error_code(), grpc::StatusCode::UNAVAILABLE);

  // A client that trusts another CA does not accept the server's certificate.
  auto wrong_ca = Stub(Tls(pki().rogue_ca_cert, pki().client_cert, pki().client_key));
  EXPECT_EQ(Stats(*wrong_ca, admin, &stats).error_code(), grpc::StatusCode::UNAVAILABLE);

  // The same call with everything right succeeds.
  auto good = MtlsStub();
  EXPECT_TRUE(Stats(*good, admin, &stats).ok());

  // Bad client options are usage errors (exit 2) naming the option.
  CliResult half = RunCli(
      daemon_->address(),
      {"stats", "--ca-cert", pki().ca_cert.string(), "--client-cert", pki().client_cert.string()},
      dir_.path());
  EXPECT_EQ(half.exit_code, 2);
  EXPECT_NE(half.err.find("--client-cert needs --client-key"), std::string::npos) << half.err;
  CliResult missing =
      RunCli(daemon_->address(), {"stats", "--ca-cert", (dir_.path() / "absent.pem").string()},
             dir_.path());
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("absent.pem: cannot be read"), std::string::npos) << missing.err;
}

// Tokens without TLS on loopback: the CLI sends the token on a plaintext channel too.
TEST(TokensOnLoopback, PlaintextChannelCarriesTheToken) {
  ClearClientEnvironment();
  SecurityEnv& env = SecurityEnv::Get();
  if (!HaveOpenssl()) MOTIONDB_SKIP_MISSING("the openssl command is not installed");
  ASSERT_FALSE(env.reader.secret.empty());
  TempDir dir("security_plain");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start({"--tokens-file", env.tokens_file.string()}));
  CliResult none = RunCli(d.address(), {"list"}, dir.path());
  EXPECT_NE(none.err.find("UNAUTHENTICATED"), std::string::npos) << none.err;
  CliResult list = RunCli(d.address(), {"list", "--token", env.reader.secret}, dir.path());
  EXPECT_EQ(list.exit_code, 0) << list.err;
  EXPECT_TRUE(d.Serving()) << "health stays open";
}

// The listening policy: a non-loopback address needs TLS and tokens, or --insecure.
TEST(ListenPolicy, NonLoopbackRefusedWithoutTlsAndTokensUnlessInsecure) {
  ClearClientEnvironment();
  SecurityEnv& env = SecurityEnv::Get();
  if (!HaveOpenssl()) MOTIONDB_SKIP_MISSING("the openssl command is not installed");
  ASSERT_TRUE(env.pki.ok()) << env.pki.error;
  TempDir dir("security_listen");
  const fs::path db = dir.path() / "db.sqlite";
  const std::string base = Daemond() + " --listen 0.0.0.0:0 --db " + ShellQuote(db.string());
  const std::string tls = " --tls-cert " + ShellQuote(env.pki.server_cert.string()) +
                          " --tls-key " + ShellQuote(env.pki.server_key.string());
  const std::string tokens = " --tokens-file " + ShellQuote(env.tokens_file.string());

  CommandResult bare = RunCommand(base);
  EXPECT_EQ(bare.exit_code, 2) << bare.output;
  EXPECT_NE(bare.output.find("refusing to listen on non-loopback address 0.0.0.0:0 without TLS "
                             "(tls_cert, tls_key) and tokens (tokens_file)"),
            std::string::npos)
      << bare.output;
  EXPECT_FALSE(fs::exists(db)) << "a refused start opens no database";
  CommandResult tls_only = RunCommand(base + tls);
  EXPECT_EQ(tls_only.exit_code, 2);
  EXPECT_NE(tls_only.output.find("without tokens (tokens_file)"), std::string::npos)
      << tls_only.output;
  CommandResult tokens_only = RunCommand(base + tokens);
  EXPECT_EQ(tokens_only.exit_code, 2);
  EXPECT_NE(tokens_only.output.find("without TLS (tls_cert, tls_key);"), std::string::npos)
      << tokens_only.output;
  // --insecure=false is not --insecure.
  CommandResult not_insecure = RunCommand(base + " --insecure=false");
  EXPECT_EQ(not_insecure.exit_code, 2);
  EXPECT_NE(not_insecure.output.find("refusing to listen"), std::string::npos)
      << not_insecure.output;

  // A bad tokens file is refused at start, naming the entry.
  const fs::path bad_tokens = dir.path() / "bad_tokens.json";
  std::ofstream(bad_tokens) << R"({"tokens": [{"name": "x", "role": "root", "sha256": ""}]})";
  CommandResult bad =
      RunCommand(Daemond() + " --listen 127.0.0.1:0 --db " + ShellQuote(db.string()) +
                 " --tokens-file " + ShellQuote(bad_tokens.string()));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("bad_tokens.json: tokens[0].role: role must be read, write or admin"),
            std::string::npos)
      << bad.output;

  {  // --insecure: serves, with a warning in the log.
    Daemon d(db, dir.path() / "insecure.log");
    d.set_listen("0.0.0.0:0");
    ASSERT_TRUE(d.Start({"--insecure"}));
    const std::string log = d.LogText();
    EXPECT_NE(log.find("warning=\"--insecure: serving on non-loopback address 0.0.0.0:0 "
                       "without TLS (traffic in plaintext) without tokens"),
              std::string::npos)
        << log;
    CliResult list = RunCli(d.address(), {"list"}, dir.path());
    EXPECT_EQ(list.exit_code, 0) << list.err;
    EXPECT_EQ(d.Stop(), 0);
  }
  {  // TLS and tokens: serves on 0.0.0.0 without --insecure, and without a warning.
    Daemon d(db, dir.path() / "secure.log");
    d.set_listen("0.0.0.0:0");
    d.set_channel_credentials(Tls(env.pki.ca_cert));
    ASSERT_TRUE(d.Start({"--tls-cert", env.pki.server_cert.string(), "--tls-key",
                         env.pki.server_key.string(), "--tokens-file", env.tokens_file.string()}));
    EXPECT_EQ(d.LogText().find("insecure"), std::string::npos) << d.LogText();
    CliResult list = RunCli(
        d.address(), {"list", "--ca-cert", env.pki.ca_cert.string(), "--token", env.reader.secret},
        dir.path());
    EXPECT_EQ(list.exit_code, 0) << list.err;
    EXPECT_EQ(d.Stop(), 0);
  }
}

TEST(TokenCommand, PrintsTheSecretOnceAndAnEntryThatHashesIt) {
  CommandResult r = RunCommand(Daemond() + " token new --name ci-uploader --role write");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto at = r.output.find("mdb_");
  ASSERT_NE(at, std::string::npos) << r.output;
  const std::string secret = r.output.substr(at, 68);
  EXPECT_EQ(r.output.find(secret, at + 1), std::string::npos) << "the secret is printed once";
  const auto brace = r.output.find('{');
  ASSERT_NE(brace, std::string::npos) << r.output;
  const json entry = json::parse(r.output.substr(brace, r.output.find('\n', brace) - brace));
  EXPECT_EQ(entry["name"], "ci-uploader");
  EXPECT_EQ(entry["role"], "write");
  // `token hash` agrees with the entry, and with the openssl command.
  TempDir dir("security_token");
  const fs::path secret_file = dir.path() / "secret.txt";
  std::ofstream(secret_file) << secret << "\n";
  CommandResult hash = RunCommand(Daemond() + " token hash < " + ShellQuote(secret_file.string()));
  ASSERT_EQ(hash.exit_code, 0) << hash.output;
  EXPECT_EQ(hash.output, entry["sha256"].get<std::string>() + "\n");
  if (HaveOpenssl()) {
    CommandResult ossl =
        RunCommand("printf %s " + ShellQuote(secret) + " | openssl dgst -sha256 -r");
    EXPECT_EQ(ossl.output.substr(0, 64), entry["sha256"].get<std::string>());
  }
  CommandResult bad_role = RunCommand(Daemond() + " token new --name x --role root");
  EXPECT_EQ(bad_role.exit_code, 2);
  EXPECT_NE(bad_role.output.find("role must be read, write or admin"), std::string::npos);
  CommandResult bad_name = RunCommand(Daemond() + " token new --name 'two words' --role read");
  EXPECT_EQ(bad_name.exit_code, 2);
  EXPECT_NE(bad_name.output.find("name: must be 1-64 characters"), std::string::npos)
      << bad_name.output;
  EXPECT_EQ(bad_name.output.find("mdb_"), std::string::npos) << "no unusable secret printed";
}

}  // namespace
}  // namespace motiondb::testing
