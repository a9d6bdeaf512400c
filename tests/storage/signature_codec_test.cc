#include "storage/signature_codec.h"

#include <gtest/gtest.h>

#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

TEST(SignatureCodecTest, RoundTripsEveryField) {
  Clip clip = testing::MakeClip(9, 20, 4);
  Signature s = testing::MakeSignature(clip, {1, 4, 7}, 3.25, 0.5);
  s.mode = EnergyMode::kEuler;
  s.normalization = EnergyNormalization::kNone;
  s.requested_clusters = 4;
  s.version = 7;
  s.mapping.rig = "bandai";
  const std::string blob = EncodeSignature(s);
  EXPECT_EQ(blob[0], kSignatureCodecVersion);
  Result<Signature> back = DecodeSignature(blob);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  testing::ExpectSameSignature(s, *back);
  EXPECT_TRUE(std::isinf(back->grouping.limits[0].upper));
}

TEST(SignatureCodecTest, ReadsVersion1BlobsWithoutMissingSlots) {
  Clip clip = testing::MakeClip(4, 5, 4);
  Signature s = testing::MakeSignature(clip, {0, 2}, 1, 0.1);
  s.missing_slots = {"toe"};
  // Version 1 is version 2 without the trailing missing_slots list (u32 1, u32 3, "toe").
  std::string v1 = EncodeSignature(s);
  v1.resize(v1.size() - (4 + 4 + 3));
  v1[0] = 1;
  Result<Signature> back = DecodeSignature(v1);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(back->missing_slots.empty());
  back->missing_slots = s.missing_slots;
  testing::ExpectSameSignature(s, *back);
  // A version-2 blob cut at the same place is corrupt, not silently accepted.
  std::string cut = EncodeSignature(s);
  cut.resize(cut.size() - (4 + 4 + 3));
  EXPECT_FALSE(DecodeSignature(cut).ok());
}

TEST(SignatureCodecTest, EmptySignatureRoundTrips) {
  Signature s;
  Result<Signature> back = DecodeSignature(EncodeSignature(s));
  ASSERT_TRUE(back.ok());
  testing::ExpectSameSignature(s, *back);
}

TEST(SignatureCodecTest, RejectsCorruption) {
  Clip clip = testing::MakeClip(4, 5, 4);
  const std::string blob = EncodeSignature(testing::MakeSignature(clip, {0}, 1, 0.1));
  for (std::size_t n = 0; n < blob.size(); ++n) {
    EXPECT_FALSE(DecodeSignature(std::string_view(blob).substr(0, n)).ok()) << n;
  }
  EXPECT_FALSE(DecodeSignature(blob + "z").ok());
  std::string bad_mode = blob;
  bad_mode[5] = 9;  // mode byte after codec version and i32 version
  EXPECT_EQ(DecodeSignature(bad_mode).status().code(), StatusCode::kInternal);
  std::string newer = blob;
  newer[0] = kSignatureCodecVersion + 1;
  EXPECT_EQ(DecodeSignature(newer).status().code(), StatusCode::kFailedPrecondition);
  newer[0] = 0;
  EXPECT_EQ(DecodeSignature(newer).status().code(), StatusCode::kFailedPrecondition);
}

TEST(SignatureCodecTest, FeaturesRoundTrip) {
  const std::vector<double> f = {0.0, -1.5, 1e300, 3.0};
  const std::string blob = EncodeFeatures(f);
  EXPECT_EQ(blob.size(), 32u);
  Result<std::vector<double>> back = DecodeFeatures(blob);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, f);
  EXPECT_FALSE(DecodeFeatures(blob.substr(0, 31)).ok());
}

}  // namespace
}  // namespace motiondb
