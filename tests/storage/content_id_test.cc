// Content ids: SHA-256 in lowercase hex, of a whole value or of its pieces.
#include "storage/content_id.h"

#include <gtest/gtest.h>

#include <string>

namespace motiondb {
namespace {

TEST(ContentIdTest, IsTheSha256InLowercaseHex) {
  // FIPS 180-2's test vector for "abc".
  EXPECT_EQ(ContentId("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_TRUE(IsWellFormedId(ContentId("")));
  EXPECT_FALSE(IsWellFormedId(std::string(64, 'A')));
  EXPECT_FALSE(IsWellFormedId(std::string(63, 'a')));
}

TEST(ContentIdTest, PiecesGiveTheIdOfTheWhole) {
  std::string whole;
  for (int i = 0; i < 5000; ++i) whole += std::to_string(i * 7919) + " ";
  for (std::size_t piece : {std::size_t{1}, std::size_t{7}, std::size_t{4096}, whole.size()}) {
    ContentHasher hasher;
    for (std::size_t at = 0; at < whole.size(); at += piece) {
      hasher.Update(std::string_view(whole).substr(at, piece));
      hasher.Update("");  // an empty piece changes nothing
    }
    EXPECT_EQ(hasher.Finish(), ContentId(whole)) << "pieces of " << piece;
    EXPECT_EQ(hasher.Finish(), "") << "a hasher finishes once";
  }
  ContentHasher none;
  EXPECT_EQ(none.Finish(), ContentId(""));
}

}  // namespace
}  // namespace motiondb
