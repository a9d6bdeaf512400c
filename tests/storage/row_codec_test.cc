// storage/row_codec.h: parent-id lists, source ranges, and the ClipInfo decoded from a row of
// kInfoColumns (through a row type with the accessors both backends' rows have).
#include "storage/row_codec.h"

#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

namespace motiondb {
namespace {

// A row of text, integer and real columns; nullopt is NULL.
struct FakeRow {
  std::vector<std::optional<std::string>> cols;
  std::string_view Text(int c) const { return *cols[c]; }
  std::int64_t Int(int c) const { return std::stoll(*cols[c]); }
  double Double(int c) const { return std::stod(*cols[c]); }
  bool IsNull(int c) const { return !cols[c].has_value(); }
};

TEST(RowCodecTest, ParentIdsSplitOnCommas) {
  EXPECT_EQ(SplitParentIds(""), std::vector<std::string>{});
  EXPECT_EQ(SplitParentIds("a"), std::vector<std::string>{"a"});
  EXPECT_EQ(SplitParentIds("a,b"), (std::vector<std::string>{"a", "b"}));
}

TEST(RowCodecTest, SourceRangeIsClippedToTheEnd) {
  EXPECT_EQ(SourceRange("abcdef", 0, 0, /*whole=*/true), "abcdef");
  EXPECT_EQ(SourceRange("abcdef", 2, 3, false), "cde");
  EXPECT_EQ(SourceRange("abcdef", 4, 10, false), "ef");
  EXPECT_EQ(SourceRange("abcdef", 6, 10, false), "");
  EXPECT_EQ(SourceRange("abcdef", 60, 10, false), "");
  EXPECT_EQ(SourceRange("abcdef", 0, 6, false), "abcdef");
  EXPECT_EQ(SourceRange("abcdef", 1, 0, false), "");
}

TEST(RowCodecTest, ClipInfoFromItsColumns) {
  const std::string id(64, 'a');
  const std::string skeleton(64, 'b');
  FakeRow row{{"x", id, "walk", "120", "0.5", "22", "69", skeleton, "1700000000000", "4096",
               std::string(64, 'c') + "," + std::string(64, 'd'), "{\"cut_a\":3}", "1"}};
  const ClipInfo info = ReadClipInfo(row, /*first=*/1);  // column 0 is not the clip's
  EXPECT_EQ(info.id, id);
  EXPECT_EQ(info.name, "walk");
  EXPECT_EQ(info.frames, 120);
  EXPECT_EQ(info.frame_time, 0.5);
  EXPECT_EQ(info.joints, 22);
  EXPECT_EQ(info.channels, 69);
  EXPECT_EQ(info.skeleton_id, skeleton);
  EXPECT_EQ(info.created_unix_ms, 1700000000000);
  EXPECT_EQ(info.byte_size, 4096);
  ASSERT_TRUE(info.provenance.has_value());
  EXPECT_EQ(info.provenance->parent_ids,
            (std::vector<std::string>{std::string(64, 'c'), std::string(64, 'd')}));
  EXPECT_EQ(info.provenance->parameters_json, "{\"cut_a\":3}");
  EXPECT_EQ(info.reader_version, 1);
  EXPECT_TRUE(info.tags.empty());

  // No provenance, and a reader version stored as NULL (rows older than schema version 3).
  row.cols[10] = std::nullopt;
  row.cols[11] = std::nullopt;
  row.cols[12] = std::nullopt;
  const ClipInfo plain = ReadClipInfo(row, 1);
  EXPECT_FALSE(plain.provenance.has_value());
  EXPECT_EQ(plain.reader_version, 0);
}

TEST(RowCodecTest, CorruptBlobsAreInternalErrors) {
  const std::string id(64, 'e');
  const std::string truncated("\x01", 1);  // format version 1, then nothing
  Result<Clip> clip = DecodeClipData(id, truncated, truncated);
  ASSERT_FALSE(clip.ok());
  EXPECT_EQ(clip.status().code(), StatusCode::kInternal);
  Result<StoredSkeleton> skeleton = DecodeSkeleton(id, truncated, "rig", "");
  ASSERT_FALSE(skeleton.ok());
  EXPECT_EQ(skeleton.status().code(), StatusCode::kInternal);
}

}  // namespace
}  // namespace motiondb
