// SPDX-License-Identifier: MIT
#include "presets.h"

#include <array>
#include <string>
#include <string_view>

namespace mocap::retarget::internal {
namespace {

using R = Role;

std::string Expand(std::string_view pattern, std::string_view side) {
  std::string s(pattern);
  const size_t at = s.find('#');
  if (at != std::string::npos) s.replace(at, 1, side);
  return s;
}

// Torso joint names for hips, spine, chest, upper chest, neck, head ("" = role not in the rig).
using TorsoNames = std::array<std::string_view, 6>;
constexpr std::array<Role, 6> kTorsoRoles = {R::kHips, R::kSpine, R::kChest, R::kUpperChest, R::kNeck, R::kHead};
// Limb joint names with '#' where the side text goes, for the left roles shoulder, upper arm,
// lower arm, hand, upper leg, lower leg, foot, toes ("" = role not in the rig).
using LimbNames = std::array<std::string_view, 8>;
constexpr std::array<Role, 8> kLimbRoles = {R::kLeftShoulder, R::kLeftUpperArm, R::kLeftLowerArm, R::kLeftHand,
                                            R::kLeftUpperLeg, R::kLeftLowerLeg, R::kLeftFoot, R::kLeftToes};
// Mixamo's limb names, which the cgspeed CMU conversion uses too.
constexpr LimbNames kMixamoLimbs = {"#Shoulder", "#Arm", "#ForeArm", "#Hand", "#UpLeg", "#Leg", "#Foot", "#ToeBase"};

struct Builder {
  Preset preset;
  Builder& Center(Role role, std::string_view name) {
    preset.roles.emplace_back(role, std::string(name));
    return *this;
  }
  // `pattern` has '#' where the side text goes.
  Builder& Pair(Role left_role, std::string_view pattern, std::string_view left, std::string_view right) {
    preset.roles.emplace_back(left_role, Expand(pattern, left));
    preset.roles.emplace_back(MirrorRole(left_role), Expand(pattern, right));
    return *this;
  }
  Builder& Torso(const TorsoNames& names) {
    for (size_t i = 0; i < names.size(); ++i) {
      if (!names[i].empty()) Center(kTorsoRoles[i], names[i]);
    }
    return *this;
  }
  Builder& Limbs(const LimbNames& patterns, std::string_view left, std::string_view right) {
    for (size_t i = 0; i < patterns.size(); ++i) {
      if (!patterns[i].empty()) Pair(kLimbRoles[i], patterns[i], left, right);
    }
    return *this;
  }
  // Both hands' 15 finger joints; name(f, k) is the pattern of finger f (thumb = 0), joint k.
  template <class NameFn>
  Builder& Fingers(NameFn name, std::string_view left, std::string_view right) {
    for (int f = 0; f < 5; ++f) {
      for (int k = 0; k < 3; ++k) Pair(RoleAt(kFirstFingerRole + f * 3 + k), name(f, k), left, right);
    }
    return *this;
  }
};

constexpr const char* kFingerNames[] = {"Thumb", "Index", "Middle", "Ring", "Pinky"};

Builder Make(std::string_view name, const TorsoNames& torso, const LimbNames& limbs, std::string_view left,
             std::string_view right) {
  Builder b{Preset{std::string(name), {}}};
  b.Torso(torso).Limbs(limbs, left, right);
  return b;
}

std::vector<Preset> MakePresets() {
  std::vector<Preset> out;
  // CMU ASF (VICON): one joint per bone, named by the bone.
  out.push_back(Make("cmu_asf", {"root", "lowerback", "upperback", "thorax", "lowerneck", "head"},
                     {"#clavicle", "#humerus", "#radius", "#wrist", "#femur", "#tibia", "#foot", "#toes"}, "l", "r")
                    .preset);
  // CMU BVH conversion by cgspeed (Hips, LowerBack, Spine, Spine1, Neck, Neck1, Head, ...).
  out.push_back(
      Make("cmu_cgspeed_bvh", {"Hips", "LowerBack", "Spine", "Spine1", "Neck", "Head"}, kMixamoLimbs, "Left", "Right")
          .preset);
  // Mixamo (matched after removing the "mixamorig:" namespace).
  out.push_back(Make("mixamo", {"Hips", "Spine", "Spine1", "Spine2", "Neck", "Head"}, kMixamoLimbs, "Left", "Right")
                    .Fingers([](int f, int k) { return std::string("#Hand") + kFingerNames[f] + std::to_string(k + 1); },
                             "Left", "Right")
                    .preset);
  // MakeHuman default skeleton (default.mhskel, 163 bones; also its BVH export tpose.bvh).
  out.push_back(Make("makehuman_default", {"root", "spine04", "spine02", "spine01", "neck01", "head"},
                     {"clavicle.#", "upperarm01.#", "lowerarm01.#", "wrist.#", "upperleg01.#", "lowerleg01.#",
                      "foot.#", "toe3-1.#"},
                     "L", "R")
                    .Fingers([](int f, int k) { return "finger" + std::to_string(f + 1) + "-" + std::to_string(k + 1) + ".#"; },
                             "L", "R")
                    .preset);
  // MakeHuman 75-joint BVH rig (walk1.bvh: Root, Spine1..3, UpArm_L, ...).
  out.push_back(Make("makehuman_bvh75", {"Root", "Spine1", "Spine2", "Spine3", "Neck", "Head"},
                     {"Clavicle_#", "UpArm_#", "LoArm_#", "Hand_#", "UpLeg_#", "LoLeg_#", "Foot_#", "Toe_#"}, "L", "R")
                    .Fingers([](int f, int k) { return std::string(kFingerNames[f]) + std::to_string(k + 1) + "_#"; },
                             "L", "R")
                    .preset);
  // Bandai-Namco Research Motiondataset (joint_Root above Hips).
  out.push_back(Make("bandai_namco", {"Hips", "Spine", "Chest", "", "Neck", "Head"},
                     {"Shoulder_#", "UpperArm_#", "LowerArm_#", "Hand_#", "UpperLeg_#", "LowerLeg_#", "Foot_#",
                      "Toes_#"},
                     "L", "R")
                    .preset);
  {  // Khronos glTF sample CesiumMan (node names as in CesiumMan.glb): its arm names have no side pattern.
    Builder b = Make("gltf_cesium_man",
                     {"Skeleton_torso_joint_1", "Skeleton_torso_joint_2", "torso_joint_3", "", "Skeleton_neck_joint_1",
                      "Skeleton_neck_joint_2"},
                     {}, "", "");
    b.Center(R::kLeftUpperArm, "Skeleton_arm_joint_L__4_").Center(R::kLeftLowerArm, "Skeleton_arm_joint_L__3_")
        .Center(R::kLeftHand, "Skeleton_arm_joint_L__2_").Center(R::kRightUpperArm, "Skeleton_arm_joint_R")
        .Center(R::kRightLowerArm, "Skeleton_arm_joint_R__2_").Center(R::kRightHand, "Skeleton_arm_joint_R__3_");
    b.Limbs({"", "", "", "", "leg_joint_#_1", "leg_joint_#_2", "leg_joint_#_3", "leg_joint_#_5"}, "L", "R");
    out.push_back(std::move(b.preset));
  }
  // Khronos glTF sample RiggedFigure.
  out.push_back(Make("gltf_rigged_figure", {"torso_joint_1", "torso_joint_2", "torso_joint_3", "", "neck_joint_1",
                                            "neck_joint_2"},
                     {"", "arm_joint_#_1", "arm_joint_#_2", "arm_joint_#_3", "leg_joint_#_1", "leg_joint_#_2",
                      "leg_joint_#_3", "leg_joint_#_5"},
                     "L", "R")
                    .preset);
  return out;
}

}  // namespace

const std::vector<Preset>& Presets() {
  static const std::vector<Preset> presets = MakePresets();
  return presets;
}

}  // namespace mocap::retarget::internal
