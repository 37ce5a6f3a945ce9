// SPDX-License-Identifier: MIT
// AVX2 + FMA kernels for LBS and single-phase DQS, 8 vertices per step in structure-of-arrays
// registers. Selected at run time (the library itself is built for baseline x86-64); the
// scalar kernels in skinning_jobs.cpp handle the tail of each range, two-phase DQS, rigid and
// blended skinning, and every CPU without AVX2.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <span>
#include <vector>

#include "mocap/skin/skinning_jobs.h"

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

// True when this build has the SIMD kernels and the CPU runs them (checked once).
bool SimdKernelsAvailable();

// Skin vertices [begin, begin + 8 * floor((end - begin) / 8)) of a validated job and return
// the first vertex left for the scalar path (callers pass a multiple-of-8 `begin`). Call only when SimdKernelsAvailable(). The DQS
// kernel (single-phase only) hands back through `redo`, once per vertex, the vertices whose
// blended real part vanishes (exactly antipodal, equal weights) and every vertex of a step
// of 8 where some vertex's first weight is not its largest (weights from ToFixed are sorted;
// unsorted ones run at scalar speed).
size_t LbsSimd(const LinearSkinningJob& job, size_t begin, size_t end);

using RedoVertexFn = void (*)(const DualQuatSkinningJob& job, size_t vertex);
size_t DqsSimd(const DualQuatSkinningJob& job, size_t begin, size_t end, RedoVertexFn redo);

// Largest value in `v` (0 when empty), vectorized where available: the jobs check every joint
// index on each Run and this keeps that pass at memory speed.
uint16_t MaxIndex(std::span<const uint16_t> v);

}  // namespace mocap::skin::internal
