// server/text_validation: UTF-8 and control-character checks, and the field checks built on it.
#include "server/text_validation.h"

#include <gtest/gtest.h>

#include <string>

namespace motiondb::server {
namespace {

std::string B(std::initializer_list<int> bytes) {
  std::string s;
  for (int b : bytes) s.push_back(static_cast<char>(b));
  return s;
}

TEST(TextProblem, AcceptsValidUtf8) {
  for (const std::string& s :
       {std::string(), std::string("walk_01.bvh"), std::string("Bip01 L Thigh"),
        std::string("caf\xC3\xA9"), std::string("\xE6\xAD\xA9\xE3\x81\x8F"),  // 歩く
        std::string("\xF0\x9F\x8F\x83"),                                      // U+1F3C3
        std::string("\xEF\xBF\xBD"), std::string("\xF4\x8F\xBF\xBF"),         // U+FFFD, U+10FFFF
        std::string("\xC2\xA0")}) {                                           // U+00A0
    EXPECT_EQ(TextProblem(s), "") << s;
  }
}

TEST(TextProblem, NamesTheFirstBadByte) {
  struct Case {
    std::string text;
    std::string problem;
  };
  const std::vector<Case> cases = {
      {std::string("a\0b", 3), "control character U+0000 at byte 2"},
      {"a\nb", "control character U+000A at byte 2"},
      {"\t", "control character U+0009 at byte 1"},
      {"ab\x1b[31m", "control character U+001B at byte 3"},
      {"x\x7f", "control character U+007F at byte 2"},
      {"x\xC2\x85", "control character U+0085 at byte 2"},  // NEL, a C1 control
      {"\xFF", "invalid UTF-8 at byte 1"},
      {"ab\x80", "invalid UTF-8 at byte 3"},  // lone continuation byte
      {"\xC3", "invalid UTF-8 at byte 1 (truncated sequence)"},
      {"\xC3(", "invalid UTF-8 at byte 2"},                              // bad continuation
      {"\xC0\xAF", "invalid UTF-8 at byte 1"},                           // overlong '/'
      {"\xE0\x80\xAF", "invalid UTF-8 at byte 1 (overlong"},             // overlong, 3 bytes
      {"\xED\xA0\x80", "invalid UTF-8 at byte 1 (overlong, surrogate"},  // U+D800
      {"\xF4\x90\x80\x80", "invalid UTF-8 at byte 1 (overlong, surrogate or too large)"},
      {"\xF5\x80\x80\x80", "invalid UTF-8 at byte 1"},
      {B({'o', 'k', 0xE6, 0xAD}), "invalid UTF-8 at byte 3 (truncated sequence)"},
  };
  for (const auto& c : cases) {
    EXPECT_NE(TextProblem(c.text).find(c.problem), std::string::npos)
        << "got: " << TextProblem(c.text) << "\nwant: " << c.problem;
  }
}

TEST(ValidateClipName, CapsAndMessages) {
  EXPECT_TRUE(ValidateClipName("name", "walk.bvh").ok());
  EXPECT_TRUE(ValidateClipName("name", std::string(1024, 'n')).ok());
  struct Case {
    std::string name, message;
  };
  for (const Case& c : std::vector<Case>{
           {"",
            "name: clip name must be 1-1024 bytes without NUL or other control characters, "
            "in UTF-8; it is empty"},
           {std::string(1025, 'n'), "; it has 1025 bytes"},
           {std::string("a\0b", 3), "clip name must be 1-1024 bytes without NUL"},
           {"walk\r\n", "control character U+000D at byte 5"},
           {"walk\xFF.bvh", "invalid UTF-8 at byte 5"}}) {
    grpc::Status s = ValidateClipName("name", c.name);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(s.error_message().find(c.message), std::string::npos)
        << "got: " << s.error_message() << "\nwant: " << c.message;
  }
  EXPECT_EQ(ValidateClipName("store_name", "").error_message().find("store_name: "), 0u);
}

TEST(ValidateNamePrefix, EmptyIsFine) {
  EXPECT_TRUE(ValidateNamePrefix("").ok());
  EXPECT_TRUE(ValidateNamePrefix("bandai/").ok());
  EXPECT_NE(ValidateNamePrefix(std::string(1025, 'p')).error_message().find("at most 1024"),
            std::string::npos);
  EXPECT_NE(ValidateNamePrefix("a\x01").error_message().find(
                "name_prefix: must be UTF-8 without control characters; control character U+0001"),
            std::string::npos);
}

TEST(ValidateTagValues, NamesTheTag) {
  google::protobuf::Map<std::string, std::string> tags;
  tags["style"] = "angry";
  tags["note"] = "caf\xC3\xA9";
  EXPECT_TRUE(ValidateTagValues(tags).ok());
  tags["bad"] = "x\ny";
  grpc::Status s = ValidateTagValues(tags);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("tag \"bad\": value must be UTF-8 without NUL or other control "
                                   "characters; control character U+000A at byte 2"),
            std::string::npos)
      << s.error_message();
  google::protobuf::Map<std::string, std::string> odd_key;
  odd_key[std::string("k\x1b") + std::string(100, 'k')] = "\xFF";
  s = ValidateTagValues(odd_key);
  EXPECT_NE(s.error_message().find("tag \"k?kkk"), std::string::npos) << s.error_message();
  EXPECT_LT(s.error_message().size(), 200u) << "a long key is cut in the message";
}

TEST(ValidatePageToken, HexOfBoundedLength) {
  EXPECT_TRUE(ValidatePageToken("").ok());
  EXPECT_TRUE(ValidatePageToken("0123456789abcdef").ok());
  EXPECT_TRUE(ValidatePageToken(std::string(kMaxPageTokenBytes, 'a')).ok());
  grpc::Status s = ValidatePageToken(std::string(kMaxPageTokenBytes + 1, 'a'));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("page token was not issued by this server (4097 bytes"),
            std::string::npos)
      << s.error_message();
  s = ValidatePageToken("not-a-token");
  EXPECT_NE(s.error_message().find("page token was not issued by this server for this query "
                                   "(byte 1 is not a lowercase hex digit)"),
            std::string::npos)
      << s.error_message();
  EXPECT_FALSE(ValidatePageToken("ABCDEF").ok());
  EXPECT_FALSE(ValidatePageToken(std::string("ab\0", 3)).ok());
}

}  // namespace
}  // namespace motiondb::server
