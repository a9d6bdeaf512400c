// server/tls: which addresses count as loopback, the listening policy, and the checks made on
// the TLS files before the server starts (with a throwaway PKI made by `openssl`).
#include "server/tls.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "tests/integration/security_support.h"
#include "tests/test_support.h"

namespace motiondb::server {
namespace {

namespace fs = std::filesystem;

TEST(ListenHost, SplitsHostAndPort) {
  EXPECT_EQ(ListenHost("127.0.0.1:50051"), "127.0.0.1");
  EXPECT_EQ(ListenHost("[::1]:50051"), "::1");
  EXPECT_EQ(ListenHost("[::]:0"), "::");
  EXPECT_EQ(ListenHost("0.0.0.0:0"), "0.0.0.0");
  EXPECT_EQ(ListenHost("localhost:1"), "localhost");
}

TEST(IsLoopbackListen, OnlyLoopbackAddresses) {
  for (const char* a : {"127.0.0.1:1", "127.1.2.3:50051", "localhost:1", "[::1]:1",
                        "unix:/tmp/motiondb.sock", "unix-abstract:motiondb"}) {
    EXPECT_TRUE(IsLoopbackListen(a)) << a;
  }
  for (const char* a :
       {"0.0.0.0:0", "[::]:1", ":50051", "10.0.0.1:1", "192.168.1.2:1", "127.0.0.1.evil.example:1",
        "127.example:1", "example.com:1", "[::ffff:127.0.0.1]:1", "localhost.example:1"}) {
    EXPECT_FALSE(IsLoopbackListen(a)) << a;
  }
}

TEST(CheckListenPolicy, NonLoopbackNeedsTlsAndTokensOrInsecure) {
  ServerConfig c;
  EXPECT_TRUE(CheckListenPolicy(c).ok()) << "the default listens on loopback";
  EXPECT_TRUE(InsecureListenWarning(c).empty());
  c.listen = "0.0.0.0:50051";
  Status s = CheckListenPolicy(c);
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("refusing to listen on non-loopback address 0.0.0.0:50051 without "
                             "TLS (tls_cert, tls_key) and tokens (tokens_file)"),
            std::string::npos)
      << s.message();
  EXPECT_NE(s.message().find("--insecure"), std::string::npos);
  c.tls_cert = "c.pem";
  c.tls_key = "k.pem";
  s = CheckListenPolicy(c);
  EXPECT_NE(s.message().find("without tokens (tokens_file)"), std::string::npos) << s.message();
  c.tls_key.clear();  // half a TLS setting is not TLS
  c.tokens_file = "tokens.json";
  s = CheckListenPolicy(c);
  EXPECT_NE(s.message().find("without TLS (tls_cert, tls_key);"), std::string::npos) << s.message();
  c.tls_key = "k.pem";
  EXPECT_TRUE(CheckListenPolicy(c).ok());
  EXPECT_TRUE(InsecureListenWarning(c).empty()) << "nothing waived";

  ServerConfig open;
  open.listen = "[::]:1";
  open.insecure = true;
  EXPECT_TRUE(CheckListenPolicy(open).ok());
  const std::string w = InsecureListenWarning(open);
  EXPECT_NE(w.find("without TLS"), std::string::npos) << w;
  EXPECT_NE(w.find("without tokens"), std::string::npos) << w;
  open.listen = "127.0.0.1:1";
  EXPECT_TRUE(InsecureListenWarning(open).empty()) << "insecure on loopback waives nothing";
}

class TlsFilesTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("motiondb_tls_test_" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    if (!motiondb::testing::HaveOpenssl()) return;
    pki_ = new motiondb::testing::TestPki(motiondb::testing::MakeTestPki(*dir_));
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*dir_, ec);
    delete dir_;
    delete pki_;
    pki_ = nullptr;
  }
  void SetUp() override {
    if (pki_ == nullptr) MOTIONDB_SKIP_MISSING("the openssl command is not installed");
    ASSERT_TRUE(pki_->ok()) << pki_->error;
  }
  static std::string Error(const ServerConfig& c) {
    auto r = MakeServerCredentials(c);
    return r.ok() ? std::string("ok") : r.status().message();
  }
  static fs::path* dir_;
  static motiondb::testing::TestPki* pki_;
};
fs::path* TlsFilesTest::dir_ = nullptr;
motiondb::testing::TestPki* TlsFilesTest::pki_ = nullptr;

TEST_F(TlsFilesTest, GoodFilesGiveCredentials) {
  ServerConfig c;
  EXPECT_FALSE(TlsEnabled(c));
  EXPECT_EQ(Error(c), "ok") << "plaintext";
  c.tls_cert = pki_->server_cert.string();
  c.tls_key = pki_->server_key.string();
  EXPECT_TRUE(TlsEnabled(c));
  EXPECT_EQ(Error(c), "ok");
  c.tls_client_ca = pki_->ca_cert.string();
  EXPECT_EQ(Error(c), "ok");
}

TEST_F(TlsFilesTest, BadSettingsAreNamed) {
  const std::string cert = pki_->server_cert.string();
  const std::string key = pki_->server_key.string();
  const fs::path junk = *dir_ / "junk.pem";
  std::ofstream(junk) << "not a certificate\n";
  struct Case {
    std::string cert, key, ca, message;
  };
  const std::vector<Case> cases = {
      {cert, "", "", "tls_cert is set but tls_key is not"},
      {"", key, "", "tls_key is set but tls_cert is not"},
      {"", "", pki_->ca_cert.string(), "tls_client_ca is set without tls_cert and tls_key"},
      {(*dir_ / "absent.pem").string(), key, "",
       "tls_cert " + (*dir_ / "absent.pem").string() + ": cannot be read"},
      {cert, (*dir_ / "absent.key").string(), "", "absent.key: cannot be read"},
      {junk.string(), key, "", "junk.pem: no PEM certificate in the file"},
      {cert, junk.string(), "", "junk.pem: no unencrypted PEM private key"},
      {cert, cert, "", "no unencrypted PEM private key"},
      {cert, pki_->client_key.string(), "", "client.key does not match the certificate in"},
      {cert, key, junk.string(), "tls_client_ca " + junk.string() + ": no PEM certificate"},
      {cert, key, (*dir_ / "absent-ca.pem").string(), "absent-ca.pem: cannot be read"},
  };
  for (const auto& t : cases) {
    ServerConfig c;
    c.tls_cert = t.cert;
    c.tls_key = t.key;
    c.tls_client_ca = t.ca;
    auto r = MakeServerCredentials(c);
    ASSERT_FALSE(r.ok()) << t.message;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << t.message;
    EXPECT_NE(r.status().message().find(t.message), std::string::npos)
        << "got: " << r.status().message() << "\nwant: " << t.message;
  }
}

}  // namespace
}  // namespace motiondb::server
