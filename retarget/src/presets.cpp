// SPDX-License-Identifier: MIT
#include "presets.h"

#include <string>

namespace mocap::retarget::internal {
namespace {

using R = Role;

std::string Expand(std::string_view pattern, std::string_view side) {
  std::string s(pattern);
  const size_t at = s.find('#');
  if (at != std::string::npos) s.replace(at, 1, side);
  return s;
}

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
};

std::vector<Preset> MakePresets() {
  std::vector<Preset> out;
  auto begin = [&](std::string_view name) { return Builder{Preset{std::string(name), {}}}; };

  {  // CMU ASF (VICON): one joint per bone, named by the bone.
    Builder b = begin("cmu_asf");
    b.Center(R::kHips, "root").Center(R::kSpine, "lowerback").Center(R::kChest, "upperback")
        .Center(R::kUpperChest, "thorax").Center(R::kNeck, "lowerneck").Center(R::kHead, "head");
    b.Pair(R::kLeftShoulder, "#clavicle", "l", "r").Pair(R::kLeftUpperArm, "#humerus", "l", "r")
        .Pair(R::kLeftLowerArm, "#radius", "l", "r").Pair(R::kLeftHand, "#wrist", "l", "r")
        .Pair(R::kLeftUpperLeg, "#femur", "l", "r").Pair(R::kLeftLowerLeg, "#tibia", "l", "r")
        .Pair(R::kLeftFoot, "#foot", "l", "r").Pair(R::kLeftToes, "#toes", "l", "r");
    out.push_back(std::move(b.preset));
  }
  {  // CMU BVH conversion by cgspeed (Hips, LowerBack, Spine, Spine1, Neck, Neck1, Head, ...).
    Builder b = begin("cmu_cgspeed_bvh");
    b.Center(R::kHips, "Hips").Center(R::kSpine, "LowerBack").Center(R::kChest, "Spine")
        .Center(R::kUpperChest, "Spine1").Center(R::kNeck, "Neck").Center(R::kHead, "Head");
    b.Pair(R::kLeftShoulder, "#Shoulder", "Left", "Right").Pair(R::kLeftUpperArm, "#Arm", "Left", "Right")
        .Pair(R::kLeftLowerArm, "#ForeArm", "Left", "Right").Pair(R::kLeftHand, "#Hand", "Left", "Right")
        .Pair(R::kLeftUpperLeg, "#UpLeg", "Left", "Right").Pair(R::kLeftLowerLeg, "#Leg", "Left", "Right")
        .Pair(R::kLeftFoot, "#Foot", "Left", "Right").Pair(R::kLeftToes, "#ToeBase", "Left", "Right");
    out.push_back(std::move(b.preset));
  }
  {  // Mixamo (matched after removing the "mixamorig:" namespace).
    Builder b = begin("mixamo");
    b.Center(R::kHips, "Hips").Center(R::kSpine, "Spine").Center(R::kChest, "Spine1")
        .Center(R::kUpperChest, "Spine2").Center(R::kNeck, "Neck").Center(R::kHead, "Head");
    b.Pair(R::kLeftShoulder, "#Shoulder", "Left", "Right").Pair(R::kLeftUpperArm, "#Arm", "Left", "Right")
        .Pair(R::kLeftLowerArm, "#ForeArm", "Left", "Right").Pair(R::kLeftHand, "#Hand", "Left", "Right")
        .Pair(R::kLeftUpperLeg, "#UpLeg", "Left", "Right").Pair(R::kLeftLowerLeg, "#Leg", "Left", "Right")
        .Pair(R::kLeftFoot, "#Foot", "Left", "Right").Pair(R::kLeftToes, "#ToeBase", "Left", "Right");
    const char* fingers[] = {"Thumb", "Index", "Middle", "Ring", "Pinky"};
    for (int f = 0; f < 5; ++f) {
      for (int k = 0; k < 3; ++k) {
        b.Pair(RoleAt(kFirstFingerRole + f * 3 + k), std::string("#Hand") + fingers[f] + std::to_string(k + 1),
               "Left", "Right");
      }
    }
    out.push_back(std::move(b.preset));
  }
  {  // MakeHuman default skeleton (default.mhskel, 163 bones; also its BVH export tpose.bvh).
    Builder b = begin("makehuman_default");
    b.Center(R::kHips, "root").Center(R::kSpine, "spine04").Center(R::kChest, "spine02")
        .Center(R::kUpperChest, "spine01").Center(R::kNeck, "neck01").Center(R::kHead, "head");
    b.Pair(R::kLeftShoulder, "clavicle.#", "L", "R").Pair(R::kLeftUpperArm, "upperarm01.#", "L", "R")
        .Pair(R::kLeftLowerArm, "lowerarm01.#", "L", "R").Pair(R::kLeftHand, "wrist.#", "L", "R")
        .Pair(R::kLeftUpperLeg, "upperleg01.#", "L", "R").Pair(R::kLeftLowerLeg, "lowerleg01.#", "L", "R")
        .Pair(R::kLeftFoot, "foot.#", "L", "R").Pair(R::kLeftToes, "toe3-1.#", "L", "R");
    for (int f = 0; f < 5; ++f) {
      for (int k = 0; k < 3; ++k) {
        b.Pair(RoleAt(kFirstFingerRole + f * 3 + k),
               "finger" + std::to_string(f + 1) + "-" + std::to_string(k + 1) + ".#", "L", "R");
      }
    }
    out.push_back(std::move(b.preset));
  }
  {  // MakeHuman 75-joint BVH rig (walk1.bvh: Root, Spine1..3, UpArm_L, ...).
    Builder b = begin("makehuman_bvh75");
    b.Center(R::kHips, "Root").Center(R::kSpine, "Spine1").Center(R::kChest, "Spine2")
        .Center(R::kUpperChest, "Spine3").Center(R::kNeck, "Neck").Center(R::kHead, "Head");
    b.Pair(R::kLeftShoulder, "Clavicle_#", "L", "R").Pair(R::kLeftUpperArm, "UpArm_#", "L", "R")
        .Pair(R::kLeftLowerArm, "LoArm_#", "L", "R").Pair(R::kLeftHand, "Hand_#", "L", "R")
        .Pair(R::kLeftUpperLeg, "UpLeg_#", "L", "R").Pair(R::kLeftLowerLeg, "LoLeg_#", "L", "R")
        .Pair(R::kLeftFoot, "Foot_#", "L", "R").Pair(R::kLeftToes, "Toe_#", "L", "R");
    const char* fingers[] = {"Thumb", "Index", "Middle", "Ring", "Pinky"};
    for (int f = 0; f < 5; ++f) {
      for (int k = 0; k < 3; ++k) {
        b.Pair(RoleAt(kFirstFingerRole + f * 3 + k), std::string(fingers[f]) + std::to_string(k + 1) + "_#", "L",
               "R");
      }
    }
    out.push_back(std::move(b.preset));
  }
  {  // Bandai-Namco Research Motiondataset (joint_Root above Hips).
    Builder b = begin("bandai_namco");
    b.Center(R::kHips, "Hips").Center(R::kSpine, "Spine").Center(R::kChest, "Chest")
        .Center(R::kNeck, "Neck").Center(R::kHead, "Head");
    b.Pair(R::kLeftShoulder, "Shoulder_#", "L", "R").Pair(R::kLeftUpperArm, "UpperArm_#", "L", "R")
        .Pair(R::kLeftLowerArm, "LowerArm_#", "L", "R").Pair(R::kLeftHand, "Hand_#", "L", "R")
        .Pair(R::kLeftUpperLeg, "UpperLeg_#", "L", "R").Pair(R::kLeftLowerLeg, "LowerLeg_#", "L", "R")
        .Pair(R::kLeftFoot, "Foot_#", "L", "R").Pair(R::kLeftToes, "Toes_#", "L", "R");
    out.push_back(std::move(b.preset));
  }
  {  // Khronos glTF sample CesiumMan (node names as in CesiumMan.glb).
    Builder b = begin("gltf_cesium_man");
    b.Center(R::kHips, "Skeleton_torso_joint_1").Center(R::kSpine, "Skeleton_torso_joint_2")
        .Center(R::kChest, "torso_joint_3").Center(R::kNeck, "Skeleton_neck_joint_1")
        .Center(R::kHead, "Skeleton_neck_joint_2");
    b.Center(R::kLeftUpperArm, "Skeleton_arm_joint_L__4_").Center(R::kLeftLowerArm, "Skeleton_arm_joint_L__3_")
        .Center(R::kLeftHand, "Skeleton_arm_joint_L__2_").Center(R::kRightUpperArm, "Skeleton_arm_joint_R")
        .Center(R::kRightLowerArm, "Skeleton_arm_joint_R__2_").Center(R::kRightHand, "Skeleton_arm_joint_R__3_");
    b.Pair(R::kLeftUpperLeg, "leg_joint_#_1", "L", "R").Pair(R::kLeftLowerLeg, "leg_joint_#_2", "L", "R")
        .Pair(R::kLeftFoot, "leg_joint_#_3", "L", "R").Pair(R::kLeftToes, "leg_joint_#_5", "L", "R");
    out.push_back(std::move(b.preset));
  }
  {  // Khronos glTF sample RiggedFigure.
    Builder b = begin("gltf_rigged_figure");
    b.Center(R::kHips, "torso_joint_1").Center(R::kSpine, "torso_joint_2").Center(R::kChest, "torso_joint_3")
        .Center(R::kNeck, "neck_joint_1").Center(R::kHead, "neck_joint_2");
    b.Pair(R::kLeftUpperArm, "arm_joint_#_1", "L", "R").Pair(R::kLeftLowerArm, "arm_joint_#_2", "L", "R")
        .Pair(R::kLeftHand, "arm_joint_#_3", "L", "R");
    b.Pair(R::kLeftUpperLeg, "leg_joint_#_1", "L", "R").Pair(R::kLeftLowerLeg, "leg_joint_#_2", "L", "R")
        .Pair(R::kLeftFoot, "leg_joint_#_3", "L", "R").Pair(R::kLeftToes, "leg_joint_#_5", "L", "R");
    out.push_back(std::move(b.preset));
  }
  return out;
}

}  // namespace

const std::vector<Preset>& Presets() {
  static const std::vector<Preset> presets = MakePresets();
  return presets;
}

}  // namespace mocap::retarget::internal
