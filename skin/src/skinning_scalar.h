// SPDX-License-Identifier: MIT
// The scalar skinning kernel pieces (private): stream checks, and LBS blending and transforms
// templated on the scalar type (float for the jobs in skinning_jobs.cpp, double for Skinner's
// double_precision path in skinning_double.cpp).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "mocap/skin/skinning_jobs.h"
#include "skinning_simd.h"

namespace mocap::skin::internal {

using V4 = Eigen::Vector4f;
template <class T>
using V4T = Eigen::Matrix<T, 4, 1>;

template <class T>
inline Eigen::Map<const V4T<T>, Eigen::Aligned16> Col(const Eigen::Matrix<T, 4, 4>& m, int c) {
  return Eigen::Map<const V4T<T>, Eigen::Aligned16>(m.data() + 4 * c);
}

inline V4 Load3(const float* p) { return V4(p[0], p[1], p[2], 0.f); }
template <class V>
inline void Store3(float* p, const V& v) {
  p[0] = static_cast<float>(v[0]);
  p[1] = static_cast<float>(v[1]);
  p[2] = static_cast<float>(v[2]);
}
// Float: times the reciprocal square root (as the SIMD kernels do). Double: divided by the
// norm of the 3-vector (the reference-grade path keeps its exact rounding).
inline V4 NormalizedOrZero(const V4& n) {
  const float len2 = n.squaredNorm();
  return len2 > 0.f ? V4(n * (1.f / std::sqrt(len2))) : V4::Zero();
}
inline Eigen::Vector4d NormalizedOrZero(const Eigen::Vector4d& n) {
  const Eigen::Vector3d n3 = n.head<3>();
  const double len = n3.norm();
  return len > 0 ? Eigen::Vector4d(n3.x() / len, n3.y() / len, n3.z() / len, 0) : Eigen::Vector4d::Zero();
}

// Sizes shared by all jobs.
inline bool StreamsOk(size_t vertices, std::span<const float> in_p, std::span<float> out_p, std::span<const float> in_n,
               std::span<float> out_n) {
  if (in_p.size() != vertices * 3 || out_p.size() != in_p.size()) return false;
  if (in_n.empty() != out_n.empty()) return false;
  if (!in_n.empty() && (in_n.size() != in_p.size() || out_n.size() != in_p.size())) return false;
  return true;
}

inline bool InfluencesOk(int k, std::span<const uint16_t> joints, std::span<const float> weights, size_t vertices,
                  size_t joint_count) {
  if (k < 1 || k > kMaxInfluences) return false;
  if (joints.size() != vertices * static_cast<size_t>(k) || weights.size() != joints.size()) return false;
  return joints.empty() || internal::MaxIndex(joints) < joint_count;
}

inline size_t VertexCount(std::span<const float> in_p) { return in_p.size() / 3; }

// ---- LBS ----------------------------------------------------------------------------------
// The blended matrix's columns; T = float for the jobs, double for Skinner's reference path.
template <class T>
struct BlendedT {
  V4T<T> c0, c1, c2, c3;
};
using Blended = BlendedT<float>;

// sum_i w_i M_{j_i}. kSkipZeroWeights (the double path) sums from zero over the non-zero
// weights only, so that a joint weighted 0 contributes nothing even when its matrix is not
// finite; the float kernels blend every influence, branch-free.
template <int K, class T = float, bool kSkipZeroWeights = false>
inline BlendedT<T> BlendMatrices(const Eigen::Matrix<T, 4, 4>* mats, const uint16_t* ji, const float* jw) {
  if constexpr (kSkipZeroWeights) {
    BlendedT<T> b{V4T<T>::Zero(), V4T<T>::Zero(), V4T<T>::Zero(), V4T<T>::Zero()};
    for (int i = 0; i < K; ++i) {
      if (jw[i] == 0.f) continue;
      const Eigen::Matrix<T, 4, 4>& m = mats[ji[i]];
      const T w = static_cast<T>(jw[i]);
      b.c0 += Col(m, 0) * w;
      b.c1 += Col(m, 1) * w;
      b.c2 += Col(m, 2) * w;
      b.c3 += Col(m, 3) * w;
    }
    return b;
  } else {
    const Eigen::Matrix<T, 4, 4>& m0 = mats[ji[0]];
    const T w0 = jw[0];
    BlendedT<T> b{Col(m0, 0) * w0, Col(m0, 1) * w0, Col(m0, 2) * w0, Col(m0, 3) * w0};
    for (int i = 1; i < K; ++i) {
      const Eigen::Matrix<T, 4, 4>& m = mats[ji[i]];
      const T w = jw[i];
      b.c0 += Col(m, 0) * w;
      b.c1 += Col(m, 1) * w;
      b.c2 += Col(m, 2) * w;
      b.c3 += Col(m, 3) * w;
    }
    return b;
  }
}

template <class T>
inline V4T<T> TransformPoint(const BlendedT<T>& b, const float* p) {
  return b.c0 * static_cast<T>(p[0]) + b.c1 * static_cast<T>(p[1]) + b.c2 * static_cast<T>(p[2]) + b.c3;
}
template <class T>
inline void Cross3(const V4T<T>& a, const V4T<T>& b, T* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}
// Cofactor matrix columns: c1 x c2, c2 x c0, c0 x c1 (= det * inverse transpose).
template <class T>
inline V4T<T> CofactorTimes(const V4T<T>& c0, const V4T<T>& c1, const V4T<T>& c2, const float* nf) {
  T x[3], y[3], z[3];
  Cross3(c1, c2, x);
  Cross3(c2, c0, y);
  Cross3(c0, c1, z);
  const T n[3] = {static_cast<T>(nf[0]), static_cast<T>(nf[1]), static_cast<T>(nf[2])};
  return V4T<T>(x[0] * n[0] + y[0] * n[1] + z[0] * n[2], x[1] * n[0] + y[1] * n[1] + z[1] * n[2],
                x[2] * n[0] + y[2] * n[1] + z[2] * n[2], T(0));
}
template <class T>
inline V4T<T> TransformNormal(const BlendedT<T>& b, const float* n) {
  return NormalizedOrZero(CofactorTimes(b.c0, b.c1, b.c2, n));
}

}  // namespace mocap::skin::internal
