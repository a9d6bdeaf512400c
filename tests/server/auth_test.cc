// server/auth: the tokens file (a validity matrix), SHA-256 hashing, the role table and the
// decision for each kind of caller.
#include "server/auth.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

namespace motiondb::server {
namespace {

const std::string kAbcHash = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";

std::string File(const std::string& entries) { return "{\"tokens\": [" + entries + "]}"; }
std::string Entry(const std::string& name, const std::string& role, const std::string& hash) {
  return "{\"name\": \"" + name + "\", \"role\": \"" + role + "\", \"sha256\": \"" + hash + "\"}";
}

TEST(TokenHash, IsSha256HexOfTheSecretBytes) {
  EXPECT_EQ(TokenHashHex("abc"), kAbcHash);  // FIPS 180-2 test vector
  EXPECT_EQ(TokenHashHex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_NE(TokenHashHex("abc "), kAbcHash);
}

TEST(Roles, NamesRoundTripAndOthersAreRefused) {
  for (Role r : {Role::kRead, Role::kWrite, Role::kAdmin}) {
    auto parsed = ParseRole(RoleName(r));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, r);
  }
  for (const char* bad : {"", "Read", "ADMIN", "root", "write "}) {
    auto parsed = ParseRole(bad);
    ASSERT_FALSE(parsed.ok()) << bad;
    EXPECT_NE(parsed.status().message().find("role must be read, write or admin"),
              std::string::npos);
  }
}

TEST(Roles, TableMatchesTheIssue) {
  for (const char* m : {"GetClip", "ListClips", "DownloadClip", "FindSimilar", "Analyze",
                        "RecommendEdits", "GetPoses"}) {
    EXPECT_EQ(RequiredRole(m), Role::kRead) << m;
  }
  for (const char* m : {"UploadClip", "DeleteClip"}) EXPECT_EQ(RequiredRole(m), Role::kWrite) << m;
  EXPECT_EQ(RequiredRole("GetStats"), Role::kAdmin);
  // Blend may store, so the table lists it at write; without store it only reads.
  EXPECT_EQ(RequiredRole("Blend"), Role::kWrite);
  EXPECT_EQ(RequiredRoleForBlend(false), Role::kRead);
  EXPECT_EQ(RequiredRoleForBlend(true), Role::kWrite);
  // A method the table does not know (a future maintenance RPC) is admin-only.
  EXPECT_EQ(RequiredRole("Vacuum"), Role::kAdmin);
  EXPECT_EQ(RequiredRole(""), Role::kAdmin);
  EXPECT_EQ(RequiredRole("getclip"), Role::kAdmin);
}

TEST(TokenTable, ParsesEntries) {
  auto t = TokenTable::Parse(File(Entry("ci", "write", kAbcHash) + "," +
                                  Entry("ops@host", "admin", std::string(64, 'A'))));
  ASSERT_TRUE(t.ok()) << t.status().message();
  ASSERT_EQ(t->entries().size(), 2u);
  EXPECT_EQ(t->entries()[0].name, "ci");
  EXPECT_EQ(t->entries()[0].role, Role::kWrite);
  EXPECT_EQ(t->entries()[1].role, Role::kAdmin);
  EXPECT_EQ(t->entries()[1].sha256[0], 0xAA);  // upper-case hex accepted
  const TokenEntry* e = t->Find("abc");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->name, "ci");
  EXPECT_EQ(t->Find("abd"), nullptr);
  EXPECT_EQ(t->Find(""), nullptr);
  EXPECT_EQ(t->Find(kAbcHash), nullptr) << "the hash itself is not a token";
}

TEST(TokenTable, ValidityMatrix) {
  const std::string ok = Entry("a", "read", kAbcHash);
  struct Case {
    std::string text;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"", "not valid JSON"},
      {"[1]", "expected a JSON object"},
      {"{}", "\"tokens\" must be an array"},
      {"{\"tokens\": {}}", "\"tokens\" must be an array"},
      {"{\"tokens\": []}", "\"tokens\" is empty"},
      {"{\"tokens\": [" + ok + "], \"extra\": 1}", "unknown key \"extra\""},
      {File("3"), "tokens[0]: expected an object"},
      {File("{\"name\": \"a\", \"role\": \"read\"}"), "tokens[0].sha256: missing"},
      {File("{\"role\": \"read\", \"sha256\": \"" + kAbcHash + "\"}"), "tokens[0].name: missing"},
      {File("{\"name\": \"a\", \"sha256\": \"" + kAbcHash + "\"}"), "tokens[0].role: missing"},
      {File("{\"name\": 7, \"role\": \"read\", \"sha256\": \"" + kAbcHash + "\"}"),
       "tokens[0].name: missing or not a string"},
      {File(ok + ",{\"name\": \"b\", \"role\": \"read\", \"sha256\": \"" + TokenHashHex("x") +
            "\", \"secret\": \"x\"}"),
       "tokens[1]: unknown key \"secret\""},
      {File(Entry("", "read", kAbcHash)), "tokens[0].name: must be 1-64 characters"},
      {File(Entry(std::string(65, 'n'), "read", kAbcHash)), "tokens[0].name: must be 1-64"},
      {File(Entry("has space", "read", kAbcHash)), "tokens[0].name: must be 1-64"},
      {File(Entry("a", "superuser", kAbcHash)), "tokens[0].role: role must be read, write"},
      {File(Entry("a", "read", kAbcHash.substr(1))), "tokens[0].sha256: must be 64 hex digits"},
      {File(Entry("a", "read", kAbcHash + "0")), "tokens[0].sha256: must be 64 hex digits"},
      {File(Entry("a", "read", "g" + kAbcHash.substr(1))), "tokens[0].sha256: must be 64 hex"},
      {File(ok + "," + Entry("a", "write", TokenHashHex("x"))),
       "tokens[1].name: \"a\" is used twice"},
      {File(ok + "," + Entry("b", "write", kAbcHash)),
       "tokens[1].sha256: the same secret is listed twice"},
  };
  for (const auto& c : cases) {
    auto t = TokenTable::Parse(c.text);
    ASSERT_FALSE(t.ok()) << c.text;
    EXPECT_EQ(t.status().code(), StatusCode::kInvalidArgument) << c.text;
    EXPECT_NE(t.status().message().find(c.message), std::string::npos)
        << c.text << "\n got: " << t.status().message() << "\n want: " << c.message;
  }
}

TEST(TokenTable, LoadNamesThePath) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("motiondb_auth_test_" + std::to_string(::getpid()) + ".json");
  auto missing = TokenTable::Load(path.string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find(path.string() + ": cannot be opened"),
            std::string::npos);
  { std::ofstream(path) << "{\"tokens\": [" << Entry("a", "nobody", kAbcHash) << "]}"; }
  auto bad = TokenTable::Load(path.string());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find(path.string() + ": tokens[0].role"), std::string::npos)
      << bad.status().message();
  { std::ofstream(path) << "// comments are allowed\n" << File(Entry("a", "admin", kAbcHash)); }
  auto good = TokenTable::Load(path.string());
  ASSERT_TRUE(good.ok()) << good.status().message();
  EXPECT_EQ(good->entries().size(), 1u);
  std::filesystem::remove(path);
}

TEST(NewTokenSecret, IsPrefixedHexAndFresh) {
  std::set<std::string> seen;
  for (int i = 0; i < 50; ++i) {
    auto s = NewTokenSecret();
    ASSERT_TRUE(s.ok());
    ASSERT_EQ(s->size(), 4u + 64u);
    EXPECT_EQ(s->substr(0, 4), "mdb_");
    EXPECT_EQ(s->find_first_not_of("0123456789abcdef", 4), std::string::npos) << *s;
    EXPECT_TRUE(seen.insert(*s).second) << "repeated secret";
  }
}

class AuthorizerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto t = TokenTable::Parse(File(Entry("reader", "read", TokenHashHex("r-secret")) + "," +
                                    Entry("writer", "write", TokenHashHex("w-secret")) + "," +
                                    Entry("boss", "admin", TokenHashHex("a-secret"))));
    ASSERT_TRUE(t.ok()) << t.status().message();
    auth_ = Authorizer(std::move(t).value());
  }
  AuthDecision Check(std::optional<std::string_view> header, const char* method) {
    return auth_.Check(header, method, RequiredRole(method));
  }
  Authorizer auth_;
};

TEST_F(AuthorizerTest, OffAllowsEverything) {
  Authorizer off;
  EXPECT_FALSE(off.enabled());
  AuthDecision d = off.Check(std::nullopt, "GetStats", Role::kAdmin);
  EXPECT_TRUE(d.status.ok());
  EXPECT_TRUE(d.token_name.empty());
}

TEST_F(AuthorizerTest, MissingOrWrongTokenIsUnauthenticated) {
  ASSERT_TRUE(auth_.enabled());
  EXPECT_EQ(auth_.token_count(), 3u);
  for (std::optional<std::string_view> h :
       {std::optional<std::string_view>(), std::optional<std::string_view>("")}) {
    AuthDecision d = Check(h, "GetClip");
    EXPECT_EQ(d.status.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_NE(d.status.error_message().find("missing bearer token"), std::string::npos);
  }
  for (const char* h : {"Bearer wrong", "Bearer r-secretx", "Bearer ", "Basic r-secret", "r-secret",
                        "Bearer" /* no space */}) {
    AuthDecision d = Check(std::string_view(h), "GetClip");
    EXPECT_EQ(d.status.error_code(), grpc::StatusCode::UNAUTHENTICATED) << h;
    EXPECT_TRUE(d.token_name.empty()) << h;
    EXPECT_EQ(d.status.error_message().find("secret"), std::string::npos)
        << "the message must not echo what was sent: " << d.status.error_message();
  }
  const std::string huge = "Bearer " + std::string(5000, 'x');
  EXPECT_EQ(Check(std::string_view(huge), "GetClip").status.error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
}

TEST_F(AuthorizerTest, RolesAreOrdered) {
  struct Case {
    const char* header;
    const char* method;
    grpc::StatusCode code;
    const char* name;
  };
  using C = grpc::StatusCode;
  const std::vector<Case> cases = {
      {"Bearer r-secret", "GetClip", C::OK, "reader"},
      {"bearer r-secret", "FindSimilar", C::OK, "reader"},  // scheme is case-insensitive
      {"BEARER  r-secret ", "ListClips", C::OK, "reader"},  // surrounding spaces ignored
      {"Bearer r-secret", "UploadClip", C::PERMISSION_DENIED, "reader"},
      {"Bearer r-secret", "DeleteClip", C::PERMISSION_DENIED, "reader"},
      {"Bearer r-secret", "GetStats", C::PERMISSION_DENIED, "reader"},
      {"Bearer w-secret", "UploadClip", C::OK, "writer"},
      {"Bearer w-secret", "DeleteClip", C::OK, "writer"},
      {"Bearer w-secret", "GetClip", C::OK, "writer"},
      {"Bearer w-secret", "GetStats", C::PERMISSION_DENIED, "writer"},
      {"Bearer a-secret", "GetStats", C::OK, "boss"},
      {"Bearer a-secret", "UploadClip", C::OK, "boss"},
      {"Bearer a-secret", "SomeFutureMaintenance", C::OK, "boss"},
      {"Bearer w-secret", "SomeFutureMaintenance", C::PERMISSION_DENIED, "writer"},
  };
  for (const auto& c : cases) {
    AuthDecision d = Check(std::string_view(c.header), c.method);
    EXPECT_EQ(d.status.error_code(), c.code) << c.header << " " << c.method;
    EXPECT_EQ(d.token_name, c.name) << c.header << " " << c.method;
  }
  AuthDecision denied = Check(std::string_view("Bearer r-secret"), "GetStats");
  EXPECT_EQ(denied.status.error_message(),
            "GetStats needs role admin; token \"reader\" has role read");
  // Blend: a reader may blend without storing, not store.
  EXPECT_TRUE(auth_.Check(std::string_view("Bearer r-secret"), "Blend", RequiredRoleForBlend(false))
                  .status.ok());
  AuthDecision store =
      auth_.Check(std::string_view("Bearer r-secret"), "Blend", RequiredRoleForBlend(true));
  EXPECT_EQ(store.status.error_code(), C::PERMISSION_DENIED);
  EXPECT_NE(store.status.error_message().find("needs role write"), std::string::npos);
}

}  // namespace
}  // namespace motiondb::server
