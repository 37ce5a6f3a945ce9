// SPDX-License-Identifier: MIT
// Per-frame joint data for the skinning kernels, computed once per frame (never per vertex):
//   T_j = world_from_joint_j * joint_from_bind_j * bind_from_mesh        (skinning matrix)
// and, for DQS, the polar decomposition T_j = [R_j S_j | t_j] into a rigid part (a unit dual
// quaternion) and a symmetric scale/shear part S_j (two-phase skinning, Kavan 2008).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "mocap/skeleton/conventions.h"
#include "mocap/skin/dual_quat.h"
#include "mocap/skin/skinned_mesh.h"

namespace mocap::skin {

struct SkinningPalette {
  // One per skin joint, column-major; only the top 3 rows are used (affine).
  std::vector<Eigen::Matrix4f> matrices;
  // Rigid part of each matrix as a unit dual quaternion.
  std::vector<DualQuatf> dual_quats;
  // Scale/shear part S_j (upper 3x3, last row/column identity). Empty when every S_j equals
  // the identity within `rigid_tolerance` (then DQS is single-phase).
  std::vector<Eigen::Matrix4f> scale_shear;
};

struct PaletteOptions {
  bool dual_quats = true;          // fill dual_quats (and scale_shear when needed)
  double rigid_tolerance = 1e-6;   // max |S_j - I| entry still treated as rigid
};

// model_from_joint: one per SKELETON joint (indexed by binding.joints). Returns false when a
// binding joint index is out of range or the sizes disagree (palette left empty).
bool BuildSkinningPalette(const SkinBinding& binding, const Eigen::Matrix4d& bind_from_mesh,
                          std::span<const Mat4> model_from_joint, const PaletteOptions& options,
                          SkinningPalette& palette);

// Polar decomposition of a 3x3 linear part: a = rotation * stretch, rotation proper
// (det +1), stretch symmetric. Handles reflections by folding the sign into stretch.
void PolarDecompose(const Mat3& a, Mat3& rotation, Mat3& stretch);

}  // namespace mocap::skin
