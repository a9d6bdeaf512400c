// Stored clip sources (storage/source_codec.h): zstd for small and medium clips, raw above
// 1 MiB (on SQLite from 1 MiB a file beside the library, sqlite/source_files.h) and for rows
// written before schema v5; every read is byte-exact, and a damaged
// compressed row is an error naming the clip, never a crash.
#include "storage/source_codec.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "storage/content_id.h"
#include "storage/sqlite/source_files.h"
#include "storage/sqlite/sqlite_handle.h"
#include "tests/storage/storage_fixtures.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

std::string RandomBytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(rng());
  return s;
}

// BVH-like text of about `n` bytes (compresses well, like the real files).
std::string BvhLikeText(std::size_t n) {
  std::string s = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n}\nMOTION\nFrames: 1\n";
  for (int i = 0; s.size() < n; ++i) s += std::to_string(i * 0.37) + " 12.5 -3.25\n";
  s.resize(n);
  return s;
}

TEST(SourceCodecTest, CompressesWhereItPaysAndRoundTrips) {
  const std::string small = BvhLikeText(kMinCompressedSourceBytes - 1);
  EXPECT_EQ(EncodeSource(small).codec, SourceCodec::kRaw) << "below the size where it pays";
  const std::string large = BvhLikeText(kMaxCompressedSourceBytes + 1);
  EXPECT_EQ(EncodeSource(large).codec, SourceCodec::kRaw) << "large clips stay raw";
  const std::string noise = RandomBytes(64 << 10, 7);
  EXPECT_EQ(EncodeSource(noise).codec, SourceCodec::kRaw) << "incompressible stays raw";

  for (std::size_t n :
       {kMinCompressedSourceBytes, std::size_t{41 << 10}, kMaxCompressedSourceBytes}) {
    const std::string text = BvhLikeText(n);
    EncodedSource e = EncodeSource(text);
    ASSERT_EQ(e.codec, SourceCodec::kZstd) << n;
    EXPECT_LT(e.bytes.size(), text.size() - text.size() / 8) << n;
    Result<std::string> back = DecodeSource(e.bytes, static_cast<std::int64_t>(n), "id");
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(*back, text);
  }
}

TEST(SourceCodecTest, OneEncoderServesManySourcesAsFreshOnesWould) {
  // Its context carries nothing from one frame to the next: not after a source that did not
  // pay (a failed compression) either.
  SourceEncoder encoder;
  const std::vector<std::string> sources = {BvhLikeText(41 << 10), RandomBytes(64 << 10, 3),
                                            BvhLikeText(2000), BvhLikeText(300 << 10),
                                            BvhLikeText(41 << 10)};
  for (std::size_t i = 0; i < sources.size(); ++i) {
    const EncodedSource shared = encoder.Encode(sources[i]);
    const EncodedSource fresh = EncodeSource(sources[i]);
    EXPECT_EQ(shared.codec, fresh.codec) << i;
    EXPECT_EQ(shared.bytes, fresh.bytes) << i;
    if (shared.codec != SourceCodec::kZstd) continue;
    Result<std::string> back =
        DecodeSource(shared.bytes, static_cast<std::int64_t>(sources[i].size()), "id");
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(*back, sources[i]) << i;
  }
}

TEST(SourceCodecTest, DamagedFramesAreCorruptErrorsNamingTheClip) {
  const std::string text = BvhLikeText(20000);
  const EncodedSource e = EncodeSource(text);
  ASSERT_EQ(e.codec, SourceCodec::kZstd);
  const std::int64_t size = static_cast<std::int64_t>(text.size());
  auto expect_corrupt = [&](std::string_view stored, std::int64_t byte_size, const char* what) {
    Result<std::string> r = DecodeSource(stored, byte_size, "clip-xyz");
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_EQ(r.status().code(), StatusCode::kInternal) << what;
    EXPECT_NE(r.status().message().find("corrupt stored source of clip clip-xyz"),
              std::string::npos)
        << what << ": " << r.status().message();
  };
  expect_corrupt("", size, "empty");
  expect_corrupt(text, size, "raw text marked zstd");
  expect_corrupt(std::string_view(e.bytes).substr(0, e.bytes.size() / 2), size, "truncated");
  expect_corrupt(e.bytes + "x", size, "trailing byte");
  expect_corrupt(e.bytes, size + 1, "wrong byte_size");
  expect_corrupt(e.bytes, -1, "negative byte_size");
  expect_corrupt(e.bytes, std::int64_t{1} << 40, "byte_size above the compressed limit");
  // Every single-byte flip of the frame body: the XXH64 checksum or the format catches it.
  for (std::size_t i = 6; i < e.bytes.size(); i += 97) {
    std::string bad = e.bytes;
    bad[i] = static_cast<char>(bad[i] ^ 0x20);
    Result<std::string> r = DecodeSource(bad, size, "clip-xyz");
    if (r.ok()) {
      ADD_FAILURE() << "flip at " << i << " decoded without an error";
    } else {
      EXPECT_EQ(r.status().code(), StatusCode::kInternal);
    }
  }
  EXPECT_FALSE(CheckSourceCodec(2, "c").ok());
  EXPECT_TRUE(CheckSourceCodec(0, "c").ok());
  EXPECT_TRUE(CheckSourceCodec(1, "c").ok());
}

class SourceStorageTest : public ::testing::TestWithParam<testing::Backend> {
 protected:
  // The stored codec of one clip's source row, read on a connection of its own.
  std::int64_t StoredCodec(const testing::TestLibrary& library, const std::string& id) {
    if (library.backend() == testing::Backend::kSqlite) {
      Result<Database> db = Database::Open(library.locator(), SQLITE_OPEN_READONLY, 1000);
      if (!db.ok()) return -1;
      Result<Statement> st = db->Prepare("SELECT codec FROM clip_sources WHERE clip_id = ?1");
      if (!st.ok()) return -1;
      st->BindText(1, id);
      Result<bool> row = st->Step();
      return row.ok() && *row ? st->Int(0) : -1;
    }
    Result<PgConnection> c = library.Connect();
    if (!c.ok()) return -1;
    Result<PgResult> r =
        c->Exec("SELECT codec FROM clip_sources WHERE clip_id = $1", PgParams().Text(id));
    return r.ok() && r->rows() == 1 ? r->Int(0, 0) : -1;
  }

  // Rewrites one clip's stored source bytes (and codec) behind the repository's back.
  void Damage(const testing::TestLibrary& library, const std::string& id, std::string_view bytes,
              int codec) {
    if (library.backend() == testing::Backend::kSqlite) {
      Result<Database> db = Database::Open(library.locator(), SQLITE_OPEN_READWRITE, 1000);
      ASSERT_TRUE(db.ok());
      Result<Statement> st =
          db->Prepare("UPDATE clip_sources SET bytes = ?2, codec = ?3 WHERE clip_id = ?1");
      ASSERT_TRUE(st.ok());
      st->BindText(1, id).BindBlob(2, bytes).BindInt(3, codec);
      ASSERT_TRUE(st->Run().ok());
      return;
    }
    Result<PgConnection> c = library.Connect();
    ASSERT_TRUE(c.ok());
    Result<PgResult> r =
        c->Exec("UPDATE clip_sources SET bytes = $2, codec = $3 WHERE clip_id = $1",
                PgParams().Text(id).Bytea(bytes).Int4(codec));
    ASSERT_TRUE(r.ok()) << r.status().ToString();
  }
};

NewClip SourceOnly(std::string source, unsigned seed) {
  NewClip n;
  n.name = "source_" + std::to_string(seed);
  n.source = std::move(source);
  n.clip = testing::MakeClip(3, 4, seed);
  n.signature = testing::MakeSignature(n.clip, {0, 1}, 2.0, 0.5, seed);
  return n;
}

// Every corpus file's bytes through PutClips, then GetClipSource and ReadClipSource in chunks
// that straddle everything: byte-exact, compressed exactly where the codec says it pays.
// (The motion and signature are small fixtures: the source path is what is tested here.)
TEST_P(SourceStorageTest, EveryCorpusFileRoundTripsByteExact) {
  MOTIONDB_REQUIRE_CORPUS();
  testing::TestLibrary library(GetParam());
  MOTIONDB_REQUIRE_BACKEND(library);
  Result<std::unique_ptr<Repository>> opened = library.Open();
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  Repository& repo = **opened;
  const auto files = testing::CorpusFiles();
  ASSERT_GE(files.size(), 100u);
  std::vector<std::string> sources;
  for (const auto& path : files) sources.push_back(testing::ReadFile(path));
  int compressed = 0;
  for (std::size_t first = 0; first < sources.size(); first += 16) {
    std::vector<NewClip> batch;
    for (std::size_t i = first; i < std::min(sources.size(), first + 16); ++i) {
      batch.push_back(SourceOnly(sources[i], static_cast<unsigned>(i)));
    }
    std::vector<Result<PutResult>> put = repo.PutClips(batch);
    ASSERT_EQ(put.size(), batch.size());
    for (std::size_t k = 0; k < batch.size(); ++k) {
      const std::string& bytes = sources[first + k];
      const std::string& path = files[first + k].string();
      ASSERT_TRUE(put[k].ok()) << path << ": " << put[k].status().ToString();
      const std::string& id = put[k]->id;
      EXPECT_EQ(id, ContentId(bytes)) << "the id stays the SHA-256 of the original bytes";
      const bool pays =
          bytes.size() >= kMinCompressedSourceBytes && bytes.size() <= kMaxCompressedSourceBytes;
      // Past the compressed sizes: raw in its row, or on SQLite a file beside the library.
      const std::int64_t large =
          GetParam() == testing::Backend::kSqlite && bytes.size() >= kSourceFileMinBytes
              ? static_cast<std::int64_t>(SourceCodec::kFile)
              : 0;
      const std::int64_t codec = StoredCodec(library, id);
      EXPECT_EQ(codec, pays ? 1 : large) << path << " (" << bytes.size() << " bytes)";
      compressed += codec == 1;
      Result<std::string> whole = repo.GetClipSource(id);
      ASSERT_TRUE(whole.ok()) << path << ": " << whole.status().ToString();
      EXPECT_TRUE(*whole == bytes) << path;
      // Compressed rows: chunks of an odd size that straddle everything (a raw row's ranged
      // read is the old path: one range in the middle).
      const std::int64_t size = static_cast<std::int64_t>(bytes.size());
      if (pays) {
        const std::int64_t chunk = 300007;
        std::string joined;
        for (std::int64_t at = 0; at < size; at += chunk) {
          Result<std::string> part = repo.ReadClipSource(id, at, chunk);
          ASSERT_TRUE(part.ok()) << path << ": " << part.status().ToString();
          joined += *part;
        }
        EXPECT_TRUE(joined == bytes) << path;
      } else {
        Result<std::string> part = repo.ReadClipSource(id, size / 2, 4096);
        ASSERT_TRUE(part.ok()) << path << ": " << part.status().ToString();
        EXPECT_TRUE(*part == bytes.substr(size / 2, 4096)) << path;
      }
      Result<std::string> probe = repo.ReadClipSource(id, 0, 0);  // "still stored?"
      ASSERT_TRUE(probe.ok()) << path;
      EXPECT_TRUE(probe->empty());
      Result<std::string> past = repo.ReadClipSource(id, bytes.size() + 10, 100);
      ASSERT_TRUE(past.ok());
      EXPECT_TRUE(past->empty());
      EXPECT_EQ(repo.GetClip(id)->info.byte_size, static_cast<std::int64_t>(bytes.size()));
    }
  }
  EXPECT_GT(compressed, 50) << "most corpus files are below 1 MiB";
}

TEST_P(SourceStorageTest, DamagedCompressedRowIsAnErrorNamingTheClip) {
  testing::TestLibrary library(GetParam());
  MOTIONDB_REQUIRE_BACKEND(library);
  Result<std::unique_ptr<Repository>> opened = library.Open();
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  Repository& repo = **opened;
  const std::string text = BvhLikeText(30000);
  Result<PutResult> put = repo.PutClip(SourceOnly(text, 1));
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  const std::string id = put->id;
  ASSERT_EQ(StoredCodec(library, id), 1);
  const EncodedSource good = EncodeSource(text);

  auto expect_corrupt = [&](const char* what) {
    Result<std::string> whole = repo.GetClipSource(id);
    ASSERT_FALSE(whole.ok()) << what;
    EXPECT_EQ(whole.status().code(), StatusCode::kInternal) << what;
    EXPECT_NE(whole.status().message().find(id), std::string::npos)
        << what << ": " << whole.status().message();
    Result<std::string> part = repo.ReadClipSource(id, 100, 1000);
    ASSERT_FALSE(part.ok()) << what;
    EXPECT_EQ(part.status().code(), StatusCode::kInternal) << what;
  };
  std::string flipped = good.bytes;
  flipped[flipped.size() / 2] = static_cast<char>(flipped[flipped.size() / 2] ^ 0x01);
  Damage(library, id, flipped, 1);
  expect_corrupt("a flipped byte");
  Damage(library, id, std::string_view(good.bytes).substr(0, 40), 1);
  expect_corrupt("truncated");
  Damage(library, id, text, 1);
  expect_corrupt("raw bytes marked zstd");
  // Restored: readable again (the error came from the row, not from a broken repository).
  Damage(library, id, good.bytes, 1);
  Result<std::string> back = repo.GetClipSource(id);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(*back, text);
  // A raw row (as written before the codec column) reads as it is.
  Damage(library, id, text, 0);
  EXPECT_EQ(*repo.GetClipSource(id), text);
  EXPECT_EQ(*repo.ReadClipSource(id, 5, 10), text.substr(5, 10));
}

INSTANTIATE_TEST_SUITE_P(Backends, SourceStorageTest,
                         ::testing::Values(testing::Backend::kSqlite, testing::Backend::kPostgres),
                         testing::BackendParamName);

}  // namespace
}  // namespace motiondb
