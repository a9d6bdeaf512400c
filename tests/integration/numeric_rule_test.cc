// The rule for numbers (engine/numeric_limits.h) through the real daemon: the probe clips that
// once poisoned a library's ranking with NaN and inf (values near +-1e308, root positions of
// 1e160-1e200, frame times of 1e-300 and 1e-320) are refused with LINE:COL, and no other clip's
// FindSimilar answer changes; clips at the edges of the rule blend and store cleanly.
#include <cmath>
#include <map>
#include <vector>

#include "tests/integration/rel_support.h"

namespace motiondb::testing {
namespace {

const char* kSmall =
    "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "\tJOINT Chest\n\t{\n\t\tOFFSET 0 5 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
    "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 5 0\n\t\t}\n\t}\n}\n"
    "MOTION\nFrames: 4\nFrame Time: 0.0333333\n";

std::string Small(const std::vector<std::string>& rows, const std::string& frame_time = "") {
  std::string t = kSmall;
  if (!frame_time.empty()) t.replace(t.find("0.0333333"), 9, frame_time);
  for (const std::string& r : rows) t += r + "\n";
  return t;
}

// The first value of data row `row` of a corpus clip replaced by `value`.
std::string WithValue(std::string text, int row, const std::string& value) {
  std::size_t at = text.find("Frame Time:");
  at = text.find('\n', at) + 1;
  for (int r = 0; r < row; ++r) at = text.find('\n', at) + 1;
  const std::size_t end = text.find_first_of(" \t", at);
  text.replace(at, end - at, value);
  return text;
}

struct Answer {
  std::vector<std::string> ids;
  std::vector<double> distances;
  bool operator==(const Answer&) const = default;
};

Answer Similar(Rpc& rpc, const std::string& id, v1::SimilarOrder order) {
  grpc::ClientContext ctx;
  Rpc::SetTimeout(ctx, std::chrono::seconds(30));
  v1::FindSimilarRequest req;
  req.set_clip_id(id);
  req.set_limit(10);
  req.set_order(order);
  v1::FindSimilarResponse resp;
  const grpc::Status s = rpc.stub().FindSimilar(&ctx, req, &resp);
  EXPECT_TRUE(s.ok()) << Describe(s);
  Answer a;
  for (const auto& r : resp.results()) {
    a.ids.push_back(r.clip().id());
    a.distances.push_back(r.distance());
    EXPECT_TRUE(std::isfinite(r.distance())) << id;
    EXPECT_TRUE(std::isfinite(r.delta_energy())) << id;
  }
  if (order == v1::SIMILAR_ORDER_DISTANCE) {
    for (std::size_t i = 1; i < a.distances.size(); ++i) {
      EXPECT_LE(a.distances[i - 1], a.distances[i]) << id << " rank " << i;
    }
  }
  return a;
}

std::map<std::string, Answer> AllAnswers(Rpc& rpc, const std::vector<std::string>& ids) {
  std::map<std::string, Answer> out;
  for (const std::string& id : ids) {
    for (auto order : {v1::SIMILAR_ORDER_DISTANCE, v1::SIMILAR_ORDER_VERDICT_FIRST}) {
      out[id + (order == v1::SIMILAR_ORDER_DISTANCE ? "/distance" : "/verdict")] =
          Similar(rpc, id, order);
    }
  }
  return out;
}

// Runs the probe check on a daemon started with `env` (empty: the exact ranking; the candidate
// index when MOTIONDB_ANN_MIN_CLIPS is low).
void ProbeClipsChangeNobodysAnswers(const std::string& tag, const std::string& ann_min_clips) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto files = CorpusFiles("labelled/bandai-namco-1");
  ASSERT_EQ(files.size(), 90u);
  TempDir dir(tag);
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  if (!ann_min_clips.empty()) d.set_env("MOTIONDB_ANN_MIN_CLIPS", ann_min_clips);
  ASSERT_TRUE(d.Start());
  Rpc rpc(d.address());
  std::vector<std::string> ids;
  for (const auto& f : files) {
    v1::UploadClipResponse resp;
    const grpc::Status s = rpc.Upload(f.filename().string(), ReadFile(f), &resp);
    ASSERT_TRUE(s.ok()) << f << ": " << Describe(s);
    ids.push_back(resp.id());
  }
  const std::map<std::string, Answer> before = AllAnswers(rpc, ids);

  const std::string bandai = ReadFile(files[0]);
  struct Probe {
    std::string name, text, location;
  };
  const std::vector<Probe> probes = {
      {"near_max",
       Small({"0 1.7e308 0 0 0 0 1 2 3", "0 -1.7e308 0 1 0 0 2 3 4", "0 1.7e308 0 2 0 0 3 4 5",
              "0 -1.7e308 0 3 0 0 4 5 6"}),
       "19:3:"},
      {"rotation_near_max",
       Small({"0 90 0 1e308 0 0 1 2 3", "0 90 0 -1e308 0 0 1 2 3", "0 90 0 1e308 0 0 1 2 3",
              "0 90 0 -1e308 0 0 1 2 3"}),
       "19:8:"},
      {"root_1e160",
       Small({"1e160 90 0 0 0 0 1 2 3", "-1e160 90 0 0 0 0 1 2 3", "1e180 90 0 0 0 0 1 2 3",
              "1e200 90 0 0 0 0 1 2 3"}),
       "19:1:"},
      {"frame_time_1e-300",
       Small(
           {"0 90 0 0 0 0 1 2 3", "0 91 0 1 0 0 2 3 4", "0 92 0 2 0 0 3 4 5", "0 93 0 3 0 0 4 5 6"},
           "1e-300"),
       "18:13:"},
      {"frame_time_1e-320",
       Small(
           {"0 90 0 0 0 0 1 2 3", "0 91 0 1 0 0 2 3 4", "0 92 0 2 0 0 3 4 5", "0 93 0 3 0 0 4 5 6"},
           "1e-320"),
       "18:13:"},
      {"bandai_root_1e160", WithValue(bandai, 3, "1e160"), ""},
      {"bandai_root_1e200", WithValue(bandai, 0, "-1e200"), ""},
  };
  for (const Probe& p : probes) {
    v1::UploadClipResponse resp;
    const grpc::Status s = rpc.Upload(p.name, p.text, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << p.name << ": " << Describe(s);
    EXPECT_NE(s.error_message().find("is outside"), std::string::npos) << s.error_message();
    if (!p.location.empty()) {
      EXPECT_EQ(s.error_message().rfind(p.location, 0), 0u) << p.name << ": " << s.error_message();
    }
    // As a query, too: nothing is ranked against it.
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::seconds(30));
    v1::FindSimilarRequest req;
    req.set_bvh(p.text);
    v1::FindSimilarResponse out;
    EXPECT_EQ(rpc.stub().FindSimilar(&ctx, req, &out).error_code(),
              grpc::StatusCode::INVALID_ARGUMENT)
        << p.name;
  }
  EXPECT_EQ(rpc.ClipCount(), 90);
  const std::map<std::string, Answer> after = AllAnswers(rpc, ids);
  int changed = 0;
  for (const auto& [key, answer] : before) {
    if (!(after.at(key) == answer)) {
      ++changed;
      ADD_FAILURE() << key << ": the answer changed";
    }
  }
  std::printf("[ measured ] %zu probe clips refused; %d of %zu answers changed\n", probes.size(),
              changed, before.size());
}

TEST(NumericRule, ProbeClipsChangeNobodysAnswers) {
  ProbeClipsChangeNobodysAnswers("numeric_exact", "");
}

TEST(NumericRule, ProbeClipsChangeNobodysAnswersWithTheCandidateIndex) {
  ProbeClipsChangeNobodysAnswers("numeric_ann", "10");
}

// Item: Blend never writes BVH its own reader rejects. Two clips at the edge of the rule: the
// stored blend reads back; a root alignment that would carry B past 1e9 is refused cleanly
// (FAILED_PRECONDITION naming the joint and channel), never INTERNAL.
TEST(NumericRule, BlendOfEdgeClipsStoresOrRefusesCleanly) {
  TempDir dir("numeric_blend");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start());
  Rpc rpc(d.address());
  // A at the edges: x = 9e8, y = 1e9, z = -1e9, the shortest frame time.
  const std::string a = Small({"9e8 1e9 -1e9 0 0 0 1 2 3", "9e8 1e9 -1e9 1 0 0 2 3 4",
                               "9e8 1e9 -1e9 2 0 0 3 4 5", "9e8 1e9 -1e9 3 0 0 4 5 6"},
                              "0.0001");
  const std::string b = Small({"-9e8 90 0 0 0 0 1 2 3", "-8e8 91 0 1 0 0 2 3 4",
                               "-7e8 92 0 2 0 0 3 4 5", "-6e8 93 0 3 0 0 4 5 6"},
                              "0.0001");
  v1::UploadClipResponse ua, ub;
  ASSERT_TRUE(rpc.Upload("edge_a", a, &ua).ok());
  ASSERT_TRUE(rpc.Upload("edge_b", b, &ub).ok());

  for (bool align : {false, true}) {
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::seconds(30));
    v1::BlendRequest req;
    req.set_clip_a_id(ua.id());
    req.set_clip_b_id(ub.id());
    req.set_cut_a(2);
    req.set_cut_b(0);
    req.set_before(1);
    req.set_after(1);
    req.set_no_align(!align);
    req.set_store(true);
    v1::BlendResponse resp;
    const grpc::Status s = rpc.stub().Blend(&ctx, req, &resp);
    if (!align) {
      ASSERT_TRUE(s.ok()) << Describe(s);
      EXPECT_EQ(resp.bvh().find("nan"), std::string::npos);
      std::string stored;
      ASSERT_TRUE(rpc.Download(resp.stored_clip_id(), &stored).ok());
      EXPECT_EQ(stored, resp.bvh());
      // It analyzes again as a query: the stored text is inside the rule.
      grpc::ClientContext q;
      Rpc::SetTimeout(q, std::chrono::seconds(30));
      v1::FindSimilarRequest fr;
      fr.set_bvh(stored);
      v1::FindSimilarResponse out;
      EXPECT_TRUE(rpc.stub().FindSimilar(&q, fr, &out).ok());
    } else {
      // Aligned, B's root would travel from 9e8 to 1.2e9.
      EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << Describe(s);
      EXPECT_NE(s.error_message().find("joint 'Hips' channel Xposition"), std::string::npos)
          << s.error_message();
    }
  }
  EXPECT_EQ(rpc.ClipCount(), 3);
}

}  // namespace
}  // namespace motiondb::testing
