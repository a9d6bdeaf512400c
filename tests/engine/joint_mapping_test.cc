// Canonical joint names: the tables per rig family, the context rules, and every humanoid
// corpus file having its core joints mapped.
#include "engine/joint_mapping.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "engine/bvh_reader.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

Skeleton Names(const std::vector<std::string>& names) {
  Skeleton s;
  for (const std::string& n : names) {
    Joint j;
    j.name = n;
    s.joints.push_back(j);
  }
  return s;
}

std::map<std::string, std::string> MapByName(const std::vector<std::string>& names,
                                             std::string* rig = nullptr) {
  const Skeleton s = Names(names);
  const JointMapping m = MapSkeleton(s);
  if (rig) *rig = m.rig;
  std::map<std::string, std::string> out;
  for (std::size_t i = 0; i < names.size(); ++i) out[names[i]] = m.canonical[i];
  return out;
}

TEST(JointMappingTest, CanonicalJointNameAcrossRigs) {
  const std::pair<const char*, const char*> cases[] = {
      {"Hips", "hips"},
      {"mixamorig:Hips", "hips"},
      {"CC_Base_Hip", "hips"},
      {"RootJoint", "hips"},
      {"joint_Root", "root"},
      {"RL_BoneRoot", "root"},
      {"LeftUpLeg", "left_upper_leg"},
      {"mixamorig:RightUpLeg", "right_upper_leg"},
      {"UpperLeg_L", "left_upper_leg"},
      {"CC_Base_L_Thigh", "left_upper_leg"},
      {"lHip", "left_upper_leg"},
      {"LeftLeg", "left_lower_leg"},
      {"LowerLeg_R", "right_lower_leg"},
      {"CC_Base_R_Calf", "right_lower_leg"},
      {"rKnee", "right_lower_leg"},
      {"LeftLowLeg", "left_lower_leg"},
      {"LeftFoot", "left_foot"},
      {"lAnkle", "left_foot"},
      {"LeftToeBase", "left_toe"},
      {"Toes_L", "left_toe"},
      {"lToeJoint", "left_toe"},
      {"LHipJoint", "left_hip_joint"},
      {"LeftArm", "left_upper_arm"},
      {"UpperArm_L", "left_upper_arm"},
      {"CC_Base_L_Upperarm", "left_upper_arm"},
      {"LeftUpArm", "left_upper_arm"},
      {"LeftForeArm", "left_lower_arm"},
      {"LowerArm_R", "right_lower_arm"},
      {"rElbow", "right_lower_arm"},
      {"LeftHand", "left_hand"},
      {"lWrist", "left_hand"},
      {"LeftShoulder", "left_shoulder"},
      {"Shoulder_L", "left_shoulder"},
      {"CC_Base_R_Clavicle", "right_shoulder"},
      {"lTorso_Clavicle", "left_shoulder"},
      {"LeftCollar", "left_shoulder"},
      {"Spine", "spine"},
      {"Chest", "chest"},
      {"mixamorig:Spine1", "chest"},
      {"CC_Base_Waist", "spine"},
      {"pelvis_lowerback", "spine"},
      {"lowerback_torso", "chest"},
      {"Neck", "neck"},
      {"CC_Base_NeckTwist01", "neck"},
      {"Head", "head"},
      {"torso_head", "head"},
      {"LThumb", "left_thumb1"},
      {"LeftHandIndex1", "left_index1"},
      {"mixamorig:RightHandPinky3", "right_pinky3"},
      {"CC_Base_L_Mid2", "left_middle2"},
      // Not body parts we map.
      {"mixamorig:HeadTop_End", ""},
      {"CC_Base_L_ThighTwist01", ""},
      {"CC_Base_L_PinkyToe1", ""},
      {"CC_Base_JawRoot", ""},
      {"child1", ""},
      {"LeftHand_End", ""},
  };
  for (const auto& [name, canonical] : cases) {
    EXPECT_EQ(CanonicalJointName(name), canonical) << name;
  }
}

TEST(JointMappingTest, ContextRules) {
  std::string rig;
  // CMU: LowerBack is the first spine joint, so Spine and Spine1 move up one.
  auto cmu = MapByName(
      {"Hips", "LHipJoint", "LowerBack", "Spine", "Spine1", "LeftShoulder", "LeftArm"}, &rig);
  EXPECT_EQ(rig, "cmu");
  EXPECT_EQ(cmu["LowerBack"], "spine");
  EXPECT_EQ(cmu["Spine"], "chest");
  EXPECT_EQ(cmu["Spine1"], "upper_chest");
  EXPECT_EQ(cmu["LeftShoulder"], "left_shoulder");  // no collar: it is the clavicle
  // mocapbank: with a collar, Shoulder is the upper arm; Hip is the thigh.
  auto mb = MapByName({"Hips", "Chest", "LeftCollar", "LeftShoulder", "LeftElbow", "LeftWrist",
                       "LeftHip", "LeftKnee", "LeftAnkle"},
                      &rig);
  EXPECT_EQ(rig, "generic");
  EXPECT_EQ(mb["LeftCollar"], "left_shoulder");
  EXPECT_EQ(mb["LeftShoulder"], "left_upper_arm");
  EXPECT_EQ(mb["LeftElbow"], "left_lower_arm");
  EXPECT_EQ(mb["LeftHip"], "left_upper_leg");
  // Canonical names are unique: the second "hips" candidate is left unmapped.
  auto dup = MapByName({"Hips", "CC_Base_Hip"});
  EXPECT_EQ(dup["Hips"], "hips");
  EXPECT_EQ(dup["CC_Base_Hip"], "");
  MapByName({"base", "child1"}, &rig);
  EXPECT_EQ(rig, "unknown");
}

const char* kCore[] = {"hips",
                       "left_upper_leg",
                       "right_upper_leg",
                       "left_lower_leg",
                       "right_lower_leg",
                       "left_foot",
                       "right_foot",
                       "left_upper_arm",
                       "right_upper_arm",
                       "left_lower_arm",
                       "right_lower_arm",
                       "left_hand",
                       "right_hand",
                       "head"};

TEST(JointMappingTest, CoreJointsMappedOnEveryHumanoidCorpusFile) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto files = testing::CorpusFiles();
  ASSERT_EQ(files.size(), testing::CorpusManifestCount());
  std::map<std::string, int> rigs;
  int humanoid = 0;
  for (const auto& f : files) {
    auto clip = ReadBvhFile(f);
    ASSERT_TRUE(clip.ok()) << f << ": " << clip.status().ToString();
    const JointMapping m = MapSkeleton(clip->skeleton);
    ASSERT_EQ(m.canonical.size(), clip->skeleton.joints.size());
    ++rigs[m.rig];
    // The one non-humanoid file: fairmotion's 4-joint sinusoidal chain.
    if (f.filename() == "fairmotion_sinusoidal_4joint_xyz.bvh") {
      EXPECT_EQ(m.rig, "unknown");
      continue;
    }
    ++humanoid;
    const std::set<std::string> have(m.canonical.begin(), m.canonical.end());
    for (const char* c : kCore) EXPECT_TRUE(have.count(c)) << f.filename() << " lacks " << c;
    std::set<std::string> seen;
    for (const std::string& c : m.canonical) {
      if (c.empty()) continue;
      EXPECT_TRUE(seen.insert(c).second) << f.filename() << " repeats " << c;
    }
  }
  // Every file but the 4-joint sinusoidal chain.
  EXPECT_EQ(humanoid, static_cast<int>(files.size()) - 1);
  // 231 Bandai (90 + 140 labelled + dance), 5 CMU 31-joint (4 variety + 01_01), 2 Mixamo,
  // 3 iClone, 3 GAMES-105.
  EXPECT_EQ(rigs["bandai"], 231);
  EXPECT_EQ(rigs["cmu"], 5);
  EXPECT_EQ(rigs["mixamo"], 2);
  EXPECT_EQ(rigs["iclone"], 3);
  EXPECT_EQ(rigs["games105"], 3);
  EXPECT_EQ(rigs["generic"], 5);  // bvhio, bvh-toolbox, mocapbank, PyMO, Geno
  EXPECT_EQ(rigs["unknown"], 1);
}

// The same body part gets the same canonical name on the Bandai and CMU corpora, spot-checked
// on real files (guards against a table entry being silently shadowed).
TEST(JointMappingTest, RealSkeletonsSpotCheck) {
  MOTIONDB_REQUIRE_CORPUS();
  auto bandai =
      ReadBvhFile(testing::CorpusDir() / "labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh");
  ASSERT_TRUE(bandai.ok());
  const JointMapping mb = MapSkeleton(bandai->skeleton);
  EXPECT_EQ(mb.rig, "bandai");
  EXPECT_EQ(mb.canonical[bandai->skeleton.FindJoint("joint_Root")], "root");
  EXPECT_EQ(mb.canonical[bandai->skeleton.FindJoint("Chest")], "chest");
  EXPECT_EQ(mb.canonical[bandai->skeleton.FindJoint("Toes_R")], "right_toe");
  auto ic = ReadBvhFile(testing::CorpusDir() / "variety/cmu_iclone_002_01_walk.bvh");
  ASSERT_TRUE(ic.ok());
  const JointMapping mi = MapSkeleton(ic->skeleton);
  EXPECT_EQ(mi.rig, "iclone");
  EXPECT_EQ(mi.canonical[ic->skeleton.FindJoint("CC_Base_Pelvis")], "pelvis");
  EXPECT_EQ(mi.canonical[ic->skeleton.FindJoint("CC_Base_Spine02")], "upper_chest");
}

}  // namespace
}  // namespace motiondb
