// SPDX-License-Identifier: MIT
// Skinning kernels as ozz-style jobs over spans: they own nothing, Validate() and Run() are
// const, Run() writes nothing and returns false when Validate() fails.
//
// Common layout (all flat float streams, AoS xyz):
//   in_positions/out_positions: #V * 3 floats (bind space in, world out)
//   in_normals/out_normals:     optional (both empty, or both #V * 3); output unit length
//                               (zero input stays zero)
//   joint_indices/joint_weights: #V * k, k = influences_per_vertex in 1..8, each vertex's
//                               weights >= 0 summing to 1 (see skin_weights.h ToFixed)
//   thread_count: 1 = the calling thread only; n > 1 = up to n worker threads; 0 = all cores.
// Vertices are split into ranges of at least `grain` vertices per task.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include <Eigen/Core>

#include "mocap/skin/dual_quat.h"

namespace mocap::skin {

inline constexpr int kMaxInfluences = 8;

// kAuto runs LBS and single-phase DQS with SIMD kernels, the CPU's best of AVX-512 (16
// vertices per step), AVX2 + FMA (8) and SSE4 (4) (see simd_targets.h). Their results equal
// the scalar kernels' within float rounding (fused multiply-adds, another order of additions,
// normals normalized with a refined reciprocal square root: relative error ~2^-22). Everything
// else runs the scalar kernels. kScalar forces the scalar kernels (reference, tests,
// benchmarks).
enum class SkinningBackend { kAuto, kScalar };

// What kAuto runs on this machine: "avx3", "avx2", "sse4" or "scalar".
std::string_view ActiveSkinningKernels();

// The vertex streams and threading every job has (layout above).
struct SkinningStreams {
  std::span<const float> in_positions;
  std::span<float> out_positions;
  std::span<const float> in_normals;
  std::span<float> out_normals;
  int thread_count = 1;
  size_t grain = 4096;
  SkinningBackend backend = SkinningBackend::kAuto;
};

// The k influences per vertex of the blending jobs (layout above).
struct SkinningInfluences {
  int influences_per_vertex = 4;
  std::span<const uint16_t> joint_indices;
  std::span<const float> joint_weights;
};

// One joint per vertex: v' = T_j v, n' = normalize(cof(T_j) n).
struct RigidSkinningJob : SkinningStreams {
  std::span<const Eigen::Matrix4f> skinning_matrices;  // per joint, world_from_bind
  std::span<const uint16_t> joint_indices;             // #V

  bool Validate() const;
  bool Run() const;
};

// Linear blend skinning: M = sum_i w_i T_{j_i}; v' = M v; n' = normalize(cof(M) n) (cofactor
// = det * inverse transpose, exact for non-uniform scale).
struct LinearSkinningJob : SkinningStreams, SkinningInfluences {
  std::span<const Eigen::Matrix4f> skinning_matrices;  // per joint, world_from_bind

  bool Validate() const;
  bool Run() const;
};

// Dual quaternion skinning (Kavan et al. 2008, DLB). Each vertex's pivot is its largest-weight
// influence; other dual quaternions are flipped into the pivot's hemisphere, blended,
// normalized by the real part's norm. With scale_shear non-empty, two-phase: the S_j are
// first blended linearly (v1 = (sum w S) v, n1 = cof(sum w S) n), then DLB moves v1, n1.
struct DualQuatSkinningJob : SkinningStreams, SkinningInfluences {
  std::span<const DualQuatf> dual_quats;               // per joint, unit
  std::span<const Eigen::Matrix4f> scale_shear;        // empty, or per joint (upper 3x3)

  bool Validate() const;
  bool Run() const;
};

// Per-vertex blend of LBS and DQS results: v' = (1 - a) v_lbs + a v_dqs, normals blended then
// normalized. a = dqs_amount[v] (#V values in [0, 1]) or, when dqs_amount is empty,
// uniform_dqs_amount.
struct BlendSkinningJob : SkinningStreams, SkinningInfluences {
  std::span<const Eigen::Matrix4f> skinning_matrices;
  std::span<const DualQuatf> dual_quats;
  std::span<const Eigen::Matrix4f> scale_shear;        // as DualQuatSkinningJob
  std::span<const float> dqs_amount;
  float uniform_dqs_amount = 0.5f;

  bool Validate() const;
  bool Run() const;
};

}  // namespace mocap::skin
