// SPDX-License-Identifier: MIT
// Vectorized elementary functions for whole arrays, on the SIMD target the skinning kernels run
// (simd_targets.h: AVX-512, AVX2 + FMA or SSE4, chosen at run time; scalar elsewhere). Here
// because the library holds the project's SIMD kernels and their dispatch; the formats' Euler
// conversions call it for every angle of a clip.
#pragma once

#include <span>

namespace mocap::skin {

// s[i] = sin(x[i]), c[i] = cos(x[i]) (radians). For |x| <= 39000, Highway's polynomials: within
// 3 ulp of the correctly rounded values (Highway's documented bound); beyond, and for values that
// are not finite, std::sin and std::cos. Each result depends on its x alone, not on its place in
// the array or the array's length, so callers may split an array freely (threads, chunks).
// `s` and `c` hold x.size() values each and may not overlap `x`.
void SinCos(std::span<const double> x, double* s, double* c);

// out[i] = 1 / sqrt(x[i]), bit for bit the scalar expression's (the vector square root and
// division are correctly rounded, as the scalar ones are): a batch of quaternion norms
// without a square root and a division in turn per quaternion. `out` holds x.size() values and
// may be `x` itself.
void InverseSqrt(std::span<const double> x, double* out);

}  // namespace mocap::skin
