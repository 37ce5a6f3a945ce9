// SPDX-License-Identifier: MIT
// AVX2 + FMA skinning kernels (see skinning_simd.h). Layout per step of 8 vertices:
//  - positions and normals come in as AoS xyz and are turned into x, y, z registers (lane l =
//    vertex l) with 5 shuffles, and back with 6;
//  - LBS blends each vertex's matrix in AoS (the 16-float column-major matrix is two ymm, so an
//    influence costs two multiply-adds), transposes four blended matrices at a time and joins
//    the two halves into 12 element registers (four live matrices: no register spills);
//  - DQS loads each influence's dual quaternions (one 32-byte row per joint), transposes four
//    at a time with real and dual parts side by side, signs each against the vertex's pivot
//    and blends; a chunk of 64 vertices is blended before it is transformed.
// The arithmetic after that is the scalar kernels' formulas, one register per component (DQS
// folds the normalization into one 2 / |q|^2 scale).
#include "skinning_simd.h"

#include <algorithm>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define MOCAP_SKIN_AVX2 1
#include <immintrin.h>
#endif

namespace mocap::skin::internal {

#if MOCAP_SKIN_AVX2

#define MOCAP_SIMD_TARGET __attribute__((target("avx2,fma")))
#define MOCAP_SIMD_INLINE __attribute__((target("avx2,fma"), always_inline)) inline

namespace {

struct V3 {
  __m256 x, y, z;
};

// 8 AoS xyz triples (24 floats) -> x, y, z registers.
MOCAP_SIMD_INLINE V3 Load3x8(const float* p) {
  __m256 a = _mm256_castps128_ps256(_mm_loadu_ps(p));       // x0 y0 z0 x1 | x4 y4 z4 x5
  __m256 b = _mm256_castps128_ps256(_mm_loadu_ps(p + 4));   // y1 z1 x2 y2 | y5 z5 x6 y6
  __m256 c = _mm256_castps128_ps256(_mm_loadu_ps(p + 8));   // z2 x3 y3 z3 | z6 x7 y7 z7
  a = _mm256_insertf128_ps(a, _mm_loadu_ps(p + 12), 1);
  b = _mm256_insertf128_ps(b, _mm_loadu_ps(p + 16), 1);
  c = _mm256_insertf128_ps(c, _mm_loadu_ps(p + 20), 1);
  const __m256 xy = _mm256_shuffle_ps(b, c, _MM_SHUFFLE(2, 1, 3, 2));  // x2 y2 x3 y3
  const __m256 yz = _mm256_shuffle_ps(a, b, _MM_SHUFFLE(1, 0, 2, 1));  // y0 z0 y1 z1
  return {_mm256_shuffle_ps(a, xy, _MM_SHUFFLE(2, 0, 3, 0)), _mm256_shuffle_ps(yz, xy, _MM_SHUFFLE(3, 1, 2, 0)),
          _mm256_shuffle_ps(yz, c, _MM_SHUFFLE(3, 0, 3, 1))};
}

// Inverse of Load3x8.
MOCAP_SIMD_INLINE void Store3x8(float* p, const V3& v) {
  const __m256 xy = _mm256_shuffle_ps(v.x, v.y, _MM_SHUFFLE(2, 0, 2, 0));  // x0 x2 y0 y2
  const __m256 yz = _mm256_shuffle_ps(v.y, v.z, _MM_SHUFFLE(3, 1, 3, 1));  // y1 y3 z1 z3
  const __m256 zx = _mm256_shuffle_ps(v.z, v.x, _MM_SHUFFLE(3, 1, 2, 0));  // z0 z2 x1 x3
  const __m256 a = _mm256_shuffle_ps(xy, zx, _MM_SHUFFLE(2, 0, 2, 0));     // x0 y0 z0 x1
  const __m256 b = _mm256_shuffle_ps(yz, xy, _MM_SHUFFLE(3, 1, 2, 0));     // y1 z1 x2 y2
  const __m256 c = _mm256_shuffle_ps(zx, yz, _MM_SHUFFLE(3, 1, 3, 1));     // z2 x3 y3 z3
  _mm256_storeu_ps(p, _mm256_permute2f128_ps(a, b, 0x20));
  _mm256_storeu_ps(p + 8, _mm256_permute2f128_ps(c, a, 0x30));
  _mm256_storeu_ps(p + 16, _mm256_permute2f128_ps(b, c, 0x31));
}

MOCAP_SIMD_INLINE __m256 Fma(__m256 a, __m256 b, __m256 c) { return _mm256_fmadd_ps(a, b, c); }

MOCAP_SIMD_INLINE V3 Cross(const V3& a, const V3& b) {
  return {_mm256_fmsub_ps(a.y, b.z, _mm256_mul_ps(a.z, b.y)), _mm256_fmsub_ps(a.z, b.x, _mm256_mul_ps(a.x, b.z)),
          _mm256_fmsub_ps(a.x, b.y, _mm256_mul_ps(a.y, b.x))};
}

// n / |n|, or 0 where n = 0 (as NormalizedOrZero in the scalar kernels). Reciprocal square
// root estimate plus one Newton step: relative error about 2^-22, and a short dependency chain
// (a divide and a square root would make the step latency-bound).
MOCAP_SIMD_INLINE V3 NormalizedOrZero(const V3& n) {
  const __m256 len2 = Fma(n.x, n.x, Fma(n.y, n.y, _mm256_mul_ps(n.z, n.z)));
  const __m256 nonzero = _mm256_cmp_ps(len2, _mm256_setzero_ps(), _CMP_GT_OQ);
  const __m256 r = _mm256_rsqrt_ps(len2);
  // r' = r (1.5 - 0.5 len2 r^2)
  const __m256 half_len2 = _mm256_mul_ps(_mm256_set1_ps(0.5f), len2);
  const __m256 refined = _mm256_mul_ps(r, _mm256_fnmadd_ps(half_len2, _mm256_mul_ps(r, r), _mm256_set1_ps(1.5f)));
  const __m256 inv = _mm256_and_ps(nonzero, refined);
  return {_mm256_mul_ps(n.x, inv), _mm256_mul_ps(n.y, inv), _mm256_mul_ps(n.z, inv)};
}

// Rows r0..r3 (lane halves [vertex l | vertex l + 4]) -> their x, y, z (and w) components.
struct Transposed4 {
  __m256 x, y, z, w;
};
MOCAP_SIMD_INLINE Transposed4 Transpose4(__m256 r0, __m256 r1, __m256 r2, __m256 r3) {
  const __m256 t0 = _mm256_unpacklo_ps(r0, r1);  // r0x r1x r0y r1y
  const __m256 t1 = _mm256_unpackhi_ps(r0, r1);  // r0z r1z r0w r1w
  const __m256 t2 = _mm256_unpacklo_ps(r2, r3);
  const __m256 t3 = _mm256_unpackhi_ps(r2, r3);
  return {_mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0)), _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2)),
          _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0)), _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2))};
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

// Columns c0..c3 of the 8 blended matrices, x, y, z each (the affine row is not needed).
struct Matrices8 {
  V3 c[4];
};

template <int K>
MOCAP_SIMD_INLINE void BlendOne(const float* mats, const uint16_t* ji, const float* jw, __m256& lo, __m256& hi) {
  const float* m = mats + 16 * static_cast<size_t>(ji[0]);
  __m256 w = _mm256_broadcast_ss(jw);
  lo = _mm256_mul_ps(w, _mm256_loadu_ps(m));
  hi = _mm256_mul_ps(w, _mm256_loadu_ps(m + 8));
  for (int i = 1; i < K; ++i) {
    m = mats + 16 * static_cast<size_t>(ji[i]);
    w = _mm256_broadcast_ss(jw + i);
    lo = Fma(w, _mm256_loadu_ps(m), lo);
    hi = Fma(w, _mm256_loadu_ps(m + 8), hi);
  }
}

// x, y, z of columns [c0 | c1] (lo) and [c2 | c3] (hi) of vertices first .. first + 3: lane
// l of the low half is vertex first + l's c0 (c2), of the high half its c1 (c3).
struct Half4 {
  V3 lo, hi;
};
template <int K>
MOCAP_SIMD_INLINE Half4 Blend4(const float* mats, const uint16_t* ji, const float* jw) {
  __m256 lo[4], hi[4];
  for (int l = 0; l < 4; ++l) BlendOne<K>(mats, ji + l * K, jw + l * K, lo[l], hi[l]);
  const Transposed4 a = Transpose4(lo[0], lo[1], lo[2], lo[3]);
  const Transposed4 b = Transpose4(hi[0], hi[1], hi[2], hi[3]);
  return {{a.x, a.y, a.z}, {b.x, b.y, b.z}};
}

// [low halves of a | low halves of b] and [high | high]: vertices 0-3 and 4-7 side by side.
MOCAP_SIMD_INLINE void Join(const V3& a, const V3& b, V3& first, V3& second) {
  first = {_mm256_permute2f128_ps(a.x, b.x, 0x20), _mm256_permute2f128_ps(a.y, b.y, 0x20),
           _mm256_permute2f128_ps(a.z, b.z, 0x20)};
  second = {_mm256_permute2f128_ps(a.x, b.x, 0x31), _mm256_permute2f128_ps(a.y, b.y, 0x31),
            _mm256_permute2f128_ps(a.z, b.z, 0x31)};
}

// The 8 blended matrices' columns in SoA: blend and transpose vertices 0-3 and 4-7 as halves
// (four live matrices at a time), then join the halves.
template <int K>
MOCAP_SIMD_INLINE Matrices8 Blend8(const float* mats, const uint16_t* ji, const float* jw) {
  const Half4 a = Blend4<K>(mats, ji, jw);
  const Half4 b = Blend4<K>(mats, ji + 4 * K, jw + 4 * K);
  Matrices8 out;
  Join(a.lo, b.lo, out.c[0], out.c[1]);
  Join(a.hi, b.hi, out.c[2], out.c[3]);
  return out;
}

template <int K>
MOCAP_SIMD_TARGET size_t LbsSimdK(const LinearSkinningJob& job, size_t begin, size_t end) {
  const float* mats = job.skinning_matrices.data()->data();
  const auto [ji, jw, ip, op, in_n, on, normals] = StreamsOf(job);
  size_t v = begin;
  for (; v + 8 <= end; v += 8) {
    const Matrices8 m = Blend8<K>(mats, ji + v * K, jw + v * K);
    const V3 p = Load3x8(ip + 3 * v);
    Store3x8(op + 3 * v, {Fma(m.c[0].x, p.x, Fma(m.c[1].x, p.y, Fma(m.c[2].x, p.z, m.c[3].x))),
                          Fma(m.c[0].y, p.x, Fma(m.c[1].y, p.y, Fma(m.c[2].y, p.z, m.c[3].y))),
                          Fma(m.c[0].z, p.x, Fma(m.c[1].z, p.y, Fma(m.c[2].z, p.z, m.c[3].z)))});
    if (normals) {
      // Cofactor columns c1 x c2, c2 x c0, c0 x c1 (= det * inverse transpose).
      const V3 k0 = Cross(m.c[1], m.c[2]), k1 = Cross(m.c[2], m.c[0]), k2 = Cross(m.c[0], m.c[1]);
      const V3 n = Load3x8(in_n + 3 * v);
      Store3x8(on + 3 * v, NormalizedOrZero({Fma(k0.x, n.x, Fma(k1.x, n.y, _mm256_mul_ps(k2.x, n.z))),
                                             Fma(k0.y, n.x, Fma(k1.y, n.y, _mm256_mul_ps(k2.y, n.z))),
                                             Fma(k0.z, n.x, Fma(k1.z, n.y, _mm256_mul_ps(k2.z, n.z)))}));
    }
  }
  return v;
}

// ---- DQS ----------------------------------------------------------------------------------

// Four vertices' dual quaternions in "half" SoA: x = [real x | dual x], lane l of each half
// = vertex l of the group (likewise y, z, w). One 32-byte load per joint and one 4x4
// transpose: the real and dual parts travel together, and the blend, being linear, works
// on both halves at once.
struct HalfDq4 {
  __m256 x, y, z, w;
};
MOCAP_SIMD_INLINE HalfDq4 LoadHalfDq4(const float* dqs, size_t j0, size_t j1, size_t j2, size_t j3) {
  const Transposed4 t = Transpose4(_mm256_loadu_ps(dqs + 8 * j0), _mm256_loadu_ps(dqs + 8 * j1),
                                   _mm256_loadu_ps(dqs + 8 * j2), _mm256_loadu_ps(dqs + 8 * j3));
  return {t.x, t.y, t.z, t.w};
}

// The K weights of a group of 4 vertices (AoS, stride K), each as [w(0..3) | w(0..3)].
template <int K>
MOCAP_SIMD_INLINE void GroupWeights(const float* jw, __m256* out) {
  if constexpr (K % 4 == 0) {
    for (int h = 0; h < K; h += 4) {
      const Transposed4 t = Transpose4(_mm256_broadcast_ps(reinterpret_cast<const __m128*>(jw + h)),
                                       _mm256_broadcast_ps(reinterpret_cast<const __m128*>(jw + K + h)),
                                       _mm256_broadcast_ps(reinterpret_cast<const __m128*>(jw + 2 * K + h)),
                                       _mm256_broadcast_ps(reinterpret_cast<const __m128*>(jw + 3 * K + h)));
      out[h] = t.x;
      out[h + 1] = t.y;
      out[h + 2] = t.z;
      out[h + 3] = t.w;
    }
  } else {
    const __m256i stride = _mm256_setr_epi32(0, K, 2 * K, 3 * K, 0, K, 2 * K, 3 * K);
    for (int i = 0; i < K; ++i) out[i] = _mm256_i32gather_ps(jw + i, stride, 4);
  }
}

// Blend of a group of 4 vertices (half layout), each influence's sign taken against the
// vertex's pivot, its largest weight. Weights from ToFixed come sorted, so the pivot is
// influence 0, whose quaternion is loaded for the blend anyway. Returns false, leaving `b`
// unset, when some vertex's first weight is not its largest (the scalar kernel then takes the
// block: keeping a general pivot search here would cost the sorted case its registers).
template <int K>
MOCAP_SIMD_INLINE bool BlendGroup(const float* dqs, const uint16_t* j, const float* w, HalfDq4& b) {
  __m256 weights[K];
  GroupWeights<K>(w, weights);
  __m256 pivot_first = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
  for (int i = 1; i < K; ++i) pivot_first = _mm256_and_ps(pivot_first, _mm256_cmp_ps(weights[0], weights[i], _CMP_GE_OQ));
  if ((_mm256_movemask_ps(pivot_first) & 0xf) != 0xf) return false;
  const HalfDq4 pivot = LoadHalfDq4(dqs, j[0], j[K], j[2 * K], j[3 * K]);
  // Influence 0 is the pivot: its sign is + (<q, q> >= 0).
  b = {_mm256_mul_ps(weights[0], pivot.x), _mm256_mul_ps(weights[0], pivot.y), _mm256_mul_ps(weights[0], pivot.z),
       _mm256_mul_ps(weights[0], pivot.w)};
  const __m256 sign_mask = _mm256_set1_ps(-0.f);
  for (int i = 1; i < K; ++i) {
    const HalfDq4 d = LoadHalfDq4(dqs, j[i], j[K + i], j[2 * K + i], j[3 * K + i]);
    // <real_i, real_pivot> in the low half (a pairwise sum: this sits on the blend's critical
    // path), copied to the high half (which held dual products).
    __m256 dot = _mm256_add_ps(Fma(d.x, pivot.x, _mm256_mul_ps(d.y, pivot.y)), Fma(d.z, pivot.z, _mm256_mul_ps(d.w, pivot.w)));
    dot = _mm256_permute2f128_ps(dot, dot, 0x00);
    // copysign(w, dot): weights are >= 0, so OR in the dot's sign bit.
    const __m256 sw = _mm256_or_ps(weights[i], _mm256_and_ps(dot, sign_mask));
    b = {Fma(sw, d.x, b.x), Fma(sw, d.y, b.y), Fma(sw, d.z, b.z), Fma(sw, d.w, b.w)};
  }
  return true;
}

struct Quat8 {
  V3 v;       // x, y, z
  __m256 w;
};

// b x (b x v + w_b v): with s = 2 / |b|^2 the rotation of v by b / |b| is v + s * this.
MOCAP_SIMD_INLINE V3 RotationTerm(const Quat8& b, const V3& v) {
  const V3 c = Cross(b.v, v);
  return Cross(b.v, {Fma(b.w, v.x, c.x), Fma(b.w, v.y, c.y), Fma(b.w, v.z, c.z)});
}

template <int K>
MOCAP_SIMD_TARGET size_t DqsSimdK(const DualQuatSkinningJob& job, size_t begin, size_t end, RedoVertexFn redo) {
  const float* dqs = job.dual_quats.data()->real.data();
  const auto [ji, jw, ip, op, in_n, on, normals] = StreamsOf(job);
  // Two passes over chunks of up to kChunk vertices: blend (long dependency chains through
  // the loads, transposes and signs), then transform. Each pass's steps are short and
  // independent, so the out-of-order core overlaps several of them; one loop doing both was
  // latency-bound.
  constexpr size_t kChunk = 64;
  struct Blended {
    HalfDq4 g0, g1;
  };
  Blended blended[kChunk / 8];
  size_t v = begin;
  while (v + 8 <= end) {
    const size_t steps = std::min(kChunk, (end - v) / 8 * 8) / 8;
    bool sorted[kChunk / 8];
    for (size_t k = 0; k < steps; ++k) {
      const size_t u = v + 8 * k;
      sorted[k] = BlendGroup<K>(dqs, ji + u * K, jw + u * K, blended[k].g0) &&
                  BlendGroup<K>(dqs, ji + (u + 4) * K, jw + (u + 4) * K, blended[k].g1);
    }
    for (size_t k = 0; k < steps; ++k, v += 8) {
      if (!sorted[k]) {  // some vertex's first weight is not its largest: the scalar kernel's step
        for (size_t l = 0; l < 8; ++l) redo(job, v + l);
        continue;
      }
      const HalfDq4& g0 = blended[k].g0;
      const HalfDq4& g1 = blended[k].g1;
      // Join the groups: real parts = low halves, dual parts = high halves.
      const Quat8 q{{_mm256_permute2f128_ps(g0.x, g1.x, 0x20), _mm256_permute2f128_ps(g0.y, g1.y, 0x20),
                     _mm256_permute2f128_ps(g0.z, g1.z, 0x20)},
                    _mm256_permute2f128_ps(g0.w, g1.w, 0x20)};
      const Quat8 e{{_mm256_permute2f128_ps(g0.x, g1.x, 0x31), _mm256_permute2f128_ps(g0.y, g1.y, 0x31),
                     _mm256_permute2f128_ps(g0.z, g1.z, 0x31)},
                    _mm256_permute2f128_ps(g0.w, g1.w, 0x31)};
      // Normalizing the blend by 1 / |real| makes the rotation and the translation quadratic in
      // it, so one scale s = 2 / |real|^2 at the end replaces the normalization (as in the scalar
      // kernel: v' = v + 2 q x (q x v + w v) + 2 (w_q e - w_e q + q x e) for the unit blend).
      const __m256 len2 = Fma(q.v.x, q.v.x, Fma(q.v.y, q.v.y, Fma(q.v.z, q.v.z, _mm256_mul_ps(q.w, q.w))));
      const __m256 ok = _mm256_cmp_ps(len2, _mm256_set1_ps(1e-20f), _CMP_GT_OQ);
      const __m256 s = _mm256_div_ps(_mm256_set1_ps(2.f), _mm256_max_ps(len2, _mm256_set1_ps(1e-20f)));
      const V3 p = Load3x8(ip + 3 * v);
      const V3 rot = RotationTerm(q, p);
      const V3 qe = Cross(q.v, e.v);
      const V3 t{_mm256_fnmadd_ps(e.w, q.v.x, Fma(q.w, e.v.x, qe.x)), _mm256_fnmadd_ps(e.w, q.v.y, Fma(q.w, e.v.y, qe.y)),
                 _mm256_fnmadd_ps(e.w, q.v.z, Fma(q.w, e.v.z, qe.z))};
      Store3x8(op + 3 * v, {Fma(s, _mm256_add_ps(rot.x, t.x), p.x), Fma(s, _mm256_add_ps(rot.y, t.y), p.y),
                            Fma(s, _mm256_add_ps(rot.z, t.z), p.z)});
      if (normals) {
        const V3 n = Load3x8(in_n + 3 * v);
        const V3 rn = RotationTerm(q, n);
        Store3x8(on + 3 * v, NormalizedOrZero({Fma(s, rn.x, n.x), Fma(s, rn.y, n.y), Fma(s, rn.z, n.z)}));
      }
      const int degenerate = ~_mm256_movemask_ps(ok) & 0xff;
      if (degenerate != 0) {
        for (int l = 0; l < 8; ++l) {
          if (degenerate & (1 << l)) redo(job, v + static_cast<size_t>(l));
        }
      }
    }
  }
  return v;
}

MOCAP_SIMD_TARGET uint16_t MaxIndexSimd(std::span<const uint16_t> values) {
  const uint16_t* p = values.data();
  const size_t n = values.size();
  __m256i m = _mm256_setzero_si256();
  size_t i = 0;
  for (; i + 16 <= n; i += 16) m = _mm256_max_epu16(m, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + i)));
  alignas(32) uint16_t lanes[16];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), m);
  uint16_t best = *std::max_element(lanes, lanes + 16);
  for (; i < n; ++i) best = std::max(best, p[i]);
  return best;
}

}  // namespace


bool SimdKernelsAvailable() {
  static const bool available = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return available;
}

#define MOCAP_DISPATCH_K(fn, ...)          \
  switch (job.influences_per_vertex) {      \
    case 1: return fn<1>(__VA_ARGS__);      \
    case 2: return fn<2>(__VA_ARGS__);      \
    case 3: return fn<3>(__VA_ARGS__);      \
    case 4: return fn<4>(__VA_ARGS__);      \
    case 5: return fn<5>(__VA_ARGS__);      \
    case 6: return fn<6>(__VA_ARGS__);      \
    case 7: return fn<7>(__VA_ARGS__);      \
    default: return fn<8>(__VA_ARGS__);     \
  }

// Fewer than 8 vertices: nothing for SIMD, and the palette may be empty (its data() null).
size_t LbsSimd(const LinearSkinningJob& job, size_t begin, size_t end) {
  if (end - begin < 8) return begin;
  MOCAP_DISPATCH_K(LbsSimdK, job, begin, end)
}

size_t DqsSimd(const DualQuatSkinningJob& job, size_t begin, size_t end, RedoVertexFn redo) {
  if (end - begin < 8) return begin;
  MOCAP_DISPATCH_K(DqsSimdK, job, begin, end, redo)
}
#undef MOCAP_DISPATCH_K

uint16_t MaxIndex(std::span<const uint16_t> v) {
  if (SimdKernelsAvailable()) return MaxIndexSimd(v);
  uint16_t best = 0;
  for (uint16_t x : v) best = std::max(best, x);
  return best;
}

#else  // no SIMD kernels in this build

bool SimdKernelsAvailable() { return false; }
size_t LbsSimd(const LinearSkinningJob&, size_t begin, size_t) { return begin; }
size_t DqsSimd(const DualQuatSkinningJob&, size_t begin, size_t, RedoVertexFn) { return begin; }
uint16_t MaxIndex(std::span<const uint16_t> v) {
  uint16_t best = 0;
  for (uint16_t x : v) best = std::max(best, x);
  return best;
}

#endif

}  // namespace mocap::skin::internal
