// Retrieval metrics (engine/retrieval_eval.h) on hand-computed rankings, labels from file names,
// and the ranking quality floor on labelled/bandai-namco-1, so the ranking cannot silently get
// worse.
#include "engine/retrieval_eval.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "engine/bvh_reader.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

namespace fs = std::filesystem;

// Labels a a a b b b c. Query 0 (a, 2 relevant: 1 and 2) ranks 3 1 4 2 5 6 -> relevant at
// positions 2 and 4: AP = (1/2 + 2/4) / 2 = 0.5, P@5 = 2/5, top-1 no.
// Query 3 (b, relevant 4 and 5) ranks 4 5 0 1 2 6: AP = (1 + 1) / 2 = 1, P@5 = 2/5, top-1 yes.
// Query 6 (c) has no other c: not scored. Other queries: empty lists score AP 0, P@5 0.
TEST(RetrievalEvalTest, HandComputedMetrics) {
  const std::vector<std::string> labels = {"a", "a", "a", "b", "b", "b", "c"};
  std::vector<std::vector<std::size_t>> ranked(7);
  ranked[0] = {3, 1, 4, 2, 5, 6};
  ranked[3] = {4, 5, 0, 1, 2, 6};
  // The verdict calls (0,1) a-a, (1,3) a-b, (4,5) b-b similar: precision 2/3; same-label pairs:
  // 3 (a) + 3 (b) = 6, recall 2/6.
  const std::vector<std::pair<std::size_t, std::size_t>> similar = {{0, 1}, {1, 3}, {4, 5}};
  auto m = ScoreRetrieval(labels, ranked, similar);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->queries, 6);
  EXPECT_NEAR(m->precision_at_5, (0.4 + 0.4) / 6, 1e-12);
  EXPECT_NEAR(m->mean_average_precision, (0.5 + 1.0) / 6, 1e-12);
  EXPECT_NEAR(m->top1, 1.0 / 6, 1e-12);
  EXPECT_EQ(m->verdict_pairs, 3);
  EXPECT_EQ(m->verdict_same_label, 2);
  EXPECT_EQ(m->same_label_pairs, 6);
  EXPECT_NEAR(m->verdict_precision, 2.0 / 3, 1e-12);
  EXPECT_NEAR(m->verdict_recall, 2.0 / 6, 1e-12);
}

// The same ranked lists give the top-5 confusions: query 0 (a) has b at places 1, 3 and 5,
// query 3 (b) has a at places 3, 4 and 5 (c at place 6 is past the top 5). Ties in count keep
// label order.
TEST(RetrievalEvalTest, ConfusionsCountTheTopFive) {
  const std::vector<std::string> labels = {"a", "a", "a", "b", "b", "b", "c"};
  std::vector<std::vector<std::size_t>> ranked(7);
  ranked[0] = {3, 1, 4, 2, 5, 6};
  ranked[3] = {4, 5, 0, 1, 2, 6};
  auto m = ScoreRetrieval(labels, ranked, {});
  ASSERT_TRUE(m.ok());
  ASSERT_EQ(m->confusions.size(), 2u);
  EXPECT_EQ(m->confusions[0].query, "a");
  EXPECT_EQ(m->confusions[0].result, "b");
  EXPECT_EQ(m->confusions[0].count, 3);
  EXPECT_EQ(m->confusions[1].query, "b");
  EXPECT_EQ(m->confusions[1].result, "a");
  EXPECT_EQ(m->confusions[1].count, 3);
}

TEST(RetrievalEvalTest, GroupsFromFileNames) {
  EXPECT_EQ(
      *GroupFromFileName("/x/dataset-2_walk-turn-left_elderly_003.bvh", CrossValidation::kStyle),
      "elderly");
  EXPECT_EQ(*GroupFromFileName("dataset-2_walk-turn-left_elderly_003.bvh", CrossValidation::kTake),
            "003");
  EXPECT_FALSE(GroupFromFileName("cmu_01_01.bvh", CrossValidation::kStyle).ok());
  EXPECT_FALSE(GroupFromFileName("dataset-2_walk_x_003.bvh", CrossValidation::kNone).ok());
  EXPECT_EQ(*ParseCrossValidation("take"), CrossValidation::kTake);
  EXPECT_FALSE(ParseCrossValidation("fold").ok());
}

TEST(RetrievalEvalTest, RejectsInconsistentInput) {
  const std::vector<std::string> labels = {"a", "a"};
  EXPECT_FALSE(ScoreRetrieval(labels, {{1}}, {}).ok());             // one list for two labels
  EXPECT_FALSE(ScoreRetrieval(labels, {{1}, {2}}, {}).ok());        // index 2 out of range
  EXPECT_FALSE(ScoreRetrieval(labels, {{1}, {0}}, {{0, 5}}).ok());  // pair out of range
  EXPECT_TRUE(ScoreRetrieval(labels, {{1}, {0}}, {{0, 1}}).ok());
}

TEST(RetrievalEvalTest, LabelsFromFileNames) {
  EXPECT_EQ(*LabelFromFileName("/x/dataset-1_walk_normal_001.bvh"), "walk");
  EXPECT_EQ(*LabelFromFileName("dataset-2_walk-back_old_002.bvh"), "walk-back");
  EXPECT_FALSE(LabelFromFileName("cmu_01_01_fairmotion_120fps.bvh").ok());
  EXPECT_EQ(*LabelFromFileName("cmu_01_01_fairmotion_120fps.bvh", "^cmu_(\\d+)_"), "01");
  EXPECT_FALSE(LabelFromFileName("a.bvh", "no group").ok());
  EXPECT_FALSE(LabelFromFileName("a.bvh", "(unclosed").ok());
  EXPECT_TRUE(ValidateLabelPattern("").ok());
  EXPECT_TRUE(ValidateLabelPattern("_(\\w+)_").ok());
  EXPECT_FALSE(ValidateLabelPattern("\\w+").ok());
  EXPECT_FALSE(ValidateLabelPattern("([").ok());
}

// The default ranking on the labelled Bandai set, every energy mode, ranked exactly as
// FindSimilar ranks. Floors a little below the measured figures (docs/ranking.md).
TEST(RetrievalEvalTest, BandaiRankingQuality) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto files = testing::CorpusFiles("labelled/bandai-namco-1");
  ASSERT_EQ(files.size(), 90u);
  std::vector<Clip> clips;
  std::vector<std::string> labels;
  for (const auto& f : files) {
    auto clip = ReadBvhFile(f);
    ASSERT_TRUE(clip.ok()) << f;
    clips.push_back(std::move(clip).value());
    auto label = LabelFromFileName(f);
    ASSERT_TRUE(label.ok()) << f;
    labels.push_back(*label);
  }
  struct Floor {
    EnergyMode mode;
    double p5, map, top1;
  };
  // Measured with signature version 4 (docs/ranking.md): rotvec 0.858 / 0.821 / 0.867,
  // euler 0.827 / 0.808 / 0.822, paper 0.811 / 0.771 / 0.833.
  const Floor floors[] = {{EnergyMode::kRotvec, 0.85, 0.815, 0.86},
                          {EnergyMode::kEuler, 0.82, 0.80, 0.81},
                          {EnergyMode::kPaper, 0.805, 0.765, 0.825}};
  for (const Floor& floor : floors) {
    AnalysisOptions o;
    o.energy.mode = floor.mode;
    std::vector<Signature> sigs;
    for (const Clip& c : clips) {
      auto s = Analyze(c, o);
      ASSERT_TRUE(s.ok());
      sigs.push_back(std::move(s).value());
    }
    for (ResultOrder order : {ResultOrder::kDistance, ResultOrder::kVerdictFirst}) {
      auto m = EvaluateRetrieval(sigs, labels, {}, SimilarityRule::kJoints, order);
      ASSERT_TRUE(m.ok()) << m.status().ToString();
      std::printf(
          "Bandai %-6s %-13s P@5 %.3f mAP %.3f top-1 %.3f; verdict precision %.3f recall %.4f "
          "(%d pairs)\n",
          EnergyModeName(floor.mode),
          order == ResultOrder::kDistance ? "distance" : "verdict-first", m->precision_at_5,
          m->mean_average_precision, m->top1, m->verdict_precision, m->verdict_recall,
          m->verdict_pairs);
      if (order != ResultOrder::kDistance) continue;
      EXPECT_GE(m->precision_at_5, floor.p5) << EnergyModeName(floor.mode);
      EXPECT_GE(m->mean_average_precision, floor.map) << EnergyModeName(floor.mode);
      EXPECT_GE(m->top1, floor.top1) << EnergyModeName(floor.mode);
    }
  }
}

// The shipped ranking's figures on both tuning sets, ranked against the whole set and
// cross-validated (engine/retrieval_eval.h EvaluateRetrievalHeldOut: held-out styles or takes
// never enter the library statistics), pinned within kMargin either way: a change to the
// ranking that moves them must say so here and in docs/ranking.md.
TEST(RetrievalEvalTest, CrossValidatedRankingQuality) {
  MOTIONDB_REQUIRE_CORPUS();
  constexpr double kMargin = 0.01;
  struct Pin {
    const char* set;
    CrossValidation cv;
    double p5, map;
  };
  const Pin pins[] = {
      {"labelled/bandai-namco-1", CrossValidation::kNone, 0.858, 0.821},
      {"labelled/bandai-namco-1", CrossValidation::kStyle, 0.880, 0.841},
      {"labelled/bandai-namco-2-train", CrossValidation::kNone, 0.917, 0.891},
      {"labelled/bandai-namco-2-train", CrossValidation::kStyle, 0.926, 0.915},
      {"labelled/bandai-namco-2-train", CrossValidation::kTake, 0.924, 0.931},
  };
  std::string loaded;
  std::vector<Signature> sigs;
  std::vector<std::string> labels, styles, takes;
  for (const Pin& pin : pins) {
    if (loaded != pin.set) {
      loaded = pin.set;
      sigs.clear(), labels.clear(), styles.clear(), takes.clear();
      for (const auto& f : testing::CorpusFiles(pin.set)) {
        auto clip = ReadBvhFile(f);
        ASSERT_TRUE(clip.ok()) << f;
        auto s = Analyze(*clip);
        ASSERT_TRUE(s.ok()) << f;
        sigs.push_back(std::move(s).value());
        labels.push_back(*LabelFromFileName(f));
        styles.push_back(*GroupFromFileName(f, CrossValidation::kStyle));
        takes.push_back(*GroupFromFileName(f, CrossValidation::kTake));
      }
    }
    auto m = pin.cv == CrossValidation::kNone
                 ? EvaluateRetrieval(sigs, labels)
                 : EvaluateRetrievalHeldOut(sigs, labels,
                                            pin.cv == CrossValidation::kStyle ? styles : takes);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    std::printf("%s cv %s: P@5 %.3f mAP %.3f top-1 %.3f\n", pin.set, CrossValidationName(pin.cv),
                m->precision_at_5, m->mean_average_precision, m->top1);
    EXPECT_NEAR(m->precision_at_5, pin.p5, kMargin)
        << pin.set << " " << CrossValidationName(pin.cv);
    EXPECT_NEAR(m->mean_average_precision, pin.map, kMargin)
        << pin.set << " " << CrossValidationName(pin.cv);
  }
}

}  // namespace
}  // namespace motiondb
