// SPDX-License-Identifier: MIT
#include "mocap/skeleton/euler.h"

#include <algorithm>
#include <cctype>
#include <cmath>

namespace mocap {
namespace {

constexpr std::array<std::array<int, 3>, 6> kAxes = {{
    {0, 1, 2},  // kXYZ
    {0, 2, 1},  // kXZY
    {1, 0, 2},  // kYXZ
    {1, 2, 0},  // kYZX
    {2, 0, 1},  // kZXY
    {2, 1, 0},  // kZYX
}};

// +1 when (i, j, k) is a cyclic (even) permutation of (x, y, z).
int Parity(EulerOrder order) {
  const auto& a = kAxes[static_cast<int>(order)];
  return ((a[1] - a[0] + 3) % 3 == 1) ? 1 : -1;
}

// Angle of a matrix that is a pure rotation about `axis`.
double AngleAbout(const Mat3& m, int axis) {
  const int i1 = (axis + 1) % 3;
  const int i2 = (axis + 2) % 3;
  return std::atan2(m(i2, i1) - m(i1, i2), m(i1, i1) + m(i2, i2));
}

// Given the second and third angles, the first is determined by the residual rotation.
double FirstFromResidual(const Mat3& m, EulerOrder order, double b, double c) {
  const auto& ax = kAxes[static_cast<int>(order)];
  const Mat3 residual = (AxisRotation(ax[2], c) * AxisRotation(ax[1], b)).transpose() * m;
  return AngleAbout(residual, ax[0]);
}

double Unwrap(double angle, double reference) {
  const double k = std::round((reference - angle) / (2.0 * kPi));
  return angle + k * 2.0 * kPi;
}

}  // namespace

std::array<int, 3> EulerAxes(EulerOrder order) { return kAxes[static_cast<int>(order)]; }

std::optional<EulerOrder> EulerOrderFromAxes(int first, int second, int third) {
  for (int o = 0; o < 6; ++o) {
    if (kAxes[o][0] == first && kAxes[o][1] == second && kAxes[o][2] == third) return static_cast<EulerOrder>(o);
  }
  return std::nullopt;
}

const char* EulerOrderName(EulerOrder order) {
  static constexpr const char* kNames[] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};
  return kNames[static_cast<int>(order)];
}

std::optional<EulerOrder> ParseEulerOrder(std::string_view name) {
  if (name.size() != 3) return std::nullopt;
  int axes[3];
  for (int i = 0; i < 3; ++i) {
    const char ch = static_cast<char>(std::toupper(static_cast<unsigned char>(name[static_cast<size_t>(i)])));
    if (ch < 'X' || ch > 'Z') return std::nullopt;
    axes[i] = ch - 'X';
  }
  return EulerOrderFromAxes(axes[0], axes[1], axes[2]);
}

Mat3 AxisRotation(int axis, double angle_rad) {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  Mat3 m = Mat3::Identity();
  const int i1 = (axis + 1) % 3;
  const int i2 = (axis + 2) % 3;
  m(i1, i1) = c;
  m(i1, i2) = -s;
  m(i2, i1) = s;
  m(i2, i2) = c;
  return m;
}

Mat3 MatrixFromEuler(const Vec3& angles_rad, EulerOrder order) {
  const auto& ax = kAxes[static_cast<int>(order)];
  return AxisRotation(ax[2], angles_rad[ax[2]]) * AxisRotation(ax[1], angles_rad[ax[1]]) *
         AxisRotation(ax[0], angles_rad[ax[0]]);
}

Quat QuatFromEuler(const Vec3& angles_rad, EulerOrder order) {
  const auto& ax = kAxes[static_cast<int>(order)];
  Quat q = QuatIdentity();
  for (int n = 0; n < 3; ++n) {
    const int axis = ax[n];
    const double half = 0.5 * angles_rad[axis];
    Vec3 v = Vec3::Zero();
    v[axis] = std::sin(half);
    const Quat qa = QuatFromXYZW(v.x(), v.y(), v.z(), std::cos(half));
    q = qa * q;  // applied after what is already in q
  }
  return q;
}

Vec3 EulerFromMatrix(const Mat3& m, EulerOrder order) {
  const auto& ax = kAxes[static_cast<int>(order)];
  const int i = ax[0], j = ax[1], k = ax[2];
  const double s = Parity(order);
  const double cb = std::hypot(m(i, i), m(j, i));
  const double b = std::atan2(-s * m(k, i), cb);
  const double c = cb > 1e-12 ? std::atan2(s * m(j, i), m(i, i)) : 0.0;
  const double a = FirstFromResidual(m, order, b, c);
  Vec3 out;
  out[i] = a;
  out[j] = b;
  out[k] = c;
  return out;
}

Vec3 EulerFromQuat(const Quat& q, EulerOrder order) { return EulerFromMatrix(q.normalized().toRotationMatrix(), order); }

Vec3 EulerFromMatrixNear(const Mat3& m, EulerOrder order, const Vec3& previous_rad) {
  const auto& ax = kAxes[static_cast<int>(order)];
  const int i = ax[0], j = ax[1], k = ax[2];
  const Vec3 base = EulerFromMatrix(m, order);
  const double margin = GimbalMargin(m, order);

  auto make = [&](double b, double c) {
    Vec3 e;
    e[j] = Unwrap(b, previous_rad[j]);
    e[k] = Unwrap(c, previous_rad[k]);
    e[i] = Unwrap(FirstFromResidual(m, order, e[j], e[k]), previous_rad[i]);
    return e;
  };
  Vec3 best;
  if (margin < 1e-7) {
    // Gimbal lock: only a combination of the first and third angle is defined. Keep the third
    // where it was and let the first take the rest.
    best = make(base[j], previous_rad[k]);
    const Vec3 alt = make(kPi - base[j], previous_rad[k]);
    if ((alt - previous_rad).squaredNorm() < (best - previous_rad).squaredNorm()) best = alt;
    return best;
  }
  best = make(base[j], base[k]);
  const Vec3 alt = make(kPi - base[j], base[k] + kPi);
  if ((alt - previous_rad).squaredNorm() < (best - previous_rad).squaredNorm()) best = alt;
  return best;
}

double GimbalMargin(const Mat3& m, EulerOrder order) {
  const auto& ax = kAxes[static_cast<int>(order)];
  const double cb = std::hypot(m(ax[0], ax[0]), m(ax[1], ax[0]));
  const double sb = std::abs(m(ax[2], ax[0]));
  return std::atan2(cb, sb);  // pi/2 - |b|
}

}  // namespace mocap
