// BVH reader: the malformed catalogue (tests/data/bad/EXPECTED.tsv), generated hostile inputs,
// caps, the positive fixtures in tests/data/bvh/, and no crash on truncations and byte flips.
#include "engine/bvh_reader.h"

#include <fast_float/fast_float.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "engine/bvh_lexer.h"
#include "engine/bvh_writer.h"
#include "tests/test_support.h"

// GCC cannot see that the replaced operator new below pairs with the replaced operator delete.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

// The largest single allocation made since the last reset, to prove that a declared frame count
// is never used to allocate. Replacing operator new applies to the whole test binary; it only
// records a maximum and otherwise behaves as the default (malloc / free, also under ASan).
namespace {
std::atomic<std::size_t> g_largest_allocation{0};
}  // namespace

void* operator new(std::size_t n) {
  std::size_t seen = g_largest_allocation.load(std::memory_order_relaxed);
  while (n > seen && !g_largest_allocation.compare_exchange_weak(seen, n)) {
  }
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
// The nothrow forms too: std::stable_sort allocates through them, and under ASan an allocation
// by the sanitizer's own nothrow new freed by the free() below is an alloc-dealloc mismatch.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return ::operator new(n);
  } catch (const std::bad_alloc&) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace motiondb {
namespace {

std::filesystem::path BadDir() { return testing::TestDataDir() / "bad"; }
std::filesystem::path GoodDir() { return testing::TestDataDir() / "bvh"; }

std::string Loc(const Status& s) {
  return std::to_string(s.where().line) + ":" + std::to_string(s.where().column);
}

struct BadCase {
  std::string file, code, location, message;
};

std::vector<BadCase> ReadExpected() {
  std::vector<BadCase> out;
  std::istringstream in(testing::ReadFile(BadDir() / "EXPECTED.tsv"));
  std::string line;
  std::getline(in, line);  // header
  EXPECT_EQ(line, "file\tcode\tlocation\tmessage");
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::size_t start = 0;
    for (;;) {
      const auto tab = line.find('\t', start);
      f.push_back(line.substr(start, tab == std::string::npos ? tab : tab - start));
      if (tab == std::string::npos) break;
      start = tab + 1;
    }
    EXPECT_EQ(f.size(), 4u) << line;
    if (f.size() == 4) out.push_back({f[0], f[1], f[2], f[3]});
  }
  return out;
}

void ExpectRejected(const Result<Clip>& r, StatusCode code, const std::string& location,
                    const std::string& message) {
  ASSERT_FALSE(r.ok()) << "accepted";
  EXPECT_EQ(r.status().code(), code) << r.status().ToString();
  EXPECT_EQ(Loc(r.status()), location) << r.status().ToString();
  EXPECT_NE(r.status().message().find(message), std::string::npos)
      << "message: " << r.status().message() << "\nexpected to contain: " << message;
}

Result<MappedFile> MapForTest(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return NotFound(path.string());
  Result<MappedFile> mapped = MappedFile::Map(fd, std::filesystem::file_size(path), path.string());
  ::close(fd);
  return mapped;
}

TEST(BvhReaderTest, MalformedCatalogueMatchesExpectedTsvExactly) {
  const auto cases = ReadExpected();
  EXPECT_GE(cases.size(), 45u);
  std::set<std::string> listed;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    EXPECT_TRUE(listed.insert(c.file).second) << "listed twice";
    ASSERT_TRUE(c.code == "invalid" || c.code == "exhausted") << c.code;
    const auto code =
        c.code == "invalid" ? StatusCode::kInvalidArgument : StatusCode::kResourceExhausted;
    const std::string text = testing::ReadFile(BadDir() / c.file);
    ExpectRejected(ReadBvh(text), code, c.location, c.message);
    // The file path gives the same verdict, and so does its mapping.
    ExpectRejected(ReadBvhFile(BadDir() / c.file), code, c.location, c.message);
    const Result<MappedFile> mapped = MapForTest(BadDir() / c.file);
    ASSERT_TRUE(mapped.ok()) << mapped.status().ToString();
    ExpectRejected(ReadBvh(*mapped), code, c.location, c.message);
    // And with its rows written to a spill, serially and in windows of pieces.
    for (const Parallelism& parallel :
         {Parallelism{}, Parallelism{.threads = 2, .min_chunk_bytes = 64}}) {
      Result<std::unique_ptr<MotionSpill>> spill =
          MotionSpill::Create(std::filesystem::temp_directory_path().string());
      ASSERT_TRUE(spill.ok()) << spill.status().ToString();
      ExpectRejected(ReadBvh(*mapped, {}, parallel, spill->get()), code, c.location, c.message);
    }
  }
  // Every fixture in the folder is in the table.
  for (const auto& e : std::filesystem::directory_iterator(BadDir())) {
    if (e.path().extension() == ".bvh") {
      EXPECT_TRUE(listed.count(e.path().filename().string())) << e.path() << " not in EXPECTED.tsv";
    }
  }
}

// The 2-joint, 9-channel file the catalogue is made from; it must itself be valid.
std::string BaseText() {
  return "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n"
         "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
         "\tJOINT Chest\n\t{\n\t\tOFFSET 0 5 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
         "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 5 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 2\n"
         "Frame Time: 0.0333333\n0 90 0 0 0 0 1 2 3\n0 91 0 1 0 0 2 3 4\n";
}

// KiB of the process's memory resident in the mapping that starts at `start` (its Rss line in
// /proc/self/smaps), -1 if not found.
long MappingRssKib(const void* start) {
  std::ifstream in("/proc/self/smaps");
  char head[32];
  std::snprintf(head, sizeof head, "%lx-", reinterpret_cast<unsigned long>(start));
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.rfind(head, 0) == 0) inside = true;
    if (inside && line.rfind("Rss:", 0) == 0) return std::stol(line.substr(4));
  }
  return -1;
}

// A large clip read from its mapping: the same clip bit for bit as from memory, serially and in
// parallel chunks, with the same error for a bad value at its end; and the text's pages are
// given back as the rows are read, so that little of it is resident afterwards.
TEST(BvhReaderTest, AMappedFileReadsAsTheSameTextAndGivesItsPagesBack) {
  std::string text = BaseText();
  long long frames = 2;
  std::string rows;
  while (rows.size() < (std::size_t{48} << 20)) {
    rows += "0.125 90.5 -3 " + std::to_string(frames % 360) + " 0 0 1 2 3\n";
    ++frames;
  }
  text += rows;
  text.replace(text.find("Frames: 2"), 9, "Frames: " + std::to_string(frames));
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("motiondb-mapped-" + std::to_string(::getpid()));
  std::ofstream(path, std::ios::binary) << text;
  for (const Parallelism& parallel :
       {Parallelism{}, Parallelism{.threads = 2, .min_chunk_bytes = 1 << 20}}) {
    SCOPED_TRACE(parallel.threads);
    const Result<Clip> in_memory = ReadBvh(text, {}, parallel);
    ASSERT_TRUE(in_memory.ok()) << in_memory.status().ToString();
    const Result<MappedFile> mapped = MapForTest(path);
    ASSERT_TRUE(mapped.ok()) << mapped.status().ToString();
    const Result<Clip> from_file = ReadBvh(*mapped, {}, parallel);
    ASSERT_TRUE(from_file.ok()) << from_file.status().ToString();
    EXPECT_EQ(from_file->motion.frames, in_memory->motion.frames);
    EXPECT_TRUE(from_file->motion.values == in_memory->motion.values);
    const long rss = MappingRssKib(mapped->bytes().data());
    ASSERT_GE(rss, 0) << "the mapping is not in /proc/self/smaps";
    EXPECT_LT(rss, static_cast<long>(text.size() / 1024 / 3))
        << "KiB of the " << text.size() / 1024 << " KiB text still resident after the parse";
  }
  // A bad value in the last row: the same location either way.
  std::string bad = text;
  bad.replace(bad.rfind(" 1 2 3"), 2, " x");
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bad;
  const Result<MappedFile> mapped = MapForTest(path);
  ASSERT_TRUE(mapped.ok());
  const Result<Clip> from_memory = ReadBvh(bad);
  ASSERT_FALSE(from_memory.ok());
  const Result<Clip> from_file =
      ReadBvh(*mapped, {}, Parallelism{.threads = 2, .min_chunk_bytes = 1 << 20});
  ASSERT_FALSE(from_file.ok());
  EXPECT_EQ(from_file.status().ToString(), from_memory.status().ToString());
  Result<std::unique_ptr<MotionSpill>> spill =
      MotionSpill::Create(std::filesystem::temp_directory_path().string());
  ASSERT_TRUE(spill.ok());
  const Result<Clip> spilled = ReadBvh(*mapped, {}, Parallelism{.threads = 2}, spill->get());
  ASSERT_FALSE(spilled.ok());
  EXPECT_EQ(spilled.status().ToString(), from_memory.status().ToString());
  std::filesystem::remove(path);
}

TEST(BvhReaderTest, CatalogueBaseIsValid) {
  auto r = ReadBvh(BaseText());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->skeleton.joints.size(), 2u);
  EXPECT_EQ(r->motion.frames, 2);
  EXPECT_EQ(r->motion.at(1, 3), 1.0);
}

TEST(BvhReaderTest, TenMegabyteSingleLineRow) {
  std::string text = BaseText();
  const std::string row0 = "0 90 0 0 0 0 1 2 3\n";
  std::string line;
  line.reserve(10u << 20);
  while (line.size() < (10u << 20)) line += "0.5 ";
  const std::size_t values = line.size() / 4;
  text.replace(text.find(row0), row0.size(), line + "\n");
  ExpectRejected(ReadBvh(text), StatusCode::kInvalidArgument, "19:37",
                 "frame 0 has " + std::to_string(values) + " values, expected 9");
}

TEST(BvhReaderTest, TenMegabyteSingleToken) {
  const std::string text = "HIERARCHY\nROOT " + std::string(10u << 20, 'A') + "\n{\n";
  ExpectRejected(ReadBvh(text), StatusCode::kResourceExhausted, "2:6",
                 "joint name is 10485760 bytes, the limit is 1024");
}

TEST(BvhReaderTest, TenMegabyteLineWithoutNewline) {
  // Binary-looking garbage: one 10 MB line that never holds a keyword.
  std::string text(10u << 20, 'x');
  for (std::size_t i = 0; i < text.size(); i += 97) text[i] = ' ';
  ExpectRejected(ReadBvh(text), StatusCode::kInvalidArgument, "1:2",
                 "expected 'HIERARCHY', found 'xxxx");
}

TEST(BvhReaderTest, JointName100KbIsExhausted) {
  std::string text = BaseText();
  text.replace(text.find("Chest"), 5, std::string(100 * 1024, 'n'));
  ExpectRejected(ReadBvh(text), StatusCode::kResourceExhausted, "6:8",
                 "joint name is 102400 bytes, the limit is 1024");
  // The same name is fine with a larger cap.
  BvhLimits limits;
  limits.max_name_bytes = 100 * 1024;
  EXPECT_TRUE(ReadBvh(text, limits).ok());
}

std::string Chain(int depth, bool close) {
  std::string s = "HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n";
  for (int i = 1; i <= depth; ++i) s += "JOINT J" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
  if (close) {
    for (int i = 0; i <= depth; ++i) s += "}\n";
    s += "MOTION\nFrames: 1\nFrame Time: 1\n7\n";
  }
  return s;
}

TEST(BvhReaderTest, NestingAtTheCapIsAcceptedOneMoreIsExhausted) {
  auto ok = ReadBvh(Chain(256, true));
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->skeleton.joints.back().depth, 256);
  EXPECT_EQ(ok->skeleton.joints.back().parent, 255);
  // JOINT J257 is on line 6 + 3 * 256.
  ExpectRejected(ReadBvh(Chain(257, true)), StatusCode::kResourceExhausted, "774:1",
                 "nesting depth 257 exceeds the limit of 256");
}

TEST(BvhReaderTest, VeryDeepNestingDoesNotOverflowTheStack) {
  BvhLimits limits;
  limits.max_depth = 1 << 20;
  limits.max_joints = 1 << 20;
  auto r = ReadBvh(Chain(200000, true), limits);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->skeleton.Height(), 200000);
}

TEST(BvhReaderTest, EndSiteDepthCountsAgainstTheCap) {
  std::string s = Chain(2, false) + "End Site\n{\nOFFSET 0 1 0\n}\n}\n}\n}\n";
  s += "MOTION\nFrames: 1\nFrame Time: 1\n7\n";
  BvhLimits limits;
  limits.max_depth = 3;
  EXPECT_TRUE(ReadBvh(s, limits).ok());
  limits.max_depth = 2;
  ExpectRejected(ReadBvh(s, limits), StatusCode::kResourceExhausted, "12:1",
                 "nesting depth 3 exceeds the limit of 2");
}

TEST(BvhReaderTest, JointCap) {
  BvhLimits limits;
  limits.max_joints = 2;
  EXPECT_TRUE(ReadBvh(BaseText(), limits).ok());
  limits.max_joints = 1;
  ExpectRejected(ReadBvh(BaseText(), limits), StatusCode::kResourceExhausted, "6:2",
                 "more than 1 joints (the limit)");
}

TEST(BvhReaderTest, ChannelCap) {
  BvhLimits limits;
  limits.max_channels = 9;
  EXPECT_TRUE(ReadBvh(BaseText(), limits).ok());
  limits.max_channels = 8;
  ExpectRejected(ReadBvh(BaseText(), limits), StatusCode::kResourceExhausted, "9:3",
                 "more than 8 channels in the hierarchy (the limit)");
}

TEST(BvhReaderTest, FrameAndValueCaps) {
  BvhLimits limits;
  limits.max_frames = 2;
  limits.max_values = 18;
  EXPECT_TRUE(ReadBvh(BaseText(), limits).ok());
  limits.max_frames = 1;
  ExpectRejected(ReadBvh(BaseText(), limits), StatusCode::kResourceExhausted, "17:9",
                 "Frames: 2 exceeds the limit of 1 frames");
  limits.max_frames = 2;
  limits.max_values = 17;
  ExpectRejected(ReadBvh(BaseText(), limits), StatusCode::kResourceExhausted, "17:9",
                 "Frames: 2 x 9 channels exceeds the limit of 17 values");
}

// The caller's admission of the motion's size is asked once, at the Frames: line, with
// frames x channels, and its refusal comes back with that line and column.
TEST(BvhReaderTest, AdmitValuesIsAskedAtTheFramesLine) {
  BvhLimits limits;
  std::vector<long long> asked;
  limits.admit_values = [&](long long values) {
    asked.push_back(values);
    return Status::Ok();
  };
  EXPECT_TRUE(ReadBvh(BaseText(), limits).ok());
  EXPECT_EQ(asked, std::vector<long long>{18});
  limits.admit_values = [](long long) { return ResourceExhausted("no room for it now"); };
  ExpectRejected(ReadBvh(BaseText(), limits), StatusCode::kResourceExhausted, "17:9",
                 "no room for it now");
}

TEST(BvhReaderTest, ByteCap) {
  const std::string text = BaseText();
  BvhLimits limits;
  limits.max_bytes = text.size();
  EXPECT_TRUE(ReadBvh(text, limits).ok());
  limits.max_bytes = text.size() - 1;
  ExpectRejected(ReadBvh(text, limits), StatusCode::kResourceExhausted, "1:1",
                 "input is " + std::to_string(text.size()) + " bytes, the limit is");
  // The file reader checks the size before reading.
  auto r = ReadBvhFile(BadDir() / "nesting_too_deep.bvh", limits);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kResourceExhausted);
  EXPECT_NE(r.status().message().find("bytes, the limit is"), std::string::npos);
}

TEST(BvhReaderTest, HugeDeclaredFrameCountDoesNotAllocateFromTheClaim) {
  // At the frame cap (10^7 frames x 9 channels = 720 MB if believed), with 2 rows of data.
  std::string text = BaseText();
  text.replace(text.find("Frames: 2"), 9, "Frames: 10000000");
  g_largest_allocation = 0;
  ExpectRejected(ReadBvh(text), StatusCode::kInvalidArgument, "21:1",
                 "Frames: says 10000000 but the data has 2 rows");
  EXPECT_LT(g_largest_allocation.load(), std::size_t{1} << 16);
}

TEST(BvhReaderTest, MissingFileIsNotFound) {
  auto r = ReadBvhFile(BadDir() / "no_such_file.bvh");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
  EXPECT_FALSE(r.status().has_location());
  auto d = ReadBvhFile(BadDir());
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().code(), StatusCode::kInvalidArgument);
}

TEST(BvhReaderTest, NumberGrammar) {
  double v = 0;
  for (const char* ok : {"0", "-0", "+1", ".5", "-.5", "1.", "1e5", "1E-5", "2.5e+3",
                         "0.016666666666666666", "123456789012345678901234567890"}) {
    EXPECT_TRUE(ParseBvhNumber(ok, &v)) << ok;
  }
  EXPECT_TRUE(ParseBvhNumber("-0", &v));
  EXPECT_TRUE(std::signbit(v));
  EXPECT_TRUE(ParseBvhNumber(".5", &v));
  EXPECT_EQ(v, 0.5);
  EXPECT_TRUE(ParseBvhNumber("+1", &v));
  EXPECT_EQ(v, 1.0);
  for (const char* bad : {"",    "nan",   "NaN",    "-nan",  "inf", "-inf", "+inf", "infinity",
                          "+-1", "-+1",   "++1",    "0x10",  "1e",  ".",    "-",    "+",
                          "1,5", "1e999", "-1e999", "1.5.2", "e5",  "1 ",   " 1"}) {
    EXPECT_FALSE(ParseBvhNumber(bad, &v)) << "'" << bad << "'";
  }
}

// The short decimals of a clip's rows take a fast path (engine/bvh_lexer.cc): every one must
// give exactly fast_float's double, bit for bit, on both sides of its 15-digit limit.
TEST(BvhReaderTest, ShortDecimalsGiveTheGeneralParsersBitsExactly) {
  auto general = [](const std::string& text) {
    double v = 0;
    const auto [ptr, ec] = fast_float::from_chars(text.data(), text.data() + text.size(), v);
    EXPECT_TRUE(ec == std::errc() && ptr == text.data() + text.size()) << text;
    return v;
  };
  auto same_bits = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  std::vector<std::string> cases = {"0",
                                    "-0",
                                    "0.0",
                                    "-0.0",
                                    ".5",
                                    "-.5",
                                    "0.000077",
                                    "17.8693",
                                    "-175.613831",
                                    "999999999999999",
                                    "99999999.9999999",
                                    "9007199254740993",
                                    "0.000000000000001",
                                    "0.0000000000000001",
                                    "123456.789012345",
                                    "0.1",
                                    "0.3",
                                    "2.675",
                                    "-1.0000000000000002"};
  std::mt19937_64 rng(19);
  for (int i = 0; i < 200'000; ++i) {
    std::string t = rng() % 2 ? "-" : "";
    const int whole = static_cast<int>(rng() % 9), fraction = static_cast<int>(rng() % 12);
    for (int k = 0; k < whole; ++k) t += static_cast<char>('0' + rng() % 10);
    if (fraction > 0 || whole == 0) {
      t += '.';
      for (int k = 0; k < std::max(fraction, 1); ++k) t += static_cast<char>('0' + rng() % 10);
    }
    if (rng() % 3 == 0) {  // an exponent, within the fast path's reach and past it
      t += rng() % 2 ? "e" : "E";
      t += std::string(rng() % 2 ? "-" : (rng() % 2 ? "+" : "")) + std::to_string(rng() % 40);
    }
    cases.push_back(t);
  }
  for (const std::string& text : cases) {
    double v = 0;
    ASSERT_TRUE(ParseBvhNumber(text, &v)) << text;
    ASSERT_TRUE(same_bits(v, general(text))) << text << ": " << v;
  }
}

TEST(BvhReaderTest, ForestOfTwoRoots) {
  auto r = ReadBvhFile(GoodDir() / "forest_two_roots.bvh");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const Skeleton& sk = r->skeleton;
  ASSERT_EQ(sk.joints.size(), 3u);
  EXPECT_EQ(sk.joints[0].name, "Left");
  EXPECT_EQ(sk.joints[0].parent, -1);
  EXPECT_EQ(sk.joints[1].name, "Right");
  EXPECT_EQ(sk.joints[1].parent, -1);
  EXPECT_EQ(sk.joints[1].depth, 0);
  EXPECT_EQ(sk.joints[1].offset, (Vec3{-1, 2, 3}));
  EXPECT_EQ(sk.joints[1].first_channel, 6);
  EXPECT_EQ(sk.joints[2].parent, 1);
  EXPECT_EQ(sk.joints[2].first_channel, 9);
  EXPECT_EQ(sk.joints[0].end_sites, (std::vector<Vec3>{{0, 1, 0}}));
  EXPECT_EQ(sk.channel_count, 10);
  EXPECT_EQ(r->motion.frames, 2);
  EXPECT_EQ(r->motion.frame_time, 0.04);
  EXPECT_EQ(r->motion.at(1, 9), 71.0);
  EXPECT_EQ(sk.Height(), 1);
}

TEST(BvhReaderTest, ChannelSubsetsAndNames) {
  auto r = ReadBvhFile(GoodDir() / "channel_subsets.bvh");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const Skeleton& sk = r->skeleton;
  ASSERT_EQ(sk.joints.size(), 5u);
  using C = ChannelType;
  EXPECT_EQ(sk.joints[0].channels, (std::vector<C>{C::kYrotation, C::kXrotation, C::kZrotation}));
  EXPECT_EQ(sk.joints[1].name, "mixamorig:Spine.001-a");
  EXPECT_EQ(sk.joints[1].channels, (std::vector<C>{C::kXposition, C::kYposition, C::kZposition}));
  EXPECT_EQ(sk.joints[1].first_channel, 3);
  EXPECT_TRUE(sk.joints[2].channels.empty());
  EXPECT_EQ(sk.joints[2].first_channel, 6);
  EXPECT_EQ(sk.joints[3].channels,
            (std::vector<C>{C::kZposition, C::kYrotation, C::kXposition, C::kXrotation}));
  EXPECT_EQ(sk.joints[3].first_channel, 6);
  EXPECT_EQ(sk.joints[3].depth, 3);
  EXPECT_EQ(sk.joints[3].end_sites, (std::vector<Vec3>{{0, 0, 1}, {0, 0, -1}}));
  EXPECT_EQ(sk.joints[4].name,
            "H\xC3\xBC"
            "fte");
  EXPECT_EQ(sk.joints[4].parent, 0);
  EXPECT_EQ(sk.joints[4].first_channel, 10);
  EXPECT_EQ(sk.joints[4].offset, (Vec3{0, -5, 0}));
  EXPECT_EQ(sk.channel_count, 10);
  EXPECT_EQ(sk.Height(), 4);
  EXPECT_EQ(sk.ChannelColumn(3, C::kXrotation), 9);
  EXPECT_EQ(r->motion.frames, 3);
  EXPECT_EQ(r->motion.at(2, 9), 30.0);
}

TEST(BvhReaderTest, EveryRotationOrder) {
  auto r = ReadBvhFile(GoodDir() / "rotation_orders.bvh");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  using C = ChannelType;
  const std::vector<std::vector<C>> orders = {
      {C::kXrotation, C::kYrotation, C::kZrotation}, {C::kXrotation, C::kZrotation, C::kYrotation},
      {C::kYrotation, C::kXrotation, C::kZrotation}, {C::kYrotation, C::kZrotation, C::kXrotation},
      {C::kZrotation, C::kXrotation, C::kYrotation}, {C::kZrotation, C::kYrotation, C::kXrotation}};
  ASSERT_EQ(r->skeleton.joints.size(), 6u);
  for (int j = 0; j < 6; ++j) {
    EXPECT_EQ(r->skeleton.joints[j].channels, orders[j]) << j;
    EXPECT_EQ(r->skeleton.joints[j].depth, j);
    EXPECT_EQ(r->skeleton.joints[j].first_channel, 3 * j);
  }
  EXPECT_EQ(r->motion.frames, 1);
  EXPECT_EQ(r->motion.at(0, 17), 18.0);
}

TEST(BvhReaderTest, CrOnlyAndMixedLineEndings) {
  auto cr = ReadBvhFile(GoodDir() / "cr_only.bvh");
  ASSERT_TRUE(cr.ok()) << cr.status().ToString();
  EXPECT_EQ(cr->motion.frames, 2);
  EXPECT_EQ(cr->motion.at(1, 5), 12.0);
  EXPECT_EQ(cr->skeleton.joints[0].end_sites.size(), 1u);
  auto mixed = ReadBvhFile(GoodDir() / "mixed_line_endings.bvh");
  ASSERT_TRUE(mixed.ok()) << mixed.status().ToString();
  EXPECT_EQ(mixed->motion.values, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  // Line numbers count CR, LF and CRLF alike: break the second row of each.
  std::string text = testing::ReadFile(GoodDir() / "cr_only.bvh");
  text.replace(text.find("7 8 9 10 11 12"), 14, "7 8 9 10 11");
  ExpectRejected(ReadBvh(text), StatusCode::kInvalidArgument, "15:12",
                 "frame 1 has 5 values, expected 6");
  std::string m = testing::ReadFile(GoodDir() / "mixed_line_endings.bvh");
  m.replace(m.find("4 5 6"), 5, "4 5 x");
  ExpectRejected(ReadBvh(m), StatusCode::kInvalidArgument, "11:5",
                 "expected a number (frame 1, channel 2), found 'x'");
}

TEST(BvhReaderTest, LowercaseKeywordsAndChannelNames) {
  auto r = ReadBvhFile(GoodDir() / "lowercase_keywords.bvh");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  using C = ChannelType;
  EXPECT_EQ(r->skeleton.joints[0].channels,
            (std::vector<C>{C::kXposition, C::kYposition, C::kZposition, C::kZrotation,
                            C::kXrotation, C::kYrotation}));
  EXPECT_EQ(r->skeleton.joints[1].end_sites.size(), 1u);
  EXPECT_EQ(r->motion.frames, 1);
  EXPECT_EQ(r->motion.frame_time, 0.0333333);
}

TEST(BvhReaderTest, ExponentsAndNumberForms) {
  auto r = ReadBvhFile(GoodDir() / "exponent_numbers.bvh");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->skeleton.joints[0].offset, (Vec3{2.30099286e-05, -100, 0.5}));
  EXPECT_EQ(r->skeleton.joints[0].end_sites[0], (Vec3{9.27476e-16, 1, 0}));
  EXPECT_TRUE(std::signbit(r->skeleton.joints[0].end_sites[0][2]));
  EXPECT_EQ(r->motion.frame_time, 0.0083333);
  EXPECT_EQ(r->motion.values, (std::vector<double>{1.2e-05, -0.0, -0.0, 1, 0.25, -0.75, 1, 1000,
                                                   2.5e-3, -1e-300, 0.016666666666666666, 1e9}));
  EXPECT_TRUE(std::signbit(r->motion.at(0, 1)));
}

TEST(BvhReaderTest, OneFrameBomAndTrailingBlankLines) {
  auto one = ReadBvhFile(GoodDir() / "one_frame.bvh");
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  EXPECT_EQ(one->motion.frames, 1);
  EXPECT_EQ(one->motion.values.size(), 3u);
  EXPECT_EQ(one->motion.DurationSeconds(), 0.0);
  EXPECT_EQ(one->skeleton.Height(), 0);
  auto bom = ReadBvhFile(GoodDir() / "bom_and_trailing_blank_lines.bvh");
  ASSERT_TRUE(bom.ok()) << bom.status().ToString();
  EXPECT_EQ(bom->motion.values, std::vector<double>{45});
  EXPECT_EQ(bom->motion.frame_time, 1.0);
}

// 3ds Max Biped names contain spaces ("Bip01 L Thigh"): a name runs to the end of its line
// (a trailing '{' excepted) and keeps its inner whitespace byte for byte; it writes back as is.
TEST(BvhReaderTest, JointNamesWithSpacesRunToTheEndOfTheLine) {
  auto r = ReadBvhFile(GoodDir() / "names_with_spaces.bvh");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->skeleton.joints.size(), 3u);
  EXPECT_EQ(r->skeleton.joints[0].name, "Bip01");
  EXPECT_EQ(r->skeleton.joints[1].name, "Bip01 L Thigh");
  EXPECT_EQ(r->skeleton.joints[2].name, "Bip01  R   Thigh");
  EXPECT_EQ(r->skeleton.joints[2].offset, (Vec3{0, -5, 0}));
  auto back = ReadBvh(WriteBvh(*r));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->skeleton.joints[1].name, "Bip01 L Thigh");
  EXPECT_EQ(back->skeleton.joints[2].name, "Bip01  R   Thigh");
  EXPECT_EQ(back->motion.values, r->motion.values);
}

// A status from a hostile input must be a clean rejection: one of the two codes, a location
// inside the text, and a message.
void ExpectCleanOutcome(const std::string& text, const Result<Clip>& r) {
  if (r.ok()) {
    EXPECT_EQ(r->motion.values.size(),
              static_cast<std::size_t>(r->motion.frames) * r->motion.channels);
    return;
  }
  const Status& s = r.status();
  EXPECT_TRUE(s.code() == StatusCode::kInvalidArgument ||
              s.code() == StatusCode::kResourceExhausted)
      << s.ToString();
  EXPECT_TRUE(s.has_location()) << s.ToString();
  EXPECT_GE(s.where().column, 1);
  EXPECT_FALSE(s.message().empty());
}

TEST(BvhReaderTest, EveryPrefixTruncationIsACleanOutcome) {
  for (const char* name : {"channel_subsets.bvh", "forest_two_roots.bvh", "cr_only.bvh"}) {
    const std::string text = testing::ReadFile(GoodDir() / name);
    int accepted = 0;
    for (std::size_t n = 0; n <= text.size(); ++n) {
      const std::string prefix = text.substr(0, n);
      const auto r = ReadBvh(prefix);
      ExpectCleanOutcome(prefix, r);
      accepted += r.ok();
    }
    // Only prefixes that cut the trailing line break (or the last digit: "30" -> "3") can be
    // valid; everything shorter must be rejected.
    EXPECT_GE(accepted, 1) << name;
    EXPECT_LE(accepted, 4) << name;
  }
}

TEST(BvhReaderTest, RandomByteFlipsAreCleanOutcomes) {
  const std::string base = testing::ReadFile(GoodDir() / "channel_subsets.bvh");
  std::mt19937 rng(20261214);
  std::uniform_int_distribution<int> byte(0, 255);
  const char interesting[] = {'\0', '\r', '\n', ' ', '{', '}', '-', '+', '.', 'e', '9', '\xff'};
  int rejected = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    std::string text = base;
    const int edits = 1 + iter % 4;
    for (int e = 0; e < edits; ++e) {
      const std::size_t pos = rng() % text.size();
      switch (rng() % 4) {
        case 0:
          text[pos] = static_cast<char>(byte(rng));
          break;
        case 1:
          text[pos] = interesting[rng() % sizeof interesting];
          break;
        case 2:
          text.erase(pos, 1 + rng() % 8);
          break;
        default:
          text.insert(pos, 1, interesting[rng() % sizeof interesting]);
          break;
      }
      if (text.empty()) text = "x";
    }
    const auto r = ReadBvh(text);
    ExpectCleanOutcome(text, r);
    rejected += !r.ok();
  }
  EXPECT_GT(rejected, 10000);  // the mutations do break most files
}

}  // namespace
}  // namespace motiondb
