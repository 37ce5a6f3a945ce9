// SPDX-License-Identifier: MIT
// SIMD skinning kernels (see skinning_simd.h), and the array functions of vector_math.h,
// written once with Google Highway and compiled for AVX-512 (HWY_AVX3: 16 vertices per step),
// AVX2 + FMA (8) and SSE4 (4); the CPU's best runs (chosen here, not by libhwy: see TargetKernels). A vector holds 4-float blocks (1, 2 or 4 of them). Per step:
//  - positions and normals come in as AoS xyz and go to x, y, z vectors (lane l = vertex l)
//    through LoadInterleaved3, and back through StoreInterleaved3;
//  - LBS blends each vertex's 16-float matrix in AoS (1, 2 or 4 vectors, one multiply-add each
//    per influence), transposes the blocks of four vertices at a time (4x4 within each block)
//    and then the blocks themselves across groups of four vertices: 12 column vectors;
//  - DQS loads each influence's dual quaternion (real | dual, 8 floats; AVX-512 joins two
//    vertices' in one vector), transposes four vertices at a time within blocks, signs each
//    against the vertex's pivot and blends; a chunk of 64 vertices is blended (each step's
//    vectors stored whole) before it is transformed (real and dual split by block shuffles).
// The arithmetic after that is the scalar kernels' formulas, one vector per component (DQS
// folds the normalization into one 2 / |q|^2 scale).
#include "skinning_simd.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <vector>

#include "mocap/skin/simd_targets.h"

#if MOCAP_HAVE_HWY

// AVX3_DL adds nothing these kernels use over AVX3 (and would double their build time), SSSE3
// nothing over SSE4.
#ifndef HWY_DISABLED_TARGETS
#define HWY_DISABLED_TARGETS (HWY_AVX3_DL | HWY_SSSE3)
#endif
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "skinning_simd.cpp"
#include <hwy/foreach_target.h>  // re-includes this file once per target
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

HWY_BEFORE_NAMESPACE();
namespace mocap::skin::internal {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

uint16_t MaxIndexTarget(const uint16_t* p, size_t n) {
  const hn::ScalableTag<uint16_t> du;
  const size_t lanes = hn::Lanes(du);
  auto m = hn::Zero(du);
  size_t i = 0;
  for (; i + lanes <= n; i += lanes) m = hn::Max(m, hn::LoadU(du, p + i));
  HWY_ALIGN uint16_t values[hn::MaxLanes(du)];
  hn::Store(m, du, values);
  uint16_t best = *std::max_element(values, values + lanes);
  for (; i < n; ++i) best = std::max(best, p[i]);
  return best;
}

// sin and cos of x[0, n - n % lanes) (lanes: doubles per vector); Highway's polynomials within
// their range, std::sin/std::cos for the lanes beyond it (or not finite), so that each value
// depends only on its input and not on its place in the array.
size_t SinCosTarget(const double* x, size_t n, double* s, double* c) {
  const hn::ScalableTag<double> dd;
  const size_t lanes = hn::Lanes(dd);
  const auto limit = hn::Set(dd, kSinCosRange);
  size_t i = 0;
  for (; i + lanes <= n; i += lanes) {
    const auto v = hn::LoadU(dd, x + i);
    hn::StoreU(hn::Sin(dd, v), dd, s + i);
    hn::StoreU(hn::Cos(dd, v), dd, c + i);
    if (HWY_UNLIKELY(!hn::AllTrue(dd, hn::Abs(v) <= limit))) {
      for (size_t k = i; k < i + lanes; ++k) {
        if (!(std::abs(x[k]) <= kSinCosRange)) {
          s[k] = std::sin(x[k]);
          c[k] = std::cos(x[k]);
        }
      }
    }
  }
  return i;
}

// out[i] = 1 / sqrt(x[i]) for i in [0, n - n % lanes): the vector square root and division are
// correctly rounded, so each value is the scalar expression's, bit for bit.
size_t InverseSqrtTarget(const double* x, size_t n, double* out) {
  const hn::ScalableTag<double> dd;
  const size_t lanes = hn::Lanes(dd);
  const auto one = hn::Set(dd, 1.0);
  size_t i = 0;
  for (; i + lanes <= n; i += lanes) hn::StoreU(hn::Div(one, hn::Sqrt(hn::LoadU(dd, x + i))), dd, out + i);
  return i;
}

#if HWY_TARGET == HWY_EMU128 || HWY_TARGET == HWY_SCALAR
// The baseline target Highway always builds: the scalar kernels in skinning_jobs.cpp serve it.
size_t LbsTarget(const LinearSkinningJob&, size_t begin, size_t) { return begin; }
size_t DqsTarget(const DualQuatSkinningJob&, size_t begin, size_t, RedoVertexFn) { return begin; }
#else

using D = hn::ScalableTag<float>;
using V = hn::Vec<D>;
constexpr size_t kLanes = hn::MaxLanes(D());
constexpr size_t kBlocks = kLanes / 4;  // 4-float blocks per vector
static_assert(kLanes <= kSimdBlock && kSimdBlock % kLanes == 0);

struct V3 {
  V x, y, z;
};

HWY_INLINE V3 Cross(const V3& a, const V3& b) {
  return {hn::MulSub(a.y, b.z, hn::Mul(a.z, b.y)), hn::MulSub(a.z, b.x, hn::Mul(a.x, b.z)),
          hn::MulSub(a.x, b.y, hn::Mul(a.y, b.x))};
}

// n / |n|, or 0 where n = 0 (as NormalizedOrZero in the scalar kernels). Reciprocal square
// root estimate plus one Newton step: relative error about 2^-22, and a short dependency chain
// (a divide and a square root would make the step latency-bound).
HWY_INLINE V3 NormalizedOrZero(const V3& n) {
  const D d;
  const V len2 = hn::MulAdd(n.x, n.x, hn::MulAdd(n.y, n.y, hn::Mul(n.z, n.z)));
  const V r = hn::ApproximateReciprocalSqrt(len2);
  // r' = r (1.5 - 0.5 len2 r^2)
  const V refined = hn::Mul(r, hn::NegMulAdd(hn::Mul(hn::Set(d, 0.5f), len2), hn::Mul(r, r), hn::Set(d, 1.5f)));
  const V inv = hn::IfThenElseZero(len2 > hn::Zero(d), refined);
  return {hn::Mul(n.x, inv), hn::Mul(n.y, inv), hn::Mul(n.z, inv)};
}

// Rows r0..r3 -> their x, y, z, w components, within each 4-float block: block b of x holds
// the first floats of block b of r0, r1, r2, r3.
template <class DT>
struct Transposed4 {
  hn::Vec<DT> x, y, z, w;
};
template <class DT, class VT = hn::Vec<DT>>
HWY_INLINE Transposed4<DT> Transpose4(DT d, VT r0, VT r1, VT r2, VT r3) {
  const hn::RepartitionToWide<DT> dd;  // pairs of floats as one double lane
  const VT t0 = hn::InterleaveLower(d, r0, r1);  // r0x r1x r0y r1y
  const VT t1 = hn::InterleaveUpper(d, r0, r1);  // r0z r1z r0w r1w
  const VT t2 = hn::InterleaveLower(d, r2, r3);
  const VT t3 = hn::InterleaveUpper(d, r2, r3);
  const auto lo = [&](VT a, VT b) { return hn::BitCast(d, hn::InterleaveLower(dd, hn::BitCast(dd, a), hn::BitCast(dd, b))); };
  const auto hi = [&](VT a, VT b) { return hn::BitCast(d, hn::InterleaveUpper(dd, hn::BitCast(dd, a), hn::BitCast(dd, b))); };
  return {lo(t0, t2), hi(t0, t2), lo(t1, t3), hi(t1, t3)};
}

// x[g] for g < kBlocks, block b of x[g] = item b of group g  ->  block g of x[b] = the same.
HWY_INLINE void TransposeBlocks(V* x) {
  const D d;
  if constexpr (kBlocks == 2) {
    const V a = hn::ConcatLowerLower(d, x[1], x[0]);
    x[1] = hn::ConcatUpperUpper(d, x[1], x[0]);
    x[0] = a;
  } else if constexpr (kBlocks == 4) {
    const V a0 = hn::ConcatLowerLower(d, x[2], x[0]);  // x0b0 x0b1 x2b0 x2b1
    const V a1 = hn::ConcatLowerLower(d, x[3], x[1]);  // x1b0 x1b1 x3b0 x3b1
    const V a2 = hn::ConcatUpperUpper(d, x[2], x[0]);  // x0b2 x0b3 x2b2 x2b3
    const V a3 = hn::ConcatUpperUpper(d, x[3], x[1]);
    x[0] = hn::OddEvenBlocks(hn::SwapAdjacentBlocks(a1), a0);  // x0b0 x1b0 x2b0 x3b0
    x[1] = hn::OddEvenBlocks(a1, hn::SwapAdjacentBlocks(a0));  // x0b1 x1b1 x2b1 x3b1
    x[2] = hn::OddEvenBlocks(hn::SwapAdjacentBlocks(a3), a2);
    x[3] = hn::OddEvenBlocks(a3, hn::SwapAdjacentBlocks(a2));
  }
}

// The vertex streams of a job (LinearSkinningJob and DualQuatSkinningJob alike).
struct Streams {
  const uint16_t* joints;
  const float* weights;
  const float* in_positions;
  float* out_positions;
  const float* in_normals;
  float* out_normals;
  bool normals;
};
template <class Job>
Streams StreamsOf(const Job& job) {
  return {job.joint_indices.data(), job.joint_weights.data(), job.in_positions.data(), job.out_positions.data(),
          job.in_normals.data(),   job.out_normals.data(),    !job.in_normals.empty()};
}

// ---- LBS ----------------------------------------------------------------------------------

constexpr size_t kMatrixVectors = 16 / kLanes;  // vector k holds columns kBlocks k .. kBlocks k + kBlocks - 1

// The float offsets 16 j_i of one vertex's K matrices. The loads bound the blend (per
// influence an index, a weight and a matrix), so four indices come in one 64-bit load wherever
// the vertex has four more, and are taken apart in registers.
template <int K>
HWY_INLINE void MatrixOffsets(const uint16_t* ji, size_t* out) {
  int i = 0;
  if constexpr (std::endian::native == std::endian::little) {
    for (; i + 4 <= K; i += 4) {
      uint64_t packed;
      std::memcpy(&packed, ji + i, sizeof packed);
      for (int k = 0; k < 4; ++k) out[i + k] = 16 * static_cast<size_t>((packed >> (16 * k)) & 0xffff);
    }
  }
  for (; i < K; ++i) out[i] = 16 * static_cast<size_t>(ji[i]);
}

// sum_i w_i M_{j_i} of one vertex, in AoS.
template <int K>
HWY_INLINE void BlendMatrix(const float* mats, const uint16_t* ji, const float* jw, V* acc) {
  const D d;
  size_t offsets[K];
  MatrixOffsets<K>(ji, offsets);
  const float* m = mats + offsets[0];
  V w = hn::Set(d, jw[0]);
  for (size_t k = 0; k < kMatrixVectors; ++k) acc[k] = hn::Mul(w, hn::LoadU(d, m + k * kLanes));
  for (int i = 1; i < K; ++i) {
    m = mats + offsets[i];
    w = hn::Set(d, jw[i]);
    for (size_t k = 0; k < kMatrixVectors; ++k) acc[k] = hn::MulAdd(w, hn::LoadU(d, m + k * kLanes), acc[k]);
  }
}

// Columns c0..c3 of the kLanes blended matrices, x, y, z each (the affine row is not needed).
struct Columns {
  V3 c[4];
};
template <int K>
HWY_INLINE Columns BlendColumns(const float* mats, const uint16_t* ji, const float* jw) {
  const D d;
  V x[kMatrixVectors][kBlocks], y[kMatrixVectors][kBlocks], z[kMatrixVectors][kBlocks];
  // Fully unrolled (GCC keeps a loop otherwise), so that x, y, z stay in registers.
#pragma GCC unroll 4
  for (size_t g = 0; g < kBlocks; ++g) {  // four vertices at a time: four live matrices
    V acc[4][kMatrixVectors];
#pragma GCC unroll 4
    for (size_t r = 0; r < 4; ++r) BlendMatrix<K>(mats, ji + (4 * g + r) * K, jw + (4 * g + r) * K, acc[r]);
#pragma GCC unroll 4
    for (size_t k = 0; k < kMatrixVectors; ++k) {
      const Transposed4<D> t = Transpose4(d, acc[0][k], acc[1][k], acc[2][k], acc[3][k]);
      x[k][g] = t.x;
      y[k][g] = t.y;
      z[k][g] = t.z;
    }
  }
  Columns out;
  for (size_t k = 0; k < kMatrixVectors; ++k) {
    TransposeBlocks(x[k]);
    TransposeBlocks(y[k]);
    TransposeBlocks(z[k]);
    for (size_t b = 0; b < kBlocks; ++b) out.c[k * kBlocks + b] = {x[k][b], y[k][b], z[k][b]};
  }
  return out;
}

template <int K>
size_t LbsK(const LinearSkinningJob& job, size_t begin, size_t end) {
  const D d;
  const float* mats = job.skinning_matrices.data()->data();
  const auto [ji, jw, ip, op, in_n, on, normals] = StreamsOf(job);
  size_t v = begin;
  for (; v + kLanes <= end; v += kLanes) {
    const Columns m = BlendColumns<K>(mats, ji + v * K, jw + v * K);
    V3 p;
    hn::LoadInterleaved3(d, ip + 3 * v, p.x, p.y, p.z);
    hn::StoreInterleaved3(hn::MulAdd(m.c[0].x, p.x, hn::MulAdd(m.c[1].x, p.y, hn::MulAdd(m.c[2].x, p.z, m.c[3].x))),
                          hn::MulAdd(m.c[0].y, p.x, hn::MulAdd(m.c[1].y, p.y, hn::MulAdd(m.c[2].y, p.z, m.c[3].y))),
                          hn::MulAdd(m.c[0].z, p.x, hn::MulAdd(m.c[1].z, p.y, hn::MulAdd(m.c[2].z, p.z, m.c[3].z))),
                          d, op + 3 * v);
    if (normals) {
      // The cofactor matrix (det * inverse transpose) times n, from the rows r0, r1, r2 of the
      // blended 3x3: component i is the triple product det[r(i+1), r(i+2), n], so two cross
      // products serve all three (21 operations; the cofactor's columns took 27):
      // r1 . (r2 x n), r2 . (r0 x n) and -r1 . (r0 x n).
      V3 n;
      hn::LoadInterleaved3(d, in_n + 3 * v, n.x, n.y, n.z);
      const V3 r0{m.c[0].x, m.c[1].x, m.c[2].x}, r1{m.c[0].y, m.c[1].y, m.c[2].y}, r2{m.c[0].z, m.c[1].z, m.c[2].z};
      const V3 a = Cross(r0, n), b = Cross(r2, n);
      const V zero = hn::Zero(d);
      const V3 r = NormalizedOrZero({hn::MulAdd(r1.x, b.x, hn::MulAdd(r1.y, b.y, hn::Mul(r1.z, b.z))),
                                     hn::MulAdd(r2.x, a.x, hn::MulAdd(r2.y, a.y, hn::Mul(r2.z, a.z))),
                                     hn::NegMulAdd(r1.x, a.x, hn::NegMulAdd(r1.y, a.y, hn::NegMulAdd(r1.z, a.z, zero)))});
      hn::StoreInterleaved3(r.x, r.y, r.z, d, on + 3 * v);
    }
  }
  return v;
}

// ---- DQS ----------------------------------------------------------------------------------

// Dual quaternions are blended at full width: a vector holds the dual quaternions (real | dual,
// 8 floats each) of kDqGroups groups of four vertices side by side (AVX3: two, AVX2: one), or
// half of one (SSE4: real and dual in kDqVectors = 2 vectors). Block b of vector k is part
// (kBlocks k + b) % 2 (0 real, 1 dual) of group (kBlocks k + b) / 2.
constexpr size_t kDqVectors = kLanes >= 8 ? 1 : 8 / kLanes;
constexpr size_t kDqGroups = kLanes >= 8 ? kLanes / 8 : 1;
constexpr size_t kDqStep = 4 * kDqGroups;  // vertices blended together

// Vector k of row r: the dual quaternions of vertex r of each group (vertex 4 g + r).
HWY_INLINE V DqRow(const float* dqs, const uint16_t* j, size_t stride, size_t r, size_t k) {
  const D d;
  if constexpr (kDqGroups == 2) {
    const hn::Half<D> d8;
    return hn::Combine(d, hn::LoadU(d8, dqs + 8 * size_t{j[(4 + r) * stride]}), hn::LoadU(d8, dqs + 8 * size_t{j[r * stride]}));
  } else {
    return hn::LoadU(d, dqs + 8 * size_t{j[r * stride]} + k * kLanes);
  }
}

// The kDqStep vertices' dual quaternions of one influence (j points at vertex 0's), transposed:
// lane l of each block = vertex l of that block's group.
HWY_INLINE void LoadDqs(const float* dqs, const uint16_t* j, size_t stride, Transposed4<D>* out) {
  const D d;
  for (size_t k = 0; k < kDqVectors; ++k) {
    out[k] = Transpose4(d, DqRow(dqs, j, stride, 0, k), DqRow(dqs, j, stride, 1, k), DqRow(dqs, j, stride, 2, k),
                        DqRow(dqs, j, stride, 3, k));
  }
}

// Four weights of vertex r of each group, in every block of that group.
template <int K>
HWY_INLINE V WeightRow(const float* jw, size_t r, int h) {
  const D d;
  if constexpr (kDqGroups == 2) {
    const hn::Half<D> d8;
    return hn::Combine(d, hn::LoadDup128(d8, jw + (4 + r) * K + h), hn::LoadDup128(d8, jw + r * K + h));
  } else {
    return hn::LoadDup128(d, jw + r * K + h);
  }
}

// The K weights of the kDqStep vertices (AoS, stride K), each laid out as the dual quaternions.
template <int K>
HWY_INLINE void GroupWeights(const float* jw, V* out) {
  const D d;
  if constexpr (K % 4 == 0) {
    for (int h = 0; h < K; h += 4) {
      const Transposed4<D> t =
          Transpose4(d, WeightRow<K>(jw, 0, h), WeightRow<K>(jw, 1, h), WeightRow<K>(jw, 2, h), WeightRow<K>(jw, 3, h));
      out[h] = t.x;
      out[h + 1] = t.y;
      out[h + 2] = t.z;
      out[h + 3] = t.w;
    }
  } else {
    // Lane l: vertex 4 (l / 8) + l % 4 of the step.
    const hn::RebindToSigned<D> di;
    HWY_ALIGN static constexpr int32_t kStride[16] = {0,     K,     2 * K, 3 * K, 0,     K,     2 * K, 3 * K,
                                                      4 * K, 5 * K, 6 * K, 7 * K, 4 * K, 5 * K, 6 * K, 7 * K};
    const auto stride = hn::Load(di, kStride);
    for (int i = 0; i < K; ++i) out[i] = hn::GatherIndex(d, jw + i, stride);
  }
}

// The blended, not yet normalized dual quaternions of a chunk of vertices, one array per
// component (x, y, z, w), each step's vector stored whole: per kDqStep vertices, 2 kDqStep
// floats in the blend's block order (real | dual of each group of four; SSE4: the real vector,
// then the dual). The transform splits them into real and dual with two block shuffles per
// pair of vectors; extracting and storing each 4-float block here cost a shuffle and a store
// per block.
constexpr size_t kChunk = 64;
struct BlendedChunk {
  HWY_ALIGN float part[4][2 * kChunk];
};

// Stores one component of the blend of vertices u .. u + kDqStep - 1 (vector k = b[k]).
HWY_INLINE void StoreBlended(const V* b, float* part, size_t u) {
  const D d;
  for (size_t k = 0; k < kDqVectors; ++k) hn::Store(b[k], d, part + 2 * u + k * kLanes);
}

// The real and dual parts of one component of vertices o .. o + kLanes - 1 (lane l = vertex
// o + l), from the vectors StoreBlended wrote.
HWY_INLINE void LoadBlended(const float* part, size_t o, V& real, V& dual) {
  const D d;
  const V a = hn::Load(d, part + 2 * o), b = hn::Load(d, part + 2 * o + kLanes);
  if constexpr (kBlocks == 4) {
    // a = [real g0 | dual g0 | real g1 | dual g1], b the same for groups 2 and 3.
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
    real = V{_mm512_shuffle_f32x4(a.raw, b.raw, 0x88)};  // blocks a0 a2 b0 b2
    dual = V{_mm512_shuffle_f32x4(a.raw, b.raw, 0xDD)};  // blocks a1 a3 b1 b3
#else
    const V lo = hn::ConcatLowerLower(d, b, a), hi = hn::ConcatUpperUpper(d, b, a);  // a0 a1 b0 b1, a2 a3 b2 b3
    real = hn::OddEvenBlocks(hn::SwapAdjacentBlocks(hi), lo);
    dual = hn::OddEvenBlocks(hi, hn::SwapAdjacentBlocks(lo));
#endif
  } else if constexpr (kBlocks == 2) {
    // a = [real g0 | dual g0], b = [real g1 | dual g1].
    real = hn::ConcatLowerLower(d, b, a);
    dual = hn::ConcatUpperUpper(d, b, a);
  } else {
    real = a;
    dual = b;
  }
}

// Blends vertices u .. u + kDqStep - 1 of the chunk into `out`, each influence's sign taken
// against the vertex's pivot, its largest weight. Weights from ToFixed come sorted, so the
// pivot is influence 0, whose dual quaternion is loaded for the blend anyway. Where some
// vertex's first weight is not its largest, the step's blend is left zero: its real part
// vanishes and the transform hands those vertices back to the scalar kernel (a general pivot
// search here would cost the sorted case its registers).
template <int K>
HWY_INLINE void BlendGroup(const float* dqs, const uint16_t* j, const float* w, BlendedChunk& out, size_t u) {
  const D d;
  V weights[K];
  GroupWeights<K>(w, weights);
  auto pivot_first = hn::FirstN(d, kLanes);
  for (int i = 1; i < K; ++i) pivot_first = hn::And(pivot_first, weights[0] >= weights[i]);
  Transposed4<D> b[kDqVectors];
  if (!hn::AllTrue(d, pivot_first)) {
    for (size_t k = 0; k < kDqVectors; ++k) b[k] = {hn::Zero(d), hn::Zero(d), hn::Zero(d), hn::Zero(d)};
  } else {
    Transposed4<D> pivot[kDqVectors];
    LoadDqs(dqs, j, K, pivot);
    // Influence 0 is the pivot: its sign is + (<q, q> >= 0).
    for (size_t k = 0; k < kDqVectors; ++k) {
      b[k] = {hn::Mul(weights[0], pivot[k].x), hn::Mul(weights[0], pivot[k].y), hn::Mul(weights[0], pivot[k].z),
              hn::Mul(weights[0], pivot[k].w)};
    }
    for (int i = 1; i < K; ++i) {
      Transposed4<D> q[kDqVectors];
      LoadDqs(dqs, j + i, K, q);
      // <real_i, real_pivot> (a pairwise sum: this sits on the blend's critical path); where
      // real and dual share a vector, each real block's copied over the dual block beside it.
      V dot = hn::Add(hn::MulAdd(q[0].x, pivot[0].x, hn::Mul(q[0].y, pivot[0].y)),
                      hn::MulAdd(q[0].z, pivot[0].z, hn::Mul(q[0].w, pivot[0].w)));
      if constexpr (kBlocks == 2) dot = hn::ConcatLowerLower(d, dot, dot);  // one shuffle
      if constexpr (kBlocks == 4) dot = hn::OddEvenBlocks(hn::SwapAdjacentBlocks(dot), dot);
      // copysign(w, dot): weights are >= 0. A dot of exactly -0 flips, as std::copysign does.
      const V sw = hn::CopySignToAbs(weights[i], dot);
      for (size_t k = 0; k < kDqVectors; ++k) {
        b[k] = {hn::MulAdd(sw, q[k].x, b[k].x), hn::MulAdd(sw, q[k].y, b[k].y), hn::MulAdd(sw, q[k].z, b[k].z),
                hn::MulAdd(sw, q[k].w, b[k].w)};
      }
    }
  }
  V comp[4][kDqVectors];
  for (size_t k = 0; k < kDqVectors; ++k) {
    comp[0][k] = b[k].x;
    comp[1][k] = b[k].y;
    comp[2][k] = b[k].z;
    comp[3][k] = b[k].w;
  }
  for (size_t c = 0; c < 4; ++c) StoreBlended(comp[c], out.part[c], u);
}

struct Quat {
  V3 v;  // x, y, z
  V w;
};

// b x (b x v + w_b v): with s = 2 / |b|^2 the rotation of v by b / |b| is v + s * this.
HWY_INLINE V3 RotationTerm(const Quat& b, const V3& v) {
  const V3 c = Cross(b.v, v);
  return Cross(b.v, {hn::MulAdd(b.w, v.x, c.x), hn::MulAdd(b.w, v.y, c.y), hn::MulAdd(b.w, v.z, c.z)});
}

// Transforms vertex v .. v + kLanes - 1 with the blends at offset o of the chunk; hands back
// the vertices whose blend's real part vanishes.
HWY_INLINE void DqsTransform(const DualQuatSkinningJob& job, const Streams& s, const BlendedChunk& b, size_t o,
                             size_t v, RedoVertexFn redo) {
  const D d;
  Quat q, e;
  LoadBlended(b.part[0], o, q.v.x, e.v.x);
  LoadBlended(b.part[1], o, q.v.y, e.v.y);
  LoadBlended(b.part[2], o, q.v.z, e.v.z);
  LoadBlended(b.part[3], o, q.w, e.w);
  // Normalizing the blend by 1 / |real| makes the rotation and the translation quadratic in
  // it, so one scale 2 / |real|^2 at the end replaces the normalization (as in the scalar
  // kernel: v' = v + 2 q x (q x v + w v) + 2 (w_q e - w_e q + q x e) for the unit blend).
  const V len2 = hn::MulAdd(q.v.x, q.v.x, hn::MulAdd(q.v.y, q.v.y, hn::MulAdd(q.v.z, q.v.z, hn::Mul(q.w, q.w))));
  const V tiny = hn::Set(d, 1e-20f);
  const auto ok = len2 > tiny;
  const V scale = hn::Div(hn::Set(d, 2.f), hn::Max(len2, tiny));
  V3 p;
  hn::LoadInterleaved3(d, s.in_positions + 3 * v, p.x, p.y, p.z);
  const V3 rot = RotationTerm(q, p);
  const V3 qe = Cross(q.v, e.v);
  const V3 t{hn::NegMulAdd(e.w, q.v.x, hn::MulAdd(q.w, e.v.x, qe.x)),
             hn::NegMulAdd(e.w, q.v.y, hn::MulAdd(q.w, e.v.y, qe.y)),
             hn::NegMulAdd(e.w, q.v.z, hn::MulAdd(q.w, e.v.z, qe.z))};
  hn::StoreInterleaved3(hn::MulAdd(scale, hn::Add(rot.x, t.x), p.x), hn::MulAdd(scale, hn::Add(rot.y, t.y), p.y),
                        hn::MulAdd(scale, hn::Add(rot.z, t.z), p.z), d, s.out_positions + 3 * v);
  if (s.normals) {
    V3 n;
    hn::LoadInterleaved3(d, s.in_normals + 3 * v, n.x, n.y, n.z);
    const V3 rn = RotationTerm(q, n);
    const V3 r = NormalizedOrZero({hn::MulAdd(scale, rn.x, n.x), hn::MulAdd(scale, rn.y, n.y), hn::MulAdd(scale, rn.z, n.z)});
    hn::StoreInterleaved3(r.x, r.y, r.z, d, s.out_normals + 3 * v);
  }
  if (!hn::AllTrue(d, ok)) {
    uint8_t bits[(kLanes + 7) / 8];
    hn::StoreMaskBits(d, hn::Not(ok), bits);
    for (size_t l = 0; l < kLanes; ++l) {
      if (bits[l / 8] & (1u << (l % 8))) redo(job, v + l);
    }
  }
}

template <int K>
size_t DqsK(const DualQuatSkinningJob& job, size_t begin, size_t end, RedoVertexFn redo) {
  const float* dqs = job.dual_quats.data()->real.data();
  const Streams s = StreamsOf(job);
  // Two passes over chunks of up to kChunk vertices: blend (long dependency chains through
  // the loads, transposes and signs), then transform. Each pass's steps are short and
  // independent, so the out-of-order core overlaps several of them; one loop doing both was
  // latency-bound.
  BlendedChunk blended;
  size_t v = begin;
  while (v + kLanes <= end) {
    const size_t n = std::min(kChunk, (end - v) / kLanes * kLanes);
    for (size_t u = 0; u < n; u += kDqStep) BlendGroup<K>(dqs, s.joints + (v + u) * K, s.weights + (v + u) * K, blended, u);
    for (size_t o = 0; o < n; o += kLanes) DqsTransform(job, s, blended, o, v + o, redo);
    v += n;
  }
  return v;
}

#define MOCAP_DISPATCH_K(fn, ...)      \
  switch (job.influences_per_vertex) { \
    case 1: return fn<1>(__VA_ARGS__); \
    case 2: return fn<2>(__VA_ARGS__); \
    case 3: return fn<3>(__VA_ARGS__); \
    case 4: return fn<4>(__VA_ARGS__); \
    case 5: return fn<5>(__VA_ARGS__); \
    case 6: return fn<6>(__VA_ARGS__); \
    case 7: return fn<7>(__VA_ARGS__); \
    default: return fn<8>(__VA_ARGS__); \
  }

// Fewer than one step of vertices: nothing for SIMD, and the palette may be empty (its data()
// null).
size_t LbsTarget(const LinearSkinningJob& job, size_t begin, size_t end) {
  if (end - begin < kLanes) return begin;
  MOCAP_DISPATCH_K(LbsK, job, begin, end)
}
size_t DqsTarget(const DualQuatSkinningJob& job, size_t begin, size_t end, RedoVertexFn redo) {
  if (end - begin < kLanes) return begin;
  MOCAP_DISPATCH_K(DqsK, job, begin, end, redo)
}
#undef MOCAP_DISPATCH_K

#endif  // vector targets

}  // namespace HWY_NAMESPACE
}  // namespace mocap::skin::internal
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#if HWY_ARCH_X86
#include <cpuid.h>
#endif

namespace mocap::skin::internal {
namespace {

// Highway's own run-time dispatch (HWY_DYNAMIC_DISPATCH) lives in libhwy.so, whose static
// initializers time the CPU's clock at every program start (5 ms of a 12 ms `mocap --version`
// on a 2-core VM). The kernels need nothing else from it: the targets are chosen here from the
// CPU's features as Highway's target strings name them (set_macros-inl.h).
struct TargetKernels {
  int64_t target;
  bool (*cpu_runs)();
  size_t (*lbs)(const LinearSkinningJob& job, size_t begin, size_t end);
  size_t (*dqs)(const DualQuatSkinningJob& job, size_t begin, size_t end, RedoVertexFn redo);
  uint16_t (*max_index)(const uint16_t* v, size_t n);
  size_t (*sin_cos)(const double* x, size_t n, double* s, double* c);
  size_t (*inverse_sqrt)(const double* x, size_t n, double* out);
};

#if HWY_ARCH_X86  // the x86 targets below are the only ones built
bool CpuRunsSse4() {
  return __builtin_cpu_supports("ssse3") && __builtin_cpu_supports("sse4.1") && __builtin_cpu_supports("sse4.2") &&
         __builtin_cpu_supports("pclmul") && __builtin_cpu_supports("aes");
}
// F16C from CPUID leaf 1 (ECX bit 29): clang has no __builtin_cpu_supports name for it. The OS's
// saving of the AVX registers is in the "avx" test.
bool CpuHasF16c() {
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  return __get_cpuid(1, &eax, &ebx, &ecx, &edx) != 0 && (ecx & bit_F16C) != 0;
}
bool CpuRunsAvx2() {
  return CpuRunsSse4() && __builtin_cpu_supports("avx") && __builtin_cpu_supports("avx2") &&
         __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("fma") &&
         CpuHasF16c();
}
bool CpuRunsAvx3() {
  return CpuRunsAvx2() && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
         __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw");
}
#endif  // HWY_ARCH_X86

// Best first.
constexpr TargetKernels kBuilt[] = {
#if HWY_TARGETS & HWY_AVX3
    {HWY_AVX3, &CpuRunsAvx3, &N_AVX3::LbsTarget, &N_AVX3::DqsTarget, &N_AVX3::MaxIndexTarget, &N_AVX3::SinCosTarget,
     &N_AVX3::InverseSqrtTarget},
#endif
#if HWY_TARGETS & HWY_AVX2
    {HWY_AVX2, &CpuRunsAvx2, &N_AVX2::LbsTarget, &N_AVX2::DqsTarget, &N_AVX2::MaxIndexTarget, &N_AVX2::SinCosTarget,
     &N_AVX2::InverseSqrtTarget},
#endif
#if HWY_TARGETS & HWY_SSE4
    {HWY_SSE4, &CpuRunsSse4, &N_SSE4::LbsTarget, &N_SSE4::DqsTarget, &N_SSE4::MaxIndexTarget, &N_SSE4::SinCosTarget,
     &N_SSE4::InverseSqrtTarget},
#endif
    {0, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr},  // none: the scalar kernels
};

std::string_view TargetName(int64_t target) {
  switch (target) {
    case HWY_AVX3: return "avx3";
    case HWY_AVX2: return "avx2";
    case HWY_SSE4: return "sse4";
    default: return "scalar";
  }
}

// The built targets this CPU runs, best first (the terminating "none" entry not included).
const std::vector<const TargetKernels*>& CpuTargets() {
  static const std::vector<const TargetKernels*> targets = [] {
    std::vector<const TargetKernels*> out;
    for (const TargetKernels& k : kBuilt) {
      if (k.cpu_runs && k.cpu_runs()) out.push_back(&k);
    }
    return out;
  }();
  return targets;
}

const TargetKernels& Best() {
  static const TargetKernels* best = CpuTargets().empty() ? &kBuilt[std::size(kBuilt) - 1] : CpuTargets().front();
  return *best;
}

// The kernels kAuto runs: the CPU's best unless ForceSimdTarget chose others.
std::atomic<const TargetKernels*> g_active{nullptr};
const TargetKernels& Active() {
  const TargetKernels* forced = g_active.load(std::memory_order_relaxed);
  return forced ? *forced : Best();
}

}  // namespace

bool SimdKernelsAvailable() { return Active().lbs != nullptr; }

std::string_view SimdKernelName() { return TargetName(Active().target); }

size_t LbsSimd(const LinearSkinningJob& job, size_t begin, size_t end) { return Active().lbs(job, begin, end); }

size_t DqsSimd(const DualQuatSkinningJob& job, size_t begin, size_t end, RedoVertexFn redo) {
  return Active().dqs(job, begin, end, redo);
}

uint16_t MaxIndex(std::span<const uint16_t> v) {
  const TargetKernels& k = Active();
  if (k.max_index) return k.max_index(v.data(), v.size());
  uint16_t best = 0;
  for (uint16_t x : v) best = std::max(best, x);
  return best;
}

}  // namespace mocap::skin::internal

namespace mocap::skin {

void SinCos(std::span<const double> x, double* s, double* c) {
  const internal::TargetKernels& k = internal::Active();
  if (!k.sin_cos) {
    internal::SinCosScalar(x, s, c);
    return;
  }
  const size_t done = k.sin_cos(x.data(), x.size(), s, c);
  if (done == x.size()) return;
  // The tail through the same kernel, in one padded vector: a value does not depend on its place.
  constexpr size_t kPad = internal::kSinCosMaxLanes;
  double px[kPad] = {}, ps[kPad], pc[kPad];
  const size_t left = x.size() - done;
  std::copy(x.begin() + static_cast<ptrdiff_t>(done), x.end(), px);
  k.sin_cos(px, kPad, ps, pc);
  std::copy(ps, ps + left, s + done);
  std::copy(pc, pc + left, c + done);
}

void InverseSqrt(std::span<const double> x, double* out) {
  const internal::TargetKernels& k = internal::Active();
  const size_t done = k.inverse_sqrt ? k.inverse_sqrt(x.data(), x.size(), out) : 0;
  internal::InverseSqrtScalar(x.subspan(done), out + done);
}

std::vector<std::string_view> AvailableSimdTargets() {
  std::vector<std::string_view> names;
  for (const internal::TargetKernels* k : internal::CpuTargets()) names.push_back(internal::TargetName(k->target));
  return names;
}

bool ForceSimdTarget(std::string_view target) {
  if (target.empty()) {
    internal::g_active = nullptr;
    return true;
  }
  if (target == "scalar") {
    internal::g_active = &internal::kBuilt[std::size(internal::kBuilt) - 1];
    return true;
  }
  for (const internal::TargetKernels* k : internal::CpuTargets()) {
    if (internal::TargetName(k->target) == target) {
      internal::g_active = k;
      return true;
    }
  }
  return false;
}

}  // namespace mocap::skin
#endif  // HWY_ONCE

#else  // no Highway in this build: the scalar kernels only

namespace mocap::skin::internal {
bool SimdKernelsAvailable() { return false; }
std::string_view SimdKernelName() { return "scalar"; }
size_t LbsSimd(const LinearSkinningJob&, size_t begin, size_t) { return begin; }
size_t DqsSimd(const DualQuatSkinningJob&, size_t begin, size_t, RedoVertexFn) { return begin; }
uint16_t MaxIndex(std::span<const uint16_t> v) {
  uint16_t best = 0;
  for (uint16_t x : v) best = std::max(best, x);
  return best;
}
}  // namespace mocap::skin::internal

namespace mocap::skin {
void SinCos(std::span<const double> x, double* s, double* c) { internal::SinCosScalar(x, s, c); }
void InverseSqrt(std::span<const double> x, double* out) { internal::InverseSqrtScalar(x, out); }
std::vector<std::string_view> AvailableSimdTargets() { return {}; }
bool ForceSimdTarget(std::string_view target) { return target.empty() || target == "scalar"; }
}  // namespace mocap::skin

#endif  // MOCAP_HAVE_HWY
