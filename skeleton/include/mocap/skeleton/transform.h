// SPDX-License-Identifier: MIT
// A joint's local transform: parent_from_joint = T(translation) * R(rotation) * S(scale).
#pragma once

#include <cstdint>

#include "mocap/skeleton/conventions.h"

namespace mocap {

struct Transform {
  Vec3 translation = Vec3::Zero();   // file units
  Quat rotation = QuatIdentity();    // unit quaternion
  Vec3 scale = Vec3::Ones();         // per-axis, 1 = none

  static Transform Identity() { return {}; }
  Mat4 ToMatrix() const;
};

// How well DecomposeTrs's TRS reproduces the matrix.
enum class TrsFit : uint8_t {
  kExact,      // the normalized block is orthonormal within the tolerance: m = T * R * S up to it
  kShear,      // not a TRS: the rotation is the nearest one (SVD), the shear is lost
  kZeroScale,  // a column of the 3x3 block shorter than 1e-12: rotation identity, scale as measured
};

// The TRS of an affine matrix (its last row is not read), as three.js's Matrix4.decompose:
// translation = last column; scale = the lengths of the 3x3 block's columns, x negated when the
// block reflects (determinant < 0); rotation = the block with its columns divided by the scale.
// When that is not orthonormal within `orthogonality_tolerance` (largest |R^T R - I| entry),
// the rotation is the nearest rotation instead (kShear); an infinite tolerance keeps the
// normalized block as it is (three.js does not orthogonalize).
TrsFit DecomposeTrs(const Mat4& m, double orthogonality_tolerance, Transform& out);

// Keeps q in the hemisphere of `reference` (returns q or -q).
inline Quat SameHemisphere(const Quat& q, const Quat& reference) {
  return q.coeffs().dot(reference.coeffs()) < 0 ? Quat(-q.coeffs()) : q;
}

// Geodesic angle between two rotations in radians, in [0, pi]; q and -q are equal.
double RotationAngle(const Quat& a, const Quat& b);

}  // namespace mocap
