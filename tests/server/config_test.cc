#include "server/config.h"

#include <gtest/gtest.h>

namespace motiondb::server {
namespace {

TEST(Config, DefaultsAreLoopbackAndLocalFile) {
  auto c = ResolveConfig({});
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->listen, "127.0.0.1:50051");
  EXPECT_EQ(c->db, "./motiondb.sqlite");
  EXPECT_EQ(c->log_format, "text");
}

TEST(Config, FlagsBeatEnvironmentBeatFile) {
  ConfigSources s;
  s.file = {{"listen", "127.0.0.1:1"}, {"db", "file.sqlite"}, {"max_frames", "10"}};
  s.env = {{"listen", "127.0.0.1:2"}, {"db", "env.sqlite"}};
  s.flags = {{"listen", "127.0.0.1:3"}};
  auto c = ResolveConfig(s);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->listen, "127.0.0.1:3");  // flag
  EXPECT_EQ(c->db, "env.sqlite");       // environment over file
  EXPECT_EQ(c->max_frames, 10);         // file over default
}

TEST(Config, EnvironmentNamesAreMotiondbUpperCase) {
  std::map<std::string, std::string> fake = {
      {"MOTIONDB_MAX_CLIP_BYTES", "1234"}, {"MOTIONDB_LOG_FORMAT", "json"}, {"OTHER", "x"}};
  auto env = ConfigFromEnvironment([&](const char* name) -> const char* {
    auto it = fake.find(name);
    return it == fake.end() ? nullptr : it->second.c_str();
  });
  EXPECT_EQ(env.size(), 2u);
  ConfigSources s;
  s.env = env;
  auto c = ResolveConfig(s);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->max_clip_bytes, 1234);
  EXPECT_EQ(c->log_format, "json");
}

TEST(Config, EnvNameAndFlagNameOfEveryKey) {
  EXPECT_EQ(ConfigEnvName("tokens_file"), "MOTIONDB_TOKENS_FILE");
  EXPECT_EQ(ConfigFlagName("tokens_file"), "--tokens-file");
  for (const std::string& key : ConfigKeys()) {
    // The variable the help names is the one ConfigFromEnvironment reads.
    const std::string name = ConfigEnvName(key);
    auto env = ConfigFromEnvironment(
        [&](const char* n) -> const char* { return name == n ? "x" : nullptr; });
    EXPECT_EQ(env.count(key), 1u) << name;
  }
  ServerConfig defaults;
  EXPECT_EQ(defaults.max_values, 64'000'000);
  EXPECT_EQ(defaults.upload_idle_timeout_seconds, 30);
  EXPECT_EQ(defaults.max_upload_memory_bytes, 4ll << 30);
}

// The upload budget holds at least one upload at the caps, so every clip they accept can be
// stored; 0 turns it off.
TEST(Config, UploadBudgetHoldsOneUploadAtTheCaps) {
  ConfigSources s;
  s.flags = {{"max_clip_bytes", "1000"}, {"max_values", "100"}};
  s.flags["max_upload_memory_bytes"] = "3399";  // 1000 + 24 x 100 = 3400
  auto low = ResolveConfig(s);
  ASSERT_FALSE(low.ok());
  EXPECT_EQ(low.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(low.status().message().find("max_clip_bytes + 24 x max_values = 3400"),
            std::string::npos)
      << low.status().message();
  for (const char* ok : {"3400", "0"}) {
    s.flags["max_upload_memory_bytes"] = ok;
    auto c = ResolveConfig(s);
    ASSERT_TRUE(c.ok()) << ok << ": " << c.status().ToString();
    EXPECT_EQ(c->max_upload_memory_bytes, std::stoll(ok));
  }
  // The default budget fits the largest caps a backend can store.
  ConfigSources largest;
  largest.flags = {{"max_clip_bytes", "1000000000"}, {"max_values", "117647056"}};
  EXPECT_TRUE(ResolveConfig(largest).ok());
}

TEST(Config, FileParsesJsonWithCommentsAndRejectsUnknownKeys) {
  auto ok = ParseConfigFile(R"({ // the daemon
      "listen": "127.0.0.1:7000", "max_frames": 500 })");
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->at("listen"), "127.0.0.1:7000");
  EXPECT_EQ(ok->at("max_frames"), "500");

  auto typo = ParseConfigFile(R"({"max_frame": 5})");
  ASSERT_FALSE(typo.ok());
  EXPECT_EQ(typo.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(typo.status().message().find("max_frame"), std::string::npos);

  EXPECT_FALSE(ParseConfigFile("[1, 2]").ok());
  EXPECT_FALSE(ParseConfigFile("{ not json").ok());
  EXPECT_FALSE(ParseConfigFile(R"({"listen": ["a"]})").ok());
}

// Every invalid value is rejected with the key and where it came from.
TEST(Config, ValidityMatrix) {
  const std::pair<const char*, const char*> bad[] = {
      {"listen", "nocolon"},
      {"listen", ""},
      {"db", ""},
      {"log_format", "xml"},
      {"log_level", "loud"},
      {"max_message_bytes", "100"},
      {"max_message_bytes", "abc"},
      {"max_clip_bytes", "0"},
      {"max_clip_bytes", "-5"},
      {"max_frames", "1e6"},
      {"max_frames", "0"},
      // Caps a backend could not store (storage/motion_codec.h kMaxStoredMotionValues).
      {"max_clip_bytes", "1000000001"},
      {"max_values", "117647057"},
      {"max_values", "0"},
      {"upload_idle_timeout_seconds", "-1"},
      {"max_upload_memory_bytes", "-1"},
      {"shutdown_grace_seconds", "-1"},
      {"sqlite_synchronous", "lazy"},
      {"reader_connections", "0"},
      {"reader_connections", "12x"},
      {"no_such_key", "1"},
  };
  for (const auto& [key, value] : bad) {
    ConfigSources s;
    s.flags = {{key, value}};
    auto c = ResolveConfig(s);
    ASSERT_FALSE(c.ok()) << key << "=" << value;
    EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument);
    std::string flag = std::string("--") + key;
    for (char& ch : flag) {
      if (ch == '_') ch = '-';
    }
    EXPECT_NE(c.status().message().find(flag), std::string::npos) << c.status().message();
  }
}

TEST(Config, MissingFileIsNotFound) {
  auto r = LoadConfigFile("/nonexistent/motiondbd.json");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace motiondb::server
