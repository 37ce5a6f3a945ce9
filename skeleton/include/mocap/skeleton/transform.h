// SPDX-License-Identifier: MIT
// A joint's local transform: parent_from_joint = T(translation) * R(rotation) * S(scale).
#pragma once

#include "mocap/skeleton/conventions.h"

namespace mocap {

struct Transform {
  Vec3 translation = Vec3::Zero();   // file units
  Quat rotation = QuatIdentity();    // unit quaternion
  Vec3 scale = Vec3::Ones();         // per-axis, 1 = none

  static Transform Identity() { return {}; }
  Mat4 ToMatrix() const;
};

// Keeps q in the hemisphere of `reference` (returns q or -q).
inline Quat SameHemisphere(const Quat& q, const Quat& reference) {
  return q.coeffs().dot(reference.coeffs()) < 0 ? Quat(-q.coeffs()) : q;
}

// Geodesic angle between two rotations in radians, in [0, pi]; q and -q are equal.
double RotationAngle(const Quat& a, const Quat& b);

}  // namespace mocap
