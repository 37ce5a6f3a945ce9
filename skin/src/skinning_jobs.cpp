// SPDX-License-Identifier: MIT
// Skinning kernels. The inner loops work on Eigen::Vector4f columns (one SIMD register each):
// blending a matrix is 4 multiply-adds per influence, a dual quaternion 2. Each kernel is a
// template over the influence count so the loop over influences is fully unrolled.
#include "mocap/skin/skinning_jobs.h"

#include <cmath>

#include "parallel.h"

namespace mocap::skin {
namespace {

using V4 = Eigen::Vector4f;
using CMap = Eigen::Map<const V4, Eigen::Aligned16>;

inline CMap Col(const Eigen::Matrix4f& m, int c) { return CMap(m.data() + 4 * c); }

inline V4 Load3(const float* p) { return V4(p[0], p[1], p[2], 0.f); }
inline void Store3(float* p, const V4& v) {
  p[0] = v[0];
  p[1] = v[1];
  p[2] = v[2];
}
inline V4 NormalizedOrZero(const V4& n) {
  const float len2 = n.squaredNorm();
  return len2 > 0.f ? V4(n * (1.f / std::sqrt(len2))) : V4::Zero();
}

// Sizes shared by all jobs.
bool StreamsOk(size_t vertices, std::span<const float> in_p, std::span<float> out_p, std::span<const float> in_n,
               std::span<float> out_n) {
  if (in_p.size() != vertices * 3 || out_p.size() != in_p.size()) return false;
  if (in_n.empty() != out_n.empty()) return false;
  if (!in_n.empty() && (in_n.size() != in_p.size() || out_n.size() != in_p.size())) return false;
  return true;
}

bool InfluencesOk(int k, std::span<const uint16_t> joints, std::span<const float> weights, size_t vertices,
                  size_t joint_count) {
  if (k < 1 || k > kMaxInfluences) return false;
  if (joints.size() != vertices * static_cast<size_t>(k) || weights.size() != joints.size()) return false;
  for (uint16_t j : joints) {
    if (j >= joint_count) return false;
  }
  return true;
}

size_t VertexCount(std::span<const float> in_p) { return in_p.size() / 3; }

// ---- LBS ----------------------------------------------------------------------------------
struct Blended {
  V4 c0, c1, c2, c3;
};

template <int K>
inline Blended BlendMatrices(const Eigen::Matrix4f* mats, const uint16_t* ji, const float* jw) {
  const Eigen::Matrix4f& m0 = mats[ji[0]];
  const float w0 = jw[0];
  Blended b{Col(m0, 0) * w0, Col(m0, 1) * w0, Col(m0, 2) * w0, Col(m0, 3) * w0};
  for (int i = 1; i < K; ++i) {
    const Eigen::Matrix4f& m = mats[ji[i]];
    const float w = jw[i];
    b.c0 += Col(m, 0) * w;
    b.c1 += Col(m, 1) * w;
    b.c2 += Col(m, 2) * w;
    b.c3 += Col(m, 3) * w;
  }
  return b;
}

inline V4 TransformPoint(const Blended& b, const float* p) { return b.c0 * p[0] + b.c1 * p[1] + b.c2 * p[2] + b.c3; }
inline V4 TransformNormal(const Blended& b, const float* n) {
  // Cofactor matrix columns: c1 x c2, c2 x c0, c0 x c1 (= det * inverse transpose).
  return NormalizedOrZero(b.c1.cross3(b.c2) * n[0] + b.c2.cross3(b.c0) * n[1] + b.c0.cross3(b.c1) * n[2]);
}

template <int K>
void LbsRange(const LinearSkinningJob& job, size_t begin, size_t end) {
  const Eigen::Matrix4f* mats = job.skinning_matrices.data();
  const uint16_t* ji = job.joint_indices.data();
  const float* jw = job.joint_weights.data();
  const float* ip = job.in_positions.data();
  float* op = job.out_positions.data();
  const bool normals = !job.in_normals.empty();
  const float* in_n = job.in_normals.data();
  float* on = job.out_normals.data();
  for (size_t v = begin; v < end; ++v) {
    const Blended b = BlendMatrices<K>(mats, ji + v * K, jw + v * K);
    Store3(op + 3 * v, TransformPoint(b, ip + 3 * v));
    if (normals) Store3(on + 3 * v, TransformNormal(b, in_n + 3 * v));
  }
}

// ---- DQS ----------------------------------------------------------------------------------
struct BlendedDq {
  V4 real, dual;
  V4 s0, s1, s2;  // blended scale/shear columns (two-phase only)
};

template <int K, bool kTwoPhase>
inline BlendedDq BlendDualQuats(const DualQuatf* dqs, const Eigen::Matrix4f* scales, const uint16_t* ji,
                                const float* jw) {
  int pivot = 0;
  for (int i = 1; i < K; ++i) {
    if (jw[i] > jw[pivot]) pivot = i;
  }
  const V4 q_pivot = dqs[ji[pivot]].real;
  BlendedDq b{V4::Zero(), V4::Zero(), V4::Zero(), V4::Zero(), V4::Zero()};
  for (int i = 0; i < K; ++i) {
    const DualQuatf& d = dqs[ji[i]];
    const float w = jw[i];
    const float signed_w = d.real.dot(q_pivot) < 0.f ? -w : w;
    b.real += d.real * signed_w;
    b.dual += d.dual * signed_w;
    if constexpr (kTwoPhase) {
      const Eigen::Matrix4f& s = scales[ji[i]];
      b.s0 += Col(s, 0) * w;
      b.s1 += Col(s, 1) * w;
      b.s2 += Col(s, 2) * w;
    }
  }
  const float len2 = b.real.squaredNorm();
  if (len2 > 1e-20f) {
    const float inv = 1.f / std::sqrt(len2);
    b.real *= inv;
    b.dual *= inv;
  } else {  // exactly antipodal equal weights: no defined blend; use the pivot alone
    b.real = dqs[ji[pivot]].real;
    b.dual = dqs[ji[pivot]].dual;
  }
  return b;
}

// v' = v + 2 d0 x (d0 x v + a0 v) + 2 (a0 de - ae d0 + d0 x de); real = (d0, a0), dual = (de, ae).
inline V4 DqPoint(const BlendedDq& b, const V4& v) {
  const V4 d0(b.real[0], b.real[1], b.real[2], 0.f);
  const float a0 = b.real[3];
  const V4 de(b.dual[0], b.dual[1], b.dual[2], 0.f);
  const float ae = b.dual[3];
  const V4 rot = v + 2.f * d0.cross3(d0.cross3(v) + a0 * v);
  return rot + 2.f * (a0 * de - ae * d0 + d0.cross3(de));
}
inline V4 DqRotate(const BlendedDq& b, const V4& n) {
  const V4 d0(b.real[0], b.real[1], b.real[2], 0.f);
  return n + 2.f * d0.cross3(d0.cross3(n) + b.real[3] * n);
}

template <int K, bool kTwoPhase>
inline void DqsVertex(const BlendedDq& b, const float* p, const float* n, float* out_p, float* out_n) {
  V4 v = Load3(p);
  if constexpr (kTwoPhase) v = b.s0 * p[0] + b.s1 * p[1] + b.s2 * p[2];
  Store3(out_p, DqPoint(b, v));
  if (n) {
    V4 nn = Load3(n);
    if constexpr (kTwoPhase) nn = b.s1.cross3(b.s2) * n[0] + b.s2.cross3(b.s0) * n[1] + b.s0.cross3(b.s1) * n[2];
    Store3(out_n, NormalizedOrZero(DqRotate(b, nn)));
  }
}

template <int K, bool kTwoPhase>
void DqsRange(const DualQuatSkinningJob& job, size_t begin, size_t end) {
  const DualQuatf* dqs = job.dual_quats.data();
  const Eigen::Matrix4f* scales = job.scale_shear.data();
  const uint16_t* ji = job.joint_indices.data();
  const float* jw = job.joint_weights.data();
  const float* ip = job.in_positions.data();
  float* op = job.out_positions.data();
  const bool normals = !job.in_normals.empty();
  for (size_t v = begin; v < end; ++v) {
    const BlendedDq b = BlendDualQuats<K, kTwoPhase>(dqs, scales, ji + v * K, jw + v * K);
    DqsVertex<K, kTwoPhase>(b, ip + 3 * v, normals ? job.in_normals.data() + 3 * v : nullptr, op + 3 * v,
                            normals ? job.out_normals.data() + 3 * v : nullptr);
  }
}

// ---- blend --------------------------------------------------------------------------------
template <int K, bool kTwoPhase>
void BlendRange(const BlendSkinningJob& job, size_t begin, size_t end) {
  const Eigen::Matrix4f* mats = job.skinning_matrices.data();
  const DualQuatf* dqs = job.dual_quats.data();
  const Eigen::Matrix4f* scales = job.scale_shear.data();
  const uint16_t* ji = job.joint_indices.data();
  const float* jw = job.joint_weights.data();
  const float* ip = job.in_positions.data();
  float* op = job.out_positions.data();
  const bool normals = !job.in_normals.empty();
  const bool per_vertex = !job.dqs_amount.empty();
  for (size_t v = begin; v < end; ++v) {
    const float a = per_vertex ? job.dqs_amount[v] : job.uniform_dqs_amount;
    const Blended m = BlendMatrices<K>(mats, ji + v * K, jw + v * K);
    const BlendedDq d = BlendDualQuats<K, kTwoPhase>(dqs, scales, ji + v * K, jw + v * K);
    float dq_p[3], dq_n[3];
    const float* n = normals ? job.in_normals.data() + 3 * v : nullptr;
    DqsVertex<K, kTwoPhase>(d, ip + 3 * v, n, dq_p, normals ? dq_n : nullptr);
    const V4 lp = TransformPoint(m, ip + 3 * v);
    Store3(op + 3 * v, lp * (1.f - a) + Load3(dq_p) * a);
    if (normals) {
      const V4 ln = TransformNormal(m, n);
      Store3(job.out_normals.data() + 3 * v, NormalizedOrZero(ln * (1.f - a) + Load3(dq_n) * a));
    }
  }
}

// Dispatches a template kernel on k = 1..8.
template <template <int> class Kernel, class Job>
void DispatchK(const Job& job, size_t vertices) {
  const auto run = [&](auto fn) {
    internal::ParallelRanges(vertices, job.thread_count, job.grain, [&](size_t b, size_t e) { fn(job, b, e); });
  };
  switch (job.influences_per_vertex) {
    case 1: run(Kernel<1>::Fn); break;
    case 2: run(Kernel<2>::Fn); break;
    case 3: run(Kernel<3>::Fn); break;
    case 4: run(Kernel<4>::Fn); break;
    case 5: run(Kernel<5>::Fn); break;
    case 6: run(Kernel<6>::Fn); break;
    case 7: run(Kernel<7>::Fn); break;
    default: run(Kernel<8>::Fn); break;
  }
}

template <int K>
struct LbsKernel {
  static void Fn(const LinearSkinningJob& j, size_t b, size_t e) { LbsRange<K>(j, b, e); }
};
template <int K>
struct DqsKernel {
  static void Fn(const DualQuatSkinningJob& j, size_t b, size_t e) {
    if (j.scale_shear.empty()) {
      DqsRange<K, false>(j, b, e);
    } else {
      DqsRange<K, true>(j, b, e);
    }
  }
};
template <int K>
struct BlendKernel {
  static void Fn(const BlendSkinningJob& j, size_t b, size_t e) {
    if (j.scale_shear.empty()) {
      BlendRange<K, false>(j, b, e);
    } else {
      BlendRange<K, true>(j, b, e);
    }
  }
};

}  // namespace

// ---- rigid --------------------------------------------------------------------------------
bool RigidSkinningJob::Validate() const {
  const size_t n = VertexCount(in_positions);
  if (!StreamsOk(n, in_positions, out_positions, in_normals, out_normals)) return false;
  if (joint_indices.size() != n) return false;
  for (uint16_t j : joint_indices) {
    if (j >= skinning_matrices.size()) return false;
  }
  return true;
}

bool RigidSkinningJob::Run() const {
  if (!Validate()) return false;
  const size_t n = VertexCount(in_positions);
  internal::ParallelRanges(n, thread_count, grain, [this](size_t begin, size_t end) {
    const bool normals = !in_normals.empty();
    for (size_t v = begin; v < end; ++v) {
      const Eigen::Matrix4f& m = skinning_matrices[joint_indices[v]];
      const Blended b{Col(m, 0), Col(m, 1), Col(m, 2), Col(m, 3)};
      Store3(out_positions.data() + 3 * v, TransformPoint(b, in_positions.data() + 3 * v));
      if (normals) Store3(out_normals.data() + 3 * v, TransformNormal(b, in_normals.data() + 3 * v));
    }
  });
  return true;
}

bool LinearSkinningJob::Validate() const {
  const size_t n = VertexCount(in_positions);
  return StreamsOk(n, in_positions, out_positions, in_normals, out_normals) &&
         InfluencesOk(influences_per_vertex, joint_indices, joint_weights, n, skinning_matrices.size());
}

bool LinearSkinningJob::Run() const {
  if (!Validate()) return false;
  DispatchK<LbsKernel>(*this, VertexCount(in_positions));
  return true;
}

bool DualQuatSkinningJob::Validate() const {
  const size_t n = VertexCount(in_positions);
  if (!scale_shear.empty() && scale_shear.size() != dual_quats.size()) return false;
  return StreamsOk(n, in_positions, out_positions, in_normals, out_normals) &&
         InfluencesOk(influences_per_vertex, joint_indices, joint_weights, n, dual_quats.size());
}

bool DualQuatSkinningJob::Run() const {
  if (!Validate()) return false;
  DispatchK<DqsKernel>(*this, VertexCount(in_positions));
  return true;
}

bool BlendSkinningJob::Validate() const {
  const size_t n = VertexCount(in_positions);
  if (dual_quats.size() != skinning_matrices.size()) return false;
  if (!scale_shear.empty() && scale_shear.size() != dual_quats.size()) return false;
  if (!dqs_amount.empty() && dqs_amount.size() != n) return false;
  return StreamsOk(n, in_positions, out_positions, in_normals, out_normals) &&
         InfluencesOk(influences_per_vertex, joint_indices, joint_weights, n, dual_quats.size());
}

bool BlendSkinningJob::Run() const {
  if (!Validate()) return false;
  DispatchK<BlendKernel>(*this, VertexCount(in_positions));
  return true;
}

}  // namespace mocap::skin
