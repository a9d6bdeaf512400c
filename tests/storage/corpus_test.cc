// The repository over the real corpus: every file stored through the engine's reader and
// analysis, read back exactly, and the paper index checked against the engine's own verdict.
#include <gtest/gtest.h>

#include <chrono>
#include <iostream>
#include <set>

#include "engine/bvh_reader.h"
#include "engine/signature.h"
#include "engine/similarity.h"
#include "storage/content_id.h"
#include "storage/sqlite/sqlite_repository.h"
#include "tests/storage/storage_fixtures.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

class CorpusStorageTest : public ::testing::TestWithParam<testing::Backend> {};

TEST_P(CorpusStorageTest, WholeCorpusRoundTripsAndPaperIndexAgreesWithEngine) {
  MOTIONDB_REQUIRE_CORPUS();
  testing::TestLibrary library(GetParam());
  MOTIONDB_REQUIRE_BACKEND(library);
  const auto files = testing::CorpusFiles();
  ASSERT_GE(files.size(), 100u);
  Result<std::unique_ptr<Repository>> opened = library.Open();
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  Repository& repo = **opened;

  struct Stored {
    std::string id;
    std::string path;
    Signature signature;
    bool bandai = false;
  };
  std::vector<Stored> stored;
  std::set<std::string> ids;
  std::int64_t frames = 0;
  std::int64_t source_bytes = 0;
  Clock::duration put_time{};
  for (const auto& path : files) {
    const std::string bytes = testing::ReadFile(path);
    Result<Clip> clip = ReadBvh(bytes);
    ASSERT_TRUE(clip.ok()) << path << ": " << clip.status().ToString();
    Result<Signature> sig = Analyze(*clip);
    ASSERT_TRUE(sig.ok()) << path << ": " << sig.status().ToString();
    NewClip in;
    in.name = path.filename().string();
    in.tags = {{"set", path.parent_path().filename().string()}};
    in.source = bytes;
    in.clip = std::move(*clip);
    in.signature = *sig;
    const auto t0 = Clock::now();
    Result<PutResult> put = repo.PutClip(in);
    put_time += Clock::now() - t0;
    ASSERT_TRUE(put.ok()) << path << ": " << put.status().ToString();
    EXPECT_EQ(put->created, ids.insert(put->id).second) << path;
    if (put->created) {
      frames += in.clip.motion.frames;
      source_bytes += static_cast<std::int64_t>(bytes.size());
    }
    const bool bandai = path.string().find("bandai") != std::string::npos;
    stored.push_back({put->id, path.string(), std::move(*sig), bandai});
  }

  Result<RepositoryStats> stats = repo.GetStats();
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->clips, static_cast<std::int64_t>(ids.size()));
  EXPECT_EQ(stats->total_frames, frames);

  // Motion comes back bit-identical to a fresh parse, and the source byte for byte.
  for (const Stored& s : stored) {
    const std::string bytes = testing::ReadFile(s.path);
    Result<Clip> parsed = ReadBvh(bytes);
    ASSERT_TRUE(parsed.ok());
    Result<Clip> back = repo.GetClipData(s.id);
    ASSERT_TRUE(back.ok()) << s.path << ": " << back.status().ToString();
    testing::ExpectSameClip(*parsed, *back);
    EXPECT_EQ(*repo.GetClipSource(s.id), bytes) << s.path;
    testing::ExpectSameSignature(s.signature, repo.GetClip(s.id)->signature);
  }

  // Within one rig (Bandai: all joint names shared) the index by major names must return
  // exactly the clips the engine's Compare calls similar.
  std::size_t similar_pairs = 0;
  Clock::duration index_time{}, scan_time{};
  for (const Stored& a : stored) {
    if (!a.bandai) continue;
    const auto t0 = Clock::now();
    Result<std::vector<PaperCandidate>> found = repo.FindPaperSimilar(a.signature);
    index_time += Clock::now() - t0;
    ASSERT_TRUE(found.ok());
    std::set<std::string> got;
    for (const PaperCandidate& c : *found) got.insert(c.id);
    std::set<std::string> expected;
    for (const Stored& b : stored) {
      if (b.bandai && Compare(a.signature, b.signature).similar) expected.insert(b.id);
    }
    EXPECT_EQ(got, expected) << a.path;
    similar_pairs += got.size();
    // The alternative the index replaces: decoding every stored signature.
    const auto t1 = Clock::now();
    std::size_t scanned = 0;
    ASSERT_TRUE(repo.ForEachSignature(SignatureSettings::Of(a.signature),
                                      [&](std::string_view, const Signature& s) {
                                        scanned += Compare(a.signature, s).similar;
                                        return Status::Ok();
                                      })
                    .ok());
    scan_time += Clock::now() - t1;
  }
  EXPECT_GT(similar_pairs, 90u) << "every clip is similar to itself at least";
  std::cout << "[ figures  ] " << testing::BackendName(GetParam()) << ": " << ids.size()
            << " clips, " << source_bytes << " source bytes, " << frames
            << " frames; PutClip total " << Ms(put_time) << " ms; database "
            << stats->database_bytes << " bytes; 90 paper queries: index " << Ms(index_time)
            << " ms vs full decode+Compare scan " << Ms(scan_time) << " ms; similar pairs "
            << similar_pairs << "\n";
}

INSTANTIATE_TEST_SUITE_P(Backends, CorpusStorageTest,
                         ::testing::Values(testing::Backend::kSqlite, testing::Backend::kPostgres),
                         testing::BackendParamName);

}  // namespace
}  // namespace motiondb
