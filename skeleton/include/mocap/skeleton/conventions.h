// SPDX-License-Identifier: MIT
// The one place where mocapkit's numeric conventions are written down. Every rule here is
// checked by tests/skeleton/conventions_test.cpp.
//
//  - Units: the canonical model keeps lengths in the SOURCE file's units (BVH/ASF values as
//    written, glTF metres) and records them in Skeleton::coords (metres per unit, 0 when the
//    file does not say, and where that came from); conversion is explicit
//    (coordinate_system.h: ChangeCoordinates). Angles are radians everywhere outside document
//    types (fields ending `_deg` exist only in documents). Times are double seconds.
//  - Axes: a motion keeps its source's axes too; Skeleton::coords.axes says what they are (up,
//    forward, handedness; glTF's +Y up, +Z forward, right-handed when the file does not say).
//    Writers of fixed-axis formats (glTF) convert exactly; coordinate_system.h has the rules.
//  - Matrices: column vectors (v' = M v), Eigen column-major storage. Transforms are named
//    `a_from_b`: world_from_joint = world_from_parent * parent_from_joint.
//  - Quaternions: Hamilton, unit length, stored x, y, z, w (Eigen::Quaterniond::coeffs()
//    order, glTF order). Build them only through the named factories below; never through
//    Eigen's (w, x, y, z) constructor across a module boundary. q and -q are the same rotation;
//    tracks keep neighbouring keys in one hemisphere (dot >= 0), w is not forced positive.
//  - Euler: named by the order in which the axes are APPLIED to a column vector (extrinsic
//    naming, as FBX/ufbx): kXYZ means v' = Rz * Ry * Rx * v. Angles are passed per axis
//    (x, y, z), never in application order, so the same triple means the same thing for every
//    order. See euler.h.
//  - Local transform of a joint: parent_from_joint = T(translation) * R(rotation) * S(scale).
#pragma once

#include <Eigen/Geometry>

namespace mocap {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Quat = Eigen::Quaterniond;  // coeffs() = (x, y, z, w)

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;

// Named quaternion factories: the only sanctioned way to build a Quat from four numbers.
inline Quat QuatFromXYZW(double x, double y, double z, double w) {
  Quat q;
  q.coeffs() << x, y, z, w;
  return q;
}
inline Quat QuatFromWXYZ(double w, double x, double y, double z) { return QuatFromXYZW(x, y, z, w); }
inline Quat QuatIdentity() { return QuatFromXYZW(0, 0, 0, 1); }

}  // namespace mocap
