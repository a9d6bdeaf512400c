// server/clip_handle: resolving handles, unique names and made-up names, on a real SQLite
// repository (including a library that holds duplicate names, as one stored before names were
// unique may).
#include "server/clip_handle.h"

#include <gtest/gtest.h>

#include "storage/sqlite/sqlite_repository.h"
#include "tests/storage/storage_fixtures.h"

namespace motiondb::server {
namespace {

NewClip MakeNewClip(const std::string& name, unsigned seed) {
  NewClip c;
  c.name = name;
  c.source = "HIERARCHY clip_handle bytes #" + std::to_string(seed);
  c.clip = testing::MakeClip(4, 20, seed);
  c.signature = testing::MakeSignature(c.clip, {0, 1}, 2.0 + seed, 0.25, seed);
  return c;
}

class ClipHandleTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SqliteOptions o;
    o.path = dir_.File("db.sqlite");
    auto r = SqliteRepository::Open(o);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    repo_ = std::move(*r);
  }
  std::string Put(const std::string& name, unsigned seed) {
    auto r = repo_->PutClip(MakeNewClip(name, seed));
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    return r.ok() ? r->id : "";
  }
  testing::TempDir dir_;
  std::unique_ptr<Repository> repo_;
};

TEST_F(ClipHandleTest, ResolvesIdsPrefixesAndNames) {
  const std::string a = Put("walk", 1);
  Put("run", 2);
  auto full = ResolveClipHandle(*repo_, a, "id");
  ASSERT_TRUE(full.ok());
  EXPECT_EQ(full->id, a);
  EXPECT_EQ(full->name, "");  // a full id is taken without a read
  for (const std::string& h : {a.substr(0, 6), a.substr(0, 12), std::string("walk")}) {
    auto r = ResolveClipHandle(*repo_, h, "id");
    ASSERT_TRUE(r.ok()) << h << ": " << r.status().ToString();
    EXPECT_EQ(*r, (ClipRef{a, "walk"})) << h;
  }
  EXPECT_EQ(ShortId(a), a.substr(0, 12));
}

TEST_F(ClipHandleTest, ValidityMatrix) {
  Put("walk", 1);
  struct Case {
    std::string handle;
    StatusCode code;
    const char* message;
  };
  const Case cases[] = {
      {"", StatusCode::kInvalidArgument, "clip_a_id: a clip handle is required"},
      {std::string(1025, 'x'), StatusCode::kInvalidArgument, "at most 1024 bytes without NUL"},
      {std::string("a\0b", 3), StatusCode::kInvalidArgument, "without NUL"},
      {"nothing", StatusCode::kNotFound,
       "clip_a_id: no clip has the name or id prefix \"nothing\""},
      {"abcde", StatusCode::kNotFound, "an id prefix needs at least 6 hex digits"},
      {"Walk", StatusCode::kNotFound, "\"Walk\""},
  };
  for (const Case& c : cases) {
    auto r = ResolveClipHandle(*repo_, c.handle, "clip_a_id");
    ASSERT_FALSE(r.ok()) << c.handle;
    EXPECT_EQ(r.status().code(), c.code) << c.handle;
    EXPECT_NE(r.status().message().find(c.message), std::string::npos)
        << c.handle << ": " << r.status().message();
  }
}

TEST_F(ClipHandleTest, DuplicateNamesOfAnOlderLibraryAreAmbiguous) {
  // The repository stores what it is given; a library written before names were unique may
  // hold one name twice.
  const std::string a = Put("take", 1);
  const std::string b = Put("take", 2);
  auto r = ResolveClipHandle(*repo_, "take", "id");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  const std::string& m = r.status().message();
  EXPECT_NE(m.find("\"take\" is ambiguous, 2 clips match: "), std::string::npos) << m;
  const std::string first = std::min(a, b), second = std::max(a, b);
  EXPECT_NE(m.find(ShortId(first) + " (take), " + ShortId(second) + " (take)"), std::string::npos)
      << m;
  // Each is still named by its id prefix.
  auto by_prefix = ResolveClipHandle(*repo_, a.substr(0, 12), "id");
  ASSERT_TRUE(by_prefix.ok());
  EXPECT_EQ(by_prefix->id, a);
}

TEST_F(ClipHandleTest, ManyCandidatesAreCutAtTen) {
  for (unsigned k = 0; k < 12; ++k) Put("same", k);
  auto r = ResolveClipHandle(*repo_, "same", "id");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("more than 10 clips match"), std::string::npos)
      << r.status().message();
  EXPECT_NE(r.status().message().find(", and more"), std::string::npos);
}

TEST_F(ClipHandleTest, NamesAreCheckedAndMadeUnique) {
  const std::string a = Put("walk", 1);
  EXPECT_TRUE(CheckNameFree(*repo_, "walk", a).ok());  // the same clip again
  EXPECT_TRUE(CheckNameFree(*repo_, "free", std::string(64, '0')).ok());
  const Status taken = CheckNameFree(*repo_, "walk", std::string(64, '0'));
  EXPECT_EQ(taken.code(), StatusCode::kAlreadyExists);
  EXPECT_NE(taken.message().find("(" + ShortId(a) + ")"), std::string::npos) << taken.message();

  auto free = FreeName(*repo_, "blend(a,b)");
  ASSERT_TRUE(free.ok());
  EXPECT_EQ(*free, "blend(a,b)");
  Put("blend(a,b)", 2);
  Put("blend(a,b) (2)", 3);
  free = FreeName(*repo_, "blend(a,b)");
  ASSERT_TRUE(free.ok());
  EXPECT_EQ(*free, "blend(a,b) (3)");
  // A long made-up name keeps room for its suffix within the name limit.
  const std::string long_name(kMaxClipNameBytes, 'n');
  Put(long_name.substr(0, kMaxClipNameBytes - 8), 4);
  free = FreeName(*repo_, long_name);
  ASSERT_TRUE(free.ok());
  EXPECT_LE(free->size(), kMaxClipNameBytes);
  EXPECT_EQ(free->substr(free->size() - 4), " (2)");
}

}  // namespace
}  // namespace motiondb::server
