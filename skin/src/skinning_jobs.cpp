// SPDX-License-Identifier: MIT
// Skinning jobs: validation, threading, and the scalar kernels (the reference, and the path for
// what the SIMD kernels in skinning_simd.cpp hand back). The scalar inner loops work on
// Eigen::Vector4f columns: blending a matrix is 4 multiply-adds per influence, a dual
// quaternion 2. Each kernel is a template over the influence count, so the loop over
// influences is fully unrolled; the LBS ones also over the scalar type: float for the jobs,
// double for Skinner's double_precision path (skinning_double.h).
#include "mocap/skin/skinning_jobs.h"

#include <algorithm>
#include <cmath>

#include "parallel.h"
#include "skinning_scalar.h"
#include "skinning_simd.h"

namespace mocap::skin {
namespace {

using namespace internal;  // the scalar kernel pieces (skinning_scalar.h)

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
    // Branchless antipodality: the sign of <q_i, q_pivot> (random signs would defeat branch
    // prediction). A dot of exactly -0 keeps w's sign, like >= 0.
    const float dot = d.real[0] * q_pivot[0] + d.real[1] * q_pivot[1] + d.real[2] * q_pivot[2] + d.real[3] * q_pivot[3];
    const float signed_w = std::copysign(w, dot);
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
// Written in scalar floats: 3-vector cross products map poorly onto 4-wide shuffles.
inline void Cross(const float* a, const float* b, float* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}
inline void DqRotateInto(const float* q, const float* v, float* out) {
  float t[3], u[3];
  Cross(q, v, t);
  for (int c = 0; c < 3; ++c) t[c] += q[3] * v[c];
  Cross(q, t, u);
  for (int c = 0; c < 3; ++c) out[c] = v[c] + 2.f * u[c];
}
inline V4 DqPoint(const BlendedDq& b, const V4& v) {
  const float* q = b.real.data();
  const float* e = b.dual.data();
  float r[3], w[3];
  DqRotateInto(q, v.data(), r);
  Cross(q, e, w);
  return V4(r[0] + 2.f * (q[3] * e[0] - e[3] * q[0] + w[0]), r[1] + 2.f * (q[3] * e[1] - e[3] * q[1] + w[1]),
            r[2] + 2.f * (q[3] * e[2] - e[3] * q[2] + w[2]), 0.f);
}
inline V4 DqRotate(const BlendedDq& b, const V4& n) {
  float r[3];
  DqRotateInto(b.real.data(), n.data(), r);
  return V4(r[0], r[1], r[2], 0.f);
}

template <int K, bool kTwoPhase>
inline void DqsVertex(const BlendedDq& b, const float* p, const float* n, float* out_p, float* out_n) {
  V4 v = Load3(p);
  if constexpr (kTwoPhase) v = b.s0 * p[0] + b.s1 * p[1] + b.s2 * p[2];
  Store3(out_p, DqPoint(b, v));
  if (n) {
    V4 nn = Load3(n);
    if constexpr (kTwoPhase) nn = CofactorTimes(b.s0, b.s1, b.s2, n);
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
      Store3(job.out_normals.data() + 3 * v, NormalizedOrZero(V4(ln * (1.f - a) + Load3(dq_n) * a)));
    }
  }
}

// Dispatches a template kernel on k = 1..8.
template <template <int> class Kernel, class Job>
void DispatchK(const Job& job, size_t vertices) {
  // Ranges are cut at multiples of kSimdBlock vertices (the widest SIMD step): each vertex then
  // takes the same path, SIMD or scalar, for every thread count and grain, so results never
  // depend on them.
  constexpr size_t kBlock = internal::kSimdBlock;
  const auto run = [&](auto fn) {
    const size_t blocks = (vertices + kBlock - 1) / kBlock;
    internal::ParallelRanges(blocks, job.thread_count, std::max<size_t>(job.grain / kBlock, 1), [&](size_t b, size_t e) {
      fn(job, kBlock * b, std::min(vertices, kBlock * e));
    });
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

bool UseSimd(SkinningBackend backend) {
  return backend == SkinningBackend::kAuto && internal::SimdKernelsAvailable();
}

template <int K>
struct LbsKernel {
  static void Fn(const LinearSkinningJob& j, size_t b, size_t e) {
    if (UseSimd(j.backend)) b = internal::LbsSimd(j, b, e);  // b is a multiple of kSimdBlock (see DispatchK)
    LbsRange<K>(j, b, e);
  }
};
template <int K>
void DqsScalarVertex(const DualQuatSkinningJob& j, size_t v) {
  DqsRange<K, false>(j, v, v + 1);
}
template <int K>
struct DqsKernel {
  static void Fn(const DualQuatSkinningJob& j, size_t b, size_t e) {
    if (j.scale_shear.empty()) {
      if (UseSimd(j.backend)) b = internal::DqsSimd(j, b, e, &DqsScalarVertex<K>);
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

// Runs `job` on a cache-line aligned copy of its palette (the span `palette`) when the SIMD
// kernels will run and the palette is not aligned: a 64-byte matrix straddling two cache lines
// costs the SIMD blend a third of its speed, and a copy of the palette (joints x 64 B) per Run
// is cheap next to the vertex streams.
template <template <int> class Kernel, class Job, class T>
void RunWithAlignedPalette(const Job& job, std::span<const T> Job::*palette, bool simd) {
  if (simd && !internal::IsCacheLineAligned((job.*palette).data())) {
    thread_local internal::AlignedVector<T> aligned;
    aligned.assign((job.*palette).begin(), (job.*palette).end());
    Job copy = job;
    copy.*palette = aligned;
    DispatchK<Kernel>(copy, VertexCount(job.in_positions));
    return;
  }
  DispatchK<Kernel>(job, VertexCount(job.in_positions));
}

}  // namespace

std::string_view ActiveSkinningKernels() { return internal::SimdKernelName(); }

// ---- rigid --------------------------------------------------------------------------------
bool RigidSkinningJob::Validate() const {
  const size_t n = VertexCount(in_positions);
  if (!StreamsOk(n, in_positions, out_positions, in_normals, out_normals)) return false;
  if (joint_indices.size() != n) return false;
  return joint_indices.empty() || internal::MaxIndex(joint_indices) < skinning_matrices.size();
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
  RunWithAlignedPalette<LbsKernel>(*this, &LinearSkinningJob::skinning_matrices, UseSimd(backend));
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
  RunWithAlignedPalette<DqsKernel>(*this, &DualQuatSkinningJob::dual_quats, UseSimd(backend) && scale_shear.empty());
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
