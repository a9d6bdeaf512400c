// Analyze() on every corpus file, the feature layout, and agreement of energies and grouping
// with the independent Python reference (tests/reference/method_reference.py) to 1e-6 relative.
#include "engine/signature.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "engine/bvh_reader.h"
#include "engine/motion_features.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

namespace fs = std::filesystem;

TEST(SignatureTest, FeatureSlotsLayout) {
  const auto& slots = FeatureSlots();
  ASSERT_EQ(slots.size(), 21u);
  EXPECT_EQ(slots.front(), "hips");
  EXPECT_EQ(slots[5], "left_shoulder");
  EXPECT_EQ(slots.back(), "right_toe");
  EXPECT_EQ(std::set<std::string>(slots.begin(), slots.end()).size(), slots.size());
}

TEST(SignatureTest, TwoJointFixtureFeaturesAndMissingSlots) {
  auto clip = ReadBvhFile(testing::TestDataDir() / "energy/two_joint.bvh");
  ASSERT_TRUE(clip.ok()) << clip.status().ToString();
  auto s = Analyze(*clip);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->frames, 4);
  EXPECT_EQ(s->height, 2);
  EXPECT_EQ(s->features.size(), static_cast<std::size_t>(FlatFeatureSize()));
  // Only "Hips" is a canonical slot here; the other 20 slots are missing and their energies 0.
  // (Frame time 0.25 s: no smoothing, SmoothForFeatures needs h >= 1, so the energy is E's.)
  EXPECT_EQ(s->missing_slots.size(), 20u);
  EXPECT_NEAR(s->features[0], 2.0 * 60 / 180 / 0.75, 1e-12);
  for (std::size_t i = 3; i < 63; ++i) EXPECT_EQ(s->features[i], 0.0);
  EXPECT_EQ(s->MajorJointNames(), (std::vector<std::string>{"Hips"}));
}

TEST(SignatureTest, RejectsEmptyOrInconsistentClips) {
  Clip empty;
  EXPECT_FALSE(Analyze(empty).ok());
  auto clip = ReadBvhFile(testing::TestDataDir() / "energy/two_joint.bvh");
  ASSERT_TRUE(clip.ok());
  Clip bad = clip->Copy();
  bad.motion.values.pop_back();
  EXPECT_FALSE(Analyze(bad).ok());
}

TEST(SignatureTest, EveryCorpusFileAnalyzes) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto files = testing::CorpusFiles();
  ASSERT_EQ(files.size(), testing::CorpusManifestCount());
  for (const fs::path& f : files) {
    auto clip = ReadBvhFile(f);
    ASSERT_TRUE(clip.ok()) << f << ": " << clip.status().ToString();
    for (EnergyMode m : {EnergyMode::kRotvec, EnergyMode::kEuler, EnergyMode::kPaper}) {
      AnalysisOptions o;
      o.energy.mode = m;
      auto s = Analyze(*clip, o);
      ASSERT_TRUE(s.ok()) << f << ": " << s.status().ToString();
      ASSERT_EQ(s->joints.size(), clip->skeleton.joints.size());
      ASSERT_FALSE(s->grouping.clusters.empty());
      EXPECT_FALSE(s->grouping.major().joints.empty()) << f;
      EXPECT_EQ(s->features.size(), static_cast<std::size_t>(FlatFeatureSize()));
      for (double x : s->features) EXPECT_TRUE(std::isfinite(x)) << f;
      // Energies and their distribution are >= 0 (pose heights may be negative: feet).
      for (int i = 0; i < GroupOffset(FeatureGroup::kTravel); ++i) EXPECT_GE(s->features[i], 0);
      for (const JointEnergy& e : s->joints) EXPECT_TRUE(std::isfinite(e.energy) && e.energy >= 0);
    }
  }
}

// ---------------------------------------------------------------- the independent reference

std::string RunCommand(const std::string& cmd, int* status) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) {
    *status = -1;
    return out;
  }
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  *status = pclose(p);
  return out;
}

// The interpreter, resolved once: going through a version-manager shim on every call costs
// seconds on a loaded machine.
const std::string& Python() {
  static const std::string path = [] {
    int st = 0;
    std::string out =
        RunCommand("python3 -c 'import json, math, sys; print(sys.executable)' 2>/dev/null", &st);
    while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
    return st == 0 ? out : std::string();
  }();
  return path;
}

bool Close(double a, double b) {
  return std::abs(a - b) <= 1e-6 * std::max(std::abs(a), std::abs(b)) + 1e-12;
}

fs::path ReferenceScript() {
  return testing::TestDataDir().parent_path() / "reference/method_reference.py";
}

// Runs the reference once for all six mode/normalisation pairs and compares each with
// Analyze(): per-joint weight, energy and its three axis terms, cluster of every joint, and
// every cluster's members, EC and sigma.
void CompareWithReference(const fs::path& file, int clusters, const std::string& limits = "") {
  SCOPED_TRACE(file.filename().string() + " K=" + std::to_string(clusters) + " " + limits);
  std::ostringstream cmd;
  cmd << "'" << Python() << "' '" << ReferenceScript().string() << "' '" << file.string()
      << "' --energy all --normalize all --clusters "
      << (clusters == 0 ? std::string("auto") : std::to_string(clusters));
  if (!limits.empty()) cmd << " --limits '" << limits << "'";
  int st = 0;
  const std::string out = RunCommand(cmd.str(), &st);
  ASSERT_EQ(st, 0) << cmd.str();
  const nlohmann::json all = nlohmann::json::parse(out);

  auto clip = ReadBvhFile(file);
  ASSERT_TRUE(clip.ok()) << clip.status().ToString();
  int compared = 0;
  for (EnergyMode mode : {EnergyMode::kRotvec, EnergyMode::kEuler, EnergyMode::kPaper}) {
    for (EnergyNormalization norm : {EnergyNormalization::kPerSecond, EnergyNormalization::kNone}) {
      const std::string key = std::string(EnergyModeName(mode)) + " " + NormalizationName(norm);
      SCOPED_TRACE(key);
      ASSERT_TRUE(all.contains(key));
      const nlohmann::json& ref = all[key];
      AnalysisOptions o;
      o.energy.mode = mode;
      o.energy.normalization = norm;
      o.grouping.clusters = clusters;
      if (!limits.empty()) {
        auto rom = RangeOfMotion::ReadFile(limits);
        ASSERT_TRUE(rom.ok()) << rom.status().ToString();
        o.energy.range_of_motion = *rom;
      }
      auto s = Analyze(*clip, o);
      ASSERT_TRUE(s.ok()) << s.status().ToString();

      ASSERT_EQ(ref["frames"].get<int>(), s->frames);
      ASSERT_EQ(ref["height"].get<int>(), s->height);
      const auto& rj = ref["joints"];
      ASSERT_EQ(rj.size(), s->joints.size());
      for (std::size_t i = 0; i < s->joints.size(); ++i) {
        const JointEnergy& e = s->joints[i];
        ASSERT_EQ(rj[i]["name"].get<std::string>(), s->joint_names[i]);
        EXPECT_EQ(rj[i]["weight"].get<int>(), e.weight) << s->joint_names[i];
        EXPECT_TRUE(Close(rj[i]["energy"].get<double>(), e.energy))
            << s->joint_names[i] << ": reference " << rj[i]["energy"].get<double>() << " engine "
            << e.energy;
        const char* axes[] = {"energy_x", "energy_y", "energy_z"};
        for (int a = 0; a < 3; ++a) {
          EXPECT_TRUE(Close(rj[i][axes[a]].get<double>(), e.per_axis[a]))
              << s->joint_names[i] << " " << axes[a] << ": reference "
              << rj[i][axes[a]].get<double>() << " engine " << e.per_axis[a];
        }
        EXPECT_EQ(rj[i]["cluster"].get<int>(), s->grouping.cluster_of_joint[i])
            << s->joint_names[i];
        ++compared;
      }
      const auto& rc = ref["clusters"];
      ASSERT_EQ(rc.size(), s->grouping.clusters.size());
      for (std::size_t c = 0; c < rc.size(); ++c) {
        EXPECT_TRUE(Close(rc[c]["energy"].get<double>(), s->grouping.clusters[c].energy));
        EXPECT_TRUE(Close(rc[c]["stddev"].get<double>(), s->grouping.clusters[c].stddev));
        EXPECT_EQ(rc[c]["joints"].get<std::vector<int>>(), s->grouping.clusters[c].joints);
      }
    }
  }
  EXPECT_EQ(compared, 6 * static_cast<int>(clip->skeleton.joints.size()));
}

const char* kReferenceFiles[] = {
    "labelled/bandai-namco-1/dataset-1_dash_normal_001.bvh",
    "variety/cmu31_dme_example_crlf_120fps.bvh",
    "variety/mixamo_55joint_zyx.bvh",
    "variety/cmu_iclone_002_03_runjog.bvh",
    "variety/games105_walk60_xyz_metres_crlf.bvh",
    "variety/fairmotion_sinusoidal_4joint_xyz.bvh",
};

TEST(SignatureTest, AgreesWithIndependentReference) {
  MOTIONDB_REQUIRE_CORPUS();
  if (Python().empty()) MOTIONDB_SKIP_MISSING("python3 not found; the reference check needs it");
  for (const char* rel : kReferenceFiles) {
    CompareWithReference(testing::CorpusDir() / rel, 0);  // automatic K
  }
  // A fixed K on two rigs as well.
  CompareWithReference(testing::CorpusDir() / kReferenceFiles[0], 3);
  CompareWithReference(testing::CorpusDir() / kReferenceFiles[3], 4);
}

TEST(SignatureTest, FixtureAgreesWithReferenceIncludingLimits) {
  if (Python().empty()) MOTIONDB_SKIP_MISSING("python3 not found; the reference check needs it");
  const fs::path f = testing::TestDataDir() / "energy/two_joint.bvh";
  CompareWithReference(f, 0);
  CompareWithReference(f, 2, (testing::TestDataDir() / "energy/two_joint_limits.txt").string());
}

}  // namespace
}  // namespace motiondb
