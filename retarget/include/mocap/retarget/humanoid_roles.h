// SPDX-License-Identifier: MIT
// Humanoid roles: the anatomical slots a retargeter fills on both skeletons.
//
// Core roles (hips ... toes) describe the body; finger roles are optional. Every role has a
// stable snake_case name (used by user map files and reports) and a side (left, right, centre).
// Roles form chains; `RoleNextCandidates` lists, in order of preference, the roles whose joint
// ends the bone that starts at a role's joint (hips -> spine, upper arm -> lower arm, ...).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace mocap::retarget {

enum class Role : uint8_t {
  kHips, kSpine, kChest, kUpperChest, kNeck, kHead,
  kLeftShoulder, kLeftUpperArm, kLeftLowerArm, kLeftHand,
  kRightShoulder, kRightUpperArm, kRightLowerArm, kRightHand,
  kLeftUpperLeg, kLeftLowerLeg, kLeftFoot, kLeftToes,
  kRightUpperLeg, kRightLowerLeg, kRightFoot, kRightToes,
  // Fingers (optional): proximal (1), intermediate (2), distal (3) phalanx joints.
  kLeftThumb1, kLeftThumb2, kLeftThumb3, kLeftIndex1, kLeftIndex2, kLeftIndex3,
  kLeftMiddle1, kLeftMiddle2, kLeftMiddle3, kLeftRing1, kLeftRing2, kLeftRing3,
  kLeftLittle1, kLeftLittle2, kLeftLittle3,
  kRightThumb1, kRightThumb2, kRightThumb3, kRightIndex1, kRightIndex2, kRightIndex3,
  kRightMiddle1, kRightMiddle2, kRightMiddle3, kRightRing1, kRightRing2, kRightRing3,
  kRightLittle1, kRightLittle2, kRightLittle3,
  kCount
};

inline constexpr int kRoleCount = static_cast<int>(Role::kCount);
inline constexpr int kFirstFingerRole = static_cast<int>(Role::kLeftThumb1);

enum class Side : uint8_t { kCenter, kLeft, kRight };

// "hips", "left_upper_arm", "right_index2", ...
std::string_view RoleName(Role role);
std::optional<Role> RoleFromName(std::string_view name);
Side RoleSide(Role role);
bool IsFingerRole(Role role);
// The same role on the other side (centre roles map to themselves).
Role MirrorRole(Role role);
// Roles that may end the bone starting at `role`, best first; empty for leaf roles (head,
// toes, distal phalanges; hands without mapped fingers).
std::span<const Role> RoleNextCandidates(Role role);

inline Role RoleAt(int index) { return static_cast<Role>(index); }

}  // namespace mocap::retarget
