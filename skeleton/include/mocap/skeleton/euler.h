// SPDX-License-Identifier: MIT
// Euler (Tait-Bryan) angles <-> rotation matrix / quaternion for all six orders.
//
// Naming (see conventions.h): the order the axes are APPLIED to a column vector.
//   kXYZ: R = Rz * Ry * Rx      kXZY: R = Ry * Rz * Rx
//   kYXZ: R = Rz * Rx * Ry      kYZX: R = Rx * Rz * Ry
//   kZXY: R = Ry * Rx * Rz      kZYX: R = Rx * Ry * Rz
// Angles are always given per axis: angles_rad = (angle about x, angle about y, angle about z).
// A BVH channel list "Zrotation Xrotation Yrotation" is R = Rz * Rx * Ry, i.e. kYXZ.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "mocap/skeleton/conventions.h"

namespace mocap {

enum class EulerOrder : unsigned char { kXYZ, kXZY, kYXZ, kYZX, kZXY, kZYX };
inline constexpr std::array<EulerOrder, 6> kAllEulerOrders = {
    EulerOrder::kXYZ, EulerOrder::kXZY, EulerOrder::kYXZ, EulerOrder::kYZX, EulerOrder::kZXY, EulerOrder::kZYX};

// Axis indices (0 = x, 1 = y, 2 = z) in application order: kYXZ -> {1, 0, 2}.
std::array<int, 3> EulerAxes(EulerOrder order);
// The order whose application sequence is (first, second, third); nullopt if not a permutation.
std::optional<EulerOrder> EulerOrderFromAxes(int first, int second, int third);
// "XYZ" etc. (application order); parsing is case-insensitive.
const char* EulerOrderName(EulerOrder order);
std::optional<EulerOrder> ParseEulerOrder(std::string_view name);

// Elementary rotation about axis (0, 1, 2) by angle_rad.
Mat3 AxisRotation(int axis, double angle_rad);

Mat3 MatrixFromEuler(const Vec3& angles_rad, EulerOrder order);
Quat QuatFromEuler(const Vec3& angles_rad, EulerOrder order);

// Decomposes a rotation matrix. The middle angle lies in [-pi/2, pi/2], the others in
// (-pi, pi]. At gimbal lock (|middle| = 90 degrees) the third-applied angle is set to 0 and the
// first takes the whole remaining rotation, so the result is always finite and exact.
Vec3 EulerFromMatrix(const Mat3& m, EulerOrder order);
Vec3 EulerFromQuat(const Quat& q, EulerOrder order);

// Of all Euler triples that produce `m` in `order` (the two Tait-Bryan branches plus any
// multiple of 2*pi per angle, and at gimbal lock the whole family), returns the one closest
// to `previous_rad` (Euclidean in angle space). Used for continuity along a track.
Vec3 EulerFromMatrixNear(const Mat3& m, EulerOrder order, const Vec3& previous_rad);

// Middle-angle margin to gimbal lock in radians: pi/2 - |middle angle| (>= 0).
double GimbalMargin(const Mat3& m, EulerOrder order);

// The order whose middle angle stays farthest from gimbal lock over a track: the one that
// maximizes the smallest GimbalMargin of rotation_at(f) (a Mat3) for f in [0, count).
// `preferred` is tried first and kept on ties (within 1e-12 rad), then the others in
// kAllEulerOrders order; with no frames, `preferred`.
template <class RotationAt>
EulerOrder GimbalSafestOrder(int64_t count, const RotationAt& rotation_at, EulerOrder preferred) {
  EulerOrder best = preferred;
  double best_margin = -1.0;
  const auto consider = [&](EulerOrder order) {
    double margin = kPi;
    for (int64_t f = 0; f < count && margin > best_margin; ++f) margin = std::min(margin, GimbalMargin(rotation_at(f), order));
    if (margin > best_margin + 1e-12) {
      best_margin = margin;
      best = order;
    }
  };
  consider(preferred);
  for (EulerOrder order : kAllEulerOrders) {
    if (order != preferred) consider(order);
  }
  return best;
}

}  // namespace mocap
