// SPDX-License-Identifier: MIT
// SIMD kernels for LBS and single-phase DQS in structure-of-arrays vectors: one Highway source
// built for AVX-512 (16 vertices per step), AVX2 + FMA (8) and SSE4 (4), the best the CPU runs
// chosen at run time (the library itself is built for baseline x86-64). The scalar kernels in
// skinning_jobs.cpp handle the tail of each range, two-phase DQS, rigid and blended skinning,
// and every CPU without SSE4.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <new>
#include <span>
#include <string_view>
#include <vector>

#include "mocap/skin/skinning_jobs.h"
#include "mocap/skin/vector_math.h"

namespace mocap::skin::internal {

// Allocator for 64-byte (cache line) aligned palettes.
template <class T>
struct CacheLineAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  CacheLineAllocator() = default;
  template <class U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}
  T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, size_t) { ::operator delete(p, kAlign); }
  template <class U>
  bool operator==(const CacheLineAllocator<U>&) const { return true; }
};
template <class T>
using AlignedVector = std::vector<T, CacheLineAllocator<T>>;

inline bool IsCacheLineAligned(const void* p) { return reinterpret_cast<uintptr_t>(p) % 64 == 0; }

// The largest SIMD step (AVX-512: 16 vertices). The jobs cut their ranges at multiples of it, so
// each vertex takes the same path, SIMD or scalar, for any thread count and grain.
inline constexpr size_t kSimdBlock = 16;

// True when this build has the SIMD kernels and the CPU runs them (and ForceSimdTarget did not
// pin the scalar kernels).
bool SimdKernelsAvailable();

// The target kAuto runs: "avx3", "avx2", "sse4" or "scalar".
std::string_view SimdKernelName();

// Skin vertices [begin, begin + S * floor((end - begin) / S)) of a validated job, S the
// dispatched target's step (4, 8 or 16 vertices), and return the first vertex left for the
// scalar path (callers pass a multiple-of-kSimdBlock `begin`). Call only when
// SimdKernelsAvailable(). The DQS kernel (single-phase only) hands back through `redo`, once
// per vertex, the vertices whose blended real part vanishes (exactly antipodal, equal weights)
// and every vertex of a group of 4 (8 on AVX-512; aligned to a multiple of that) where some
// vertex's first weight is not its largest (weights from ToFixed are sorted; unsorted ones run at scalar
// speed).
size_t LbsSimd(const LinearSkinningJob& job, size_t begin, size_t end);

using RedoVertexFn = void (*)(const DualQuatSkinningJob& job, size_t vertex);
size_t DqsSimd(const DualQuatSkinningJob& job, size_t begin, size_t end, RedoVertexFn redo);

// Largest value in `v` (0 when empty), vectorized where available: the jobs check every joint
// index on each Run and this keeps that pass at memory speed.
uint16_t MaxIndex(std::span<const uint16_t> v);

// SinCos (vector_math.h): |x| up to this runs Highway's polynomials (their documented range).
inline constexpr double kSinCosRange = 39000.0;
// Doubles per vector of the widest target (AVX-512).
inline constexpr size_t kSinCosMaxLanes = 8;
inline void SinCosScalar(std::span<const double> x, double* s, double* c) {
  for (size_t i = 0; i < x.size(); ++i) {
    s[i] = std::sin(x[i]);
    c[i] = std::cos(x[i]);
  }
}
inline void InverseSqrtScalar(std::span<const double> x, double* out) {
  for (size_t i = 0; i < x.size(); ++i) out[i] = 1.0 / std::sqrt(x[i]);
}

}  // namespace mocap::skin::internal
