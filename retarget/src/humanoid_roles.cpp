// SPDX-License-Identifier: MIT
#include "mocap/retarget/humanoid_roles.h"

#include <array>

namespace mocap::retarget {
namespace {

constexpr std::array<std::string_view, kRoleCount> kNames = {
    "hips", "spine", "chest", "upper_chest", "neck", "head",
    "left_shoulder", "left_upper_arm", "left_lower_arm", "left_hand",
    "right_shoulder", "right_upper_arm", "right_lower_arm", "right_hand",
    "left_upper_leg", "left_lower_leg", "left_foot", "left_toes",
    "right_upper_leg", "right_lower_leg", "right_foot", "right_toes",
    "left_thumb1", "left_thumb2", "left_thumb3", "left_index1", "left_index2", "left_index3",
    "left_middle1", "left_middle2", "left_middle3", "left_ring1", "left_ring2", "left_ring3",
    "left_little1", "left_little2", "left_little3",
    "right_thumb1", "right_thumb2", "right_thumb3", "right_index1", "right_index2", "right_index3",
    "right_middle1", "right_middle2", "right_middle3", "right_ring1", "right_ring2", "right_ring3",
    "right_little1", "right_little2", "right_little3",
};

using R = Role;
constexpr R kTorsoNext[] = {R::kSpine, R::kChest, R::kUpperChest, R::kNeck, R::kHead};

}  // namespace

std::string_view RoleName(Role role) {
  const int i = static_cast<int>(role);
  return i >= 0 && i < kRoleCount ? kNames[static_cast<size_t>(i)] : std::string_view("invalid");
}

std::optional<Role> RoleFromName(std::string_view name) {
  for (int i = 0; i < kRoleCount; ++i) {
    if (kNames[static_cast<size_t>(i)] == name) return RoleAt(i);
  }
  return std::nullopt;
}

Side RoleSide(Role role) {
  const std::string_view n = RoleName(role);
  if (n.starts_with("left_")) return Side::kLeft;
  if (n.starts_with("right_")) return Side::kRight;
  return Side::kCenter;
}

bool IsFingerRole(Role role) { return static_cast<int>(role) >= kFirstFingerRole && role != Role::kCount; }

Role MirrorRole(Role role) {
  const int i = static_cast<int>(role);
  if (i >= static_cast<int>(R::kLeftShoulder) && i <= static_cast<int>(R::kLeftHand)) return RoleAt(i + 4);
  if (i >= static_cast<int>(R::kRightShoulder) && i <= static_cast<int>(R::kRightHand)) return RoleAt(i - 4);
  if (i >= static_cast<int>(R::kLeftUpperLeg) && i <= static_cast<int>(R::kLeftToes)) return RoleAt(i + 4);
  if (i >= static_cast<int>(R::kRightUpperLeg) && i <= static_cast<int>(R::kRightToes)) return RoleAt(i - 4);
  if (i >= kFirstFingerRole && i < kFirstFingerRole + 15) return RoleAt(i + 15);
  if (i >= kFirstFingerRole + 15 && i < kRoleCount) return RoleAt(i - 15);
  return role;
}

std::span<const Role> RoleNextCandidates(Role role) {
  // Per side (left, right): the arm and leg chains, and the fingers that may end a hand bone.
  static constexpr R kArm[2][3] = {{R::kLeftUpperArm, R::kLeftLowerArm, R::kLeftHand},
                                   {R::kRightUpperArm, R::kRightLowerArm, R::kRightHand}};
  static constexpr R kLeg[2][3] = {{R::kLeftLowerLeg, R::kLeftFoot, R::kLeftToes},
                                   {R::kRightLowerLeg, R::kRightFoot, R::kRightToes}};
  static constexpr R kHandNext[2][3] = {{R::kLeftMiddle1, R::kLeftIndex1, R::kLeftRing1},
                                        {R::kRightMiddle1, R::kRightIndex1, R::kRightRing1}};
  static std::array<Role, kRoleCount> finger_next = [] {
    std::array<Role, kRoleCount> next{};
    next.fill(R::kCount);
    for (int i = kFirstFingerRole; i < kRoleCount; ++i) {
      if ((i - kFirstFingerRole) % 3 != 2) next[static_cast<size_t>(i)] = RoleAt(i + 1);
    }
    return next;
  }();
  const size_t side = RoleSide(role) == Side::kRight ? 1 : 0;
  switch (side ? MirrorRole(role) : role) {  // the left role of a limb
    case R::kHips: return {kTorsoNext, 5};
    case R::kSpine: return {kTorsoNext + 1, 4};
    case R::kChest: return {kTorsoNext + 2, 3};
    case R::kUpperChest: return {kTorsoNext + 3, 2};
    case R::kNeck: return {kTorsoNext + 4, 1};
    case R::kLeftShoulder: return {kArm[side], 1};
    case R::kLeftUpperArm: return {kArm[side] + 1, 1};
    case R::kLeftLowerArm: return {kArm[side] + 2, 1};
    case R::kLeftHand: return {kHandNext[side], 3};
    case R::kLeftUpperLeg: return {kLeg[side], 1};
    case R::kLeftLowerLeg: return {kLeg[side] + 1, 1};
    case R::kLeftFoot: return {kLeg[side] + 2, 1};
    default: break;
  }
  const int i = static_cast<int>(role);
  if (i >= kFirstFingerRole && i < kRoleCount && finger_next[static_cast<size_t>(i)] != R::kCount) {
    return {&finger_next[static_cast<size_t>(i)], 1};
  }
  return {};
}

}  // namespace mocap::retarget
