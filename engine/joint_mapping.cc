#include "engine/joint_mapping.h"

#include <array>
#include <cctype>
#include <set>
#include <utility>

namespace motiondb {

namespace {

enum class Side { kNone, kLeft, kRight };

struct Parsed {
  Side side = Side::kNone;
  std::string stem;  // lower case, side and rig prefixes removed
};

bool IsUpper(char c) { return c >= 'A' && c <= 'Z'; }

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool StartsWith(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }
bool EndsWith(std::string_view s, std::string_view p) {
  return s.size() >= p.size() && s.substr(s.size() - p.size()) == p;
}

// Splits a joint name into side and body-part stem. Understands namespace prefixes
// ("mixamorig:"), "CC_Base_", and the side spellings of the corpus rigs: LeftArm, L_Thigh,
// UpperArm_L, lHip, LThumb / LHipJoint.
Parsed Parse(std::string_view name) {
  if (const auto colon = name.rfind(':'); colon != std::string_view::npos) {
    name = name.substr(colon + 1);
  }
  if (StartsWith(name, "CC_Base_")) name.remove_prefix(8);
  Parsed p;
  if (name == "RL_BoneRoot") {
    p.stem = "rl_boneroot";
    return p;
  }
  if (StartsWith(name, "Left")) {
    p.side = Side::kLeft;
    name.remove_prefix(4);
  } else if (StartsWith(name, "Right")) {
    p.side = Side::kRight;
    name.remove_prefix(5);
  } else if (StartsWith(name, "L_")) {
    p.side = Side::kLeft;
    name.remove_prefix(2);
  } else if (StartsWith(name, "R_")) {
    p.side = Side::kRight;
    name.remove_prefix(2);
  } else if (EndsWith(name, "_L")) {
    p.side = Side::kLeft;
    name.remove_suffix(2);
  } else if (EndsWith(name, "_R")) {
    p.side = Side::kRight;
    name.remove_suffix(2);
  } else if (name.size() >= 2 &&
             (name[0] == 'l' || name[0] == 'r' || name[0] == 'L' || name[0] == 'R') &&
             IsUpper(name[1])) {
    p.side = (name[0] == 'l' || name[0] == 'L') ? Side::kLeft : Side::kRight;
    name.remove_prefix(1);
  }
  if (StartsWith(name, "_")) name.remove_prefix(1);
  p.stem = Lower(name);
  return p;
}

struct Entry {
  const char* stem;
  const char* part;
};

// Body parts without a side.
constexpr std::array kCentre = {
    Entry{"hips", "hips"},           Entry{"hip", "hips"},
    Entry{"rootjoint", "hips"},      Entry{"pelvis", "pelvis"},
    Entry{"joint_root", "root"},     Entry{"rl_boneroot", "root"},
    Entry{"spine", "spine"},         Entry{"lowerback", "spine"},
    Entry{"waist", "spine"},         Entry{"pelvis_lowerback", "spine"},
    Entry{"spine1", "chest"},        Entry{"chest", "chest"},
    Entry{"spine01", "chest"},       Entry{"lowerback_torso", "chest"},
    Entry{"spine2", "upper_chest"},  Entry{"chest2", "upper_chest"},
    Entry{"spine02", "upper_chest"}, Entry{"spine3", "upper_chest2"},
    Entry{"neck", "neck"},           Entry{"necktwist01", "neck"},
    Entry{"neck1", "upper_neck"},    Entry{"necktwist02", "upper_neck"},
    Entry{"head", "head"},           Entry{"torso_head", "head"},
};

// Body parts with a side (the canonical name gets "left_" / "right_").
constexpr std::array kSided = {
    Entry{"upleg", "upper_leg"},
    Entry{"upperleg", "upper_leg"},
    Entry{"thigh", "upper_leg"},
    Entry{"hip", "upper_leg"},
    Entry{"leg", "lower_leg"},
    Entry{"lowleg", "lower_leg"},
    Entry{"lowerleg", "lower_leg"},
    Entry{"calf", "lower_leg"},
    Entry{"knee", "lower_leg"},
    Entry{"foot", "foot"},
    Entry{"ankle", "foot"},
    Entry{"toebase", "toe"},
    Entry{"toes", "toe"},
    Entry{"toe", "toe"},
    Entry{"toejoint", "toe"},
    Entry{"collar", "shoulder"},
    Entry{"clavicle", "shoulder"},
    Entry{"torso_clavicle", "shoulder"},
    Entry{"shoulder", "shoulder"},
    Entry{"arm", "upper_arm"},
    Entry{"uparm", "upper_arm"},
    Entry{"upperarm", "upper_arm"},
    Entry{"forearm", "lower_arm"},
    Entry{"lowarm", "lower_arm"},
    Entry{"lowerarm", "lower_arm"},
    Entry{"elbow", "lower_arm"},
    Entry{"hand", "hand"},
    Entry{"wrist", "hand"},
    Entry{"hipjoint", "hip_joint"},
    Entry{"eye", "eye"},
    Entry{"fingerbase", "finger_base"},
    Entry{"fingers", "fingers"},
};

// Finger stems: [hand]thumb|index|middle|mid|ring|pinky[digit] -> thumb1 ...
std::string FingerPart(const std::string& stem) {
  std::string_view s = stem;
  if (StartsWith(s, "hand")) s.remove_prefix(4);
  static constexpr std::array<std::pair<const char*, const char*>, 6> kFingers = {{
      {"thumb", "thumb"},
      {"index", "index"},
      {"middle", "middle"},
      {"mid", "middle"},
      {"ring", "ring"},
      {"pinky", "pinky"},
  }};
  for (const auto& [spelling, finger] : kFingers) {
    if (!StartsWith(s, spelling)) continue;
    std::string_view rest = s.substr(std::string_view(spelling).size());
    if (rest.empty()) return std::string(finger) + "1";
    if (rest.size() == 1 && rest[0] >= '1' && rest[0] <= '4') return std::string(finger) + rest[0];
    return "";
  }
  return "";
}

std::string SidePrefix(Side s) { return s == Side::kLeft ? "left_" : "right_"; }

std::string CanonicalOf(const Parsed& p) {
  if (p.side == Side::kNone) {
    for (const Entry& e : kCentre) {
      if (p.stem == e.stem) return e.part;
    }
    return "";
  }
  for (const Entry& e : kSided) {
    if (p.stem == e.stem) return SidePrefix(p.side) + e.part;
  }
  const std::string finger = FingerPart(p.stem);
  return finger.empty() ? "" : SidePrefix(p.side) + finger;
}

std::string DetectRig(const Skeleton& sk) {
  bool mixamo = false, iclone = false, bandai = false, lhip = false, root_joint = false,
       cmu_hip = false, lower_back = false;
  for (const Joint& j : sk.joints) {
    const std::string_view n = j.name;
    mixamo |= StartsWith(n, "mixamorig:");
    iclone |= StartsWith(n, "CC_Base_");
    bandai |= n == "joint_Root" || n == "UpperArm_L" || n == "UpperLeg_L";
    lhip |= n == "lHip";
    root_joint |= n == "RootJoint";
    cmu_hip |= n == "LHipJoint";
    lower_back |= n == "LowerBack";
  }
  if (mixamo) return "mixamo";
  if (iclone) return "iclone";
  if (bandai) return "bandai";
  if (root_joint && lhip) return "games105";
  if (cmu_hip && lower_back) return "cmu";
  return "";
}

}  // namespace

std::string CanonicalJointName(std::string_view joint_name) {
  return CanonicalOf(Parse(joint_name));
}

JointMapping MapSkeleton(const Skeleton& skeleton) {
  JointMapping m;
  const std::size_t n = skeleton.joints.size();
  std::vector<Parsed> parsed(n);
  bool has_lower_back = false;
  bool collar[2] = {false, false};  // a collar/clavicle joint exists on the left / right
  for (std::size_t i = 0; i < n; ++i) {
    parsed[i] = Parse(skeleton.joints[i].name);
    const Parsed& p = parsed[i];
    if (p.side == Side::kNone && p.stem == "lowerback") has_lower_back = true;
    if (p.side != Side::kNone &&
        (p.stem == "collar" || p.stem == "clavicle" || p.stem == "torso_clavicle")) {
      collar[p.side == Side::kLeft ? 0 : 1] = true;
    }
  }
  m.canonical.resize(n);
  std::set<std::string> used;
  bool any = false;
  for (std::size_t i = 0; i < n; ++i) {
    const Parsed& p = parsed[i];
    std::string c = CanonicalOf(p);
    // Context the name alone cannot give: CMU counts LowerBack as the first spine joint, so its
    // Spine / Spine1 sit one higher; where a collar exists, "Shoulder" is the upper arm
    // (mocapbank, GAMES-105), not the clavicle (CMU, Mixamo).
    if (has_lower_back && p.side == Side::kNone) {
      if (p.stem == "spine") c = "chest";
      if (p.stem == "spine1") c = "upper_chest";
    }
    if (p.side != Side::kNone && p.stem == "shoulder" && collar[p.side == Side::kLeft ? 0 : 1]) {
      c = SidePrefix(p.side) + "upper_arm";
    }
    // Canonical names are unique within a skeleton: the first joint in file order keeps it.
    if (!c.empty() && !used.insert(c).second) c.clear();
    any |= !c.empty();
    m.canonical[i] = std::move(c);
  }
  m.rig = DetectRig(skeleton);
  if (m.rig.empty()) m.rig = any ? "generic" : "unknown";
  return m;
}

}  // namespace motiondb
