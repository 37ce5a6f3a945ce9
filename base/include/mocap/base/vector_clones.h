// SPDX-License-Identifier: MIT
// Run-time choice of the widest vector unit for a plain loop the compiler vectorizes itself.
#pragma once

#include <cstddef>  // defines __GLIBC__ (through <features.h>) where glibc is the C library

// MOCAP_VECTOR_CLONES before a function's definition compiles it three times (x86-64 baseline,
// AVX2 + FMA as x86-64-v3, AVX-512 as x86-64-v4) and picks the one the CPU runs once, at load
// time (GCC's target_clones, an ifunc; nothing elsewhere). For loops of independent IEEE
// operations with no intrinsics: the same source, so no second kernel to keep in step, and the
// same results bit for bit on every width as long as nothing is contracted into a fused
// multiply-add. A file that uses it must therefore be compiled with -ffp-contract=off (the
// baseline has no FMA; the wider clones would otherwise fuse and round differently). Where
// the work is a kernel of its own (skinning, sin/cos), Highway's dispatch is used instead.
//
// The BVH canonical conversion's composition loops (frames of 16 through four quaternion
// arrays) ran 0.52 ms of CMU 01_01's 1.1 ms conversion in SSE2; the AVX-512 clone saves about
// 0.15 ms of it on one thread (2-core Zen 5 VM).
// GCC 12 on (the x86-64-v3/v4 names), glibc (the ifunc that picks a clone; not musl).
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 12 && defined(__x86_64__) && defined(__linux__) && \
    defined(__GLIBC__) && !defined(MOCAP_NO_VECTOR_CLONES)
#define MOCAP_VECTOR_CLONES __attribute__((target_clones("default", "arch=x86-64-v3", "arch=x86-64-v4")))
#else
#define MOCAP_VECTOR_CLONES
#endif
