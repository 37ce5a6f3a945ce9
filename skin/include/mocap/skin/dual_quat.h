// SPDX-License-Identifier: MIT
// Unit dual quaternion in float for the DQS kernel: real part = rotation q0, dual part
// q_eps = 0.5 * t * q0 (t the translation as a pure quaternion). Both stored x, y, z, w.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mocap::skin {

struct DualQuatf {
  Eigen::Vector4f real = Eigen::Vector4f(0.f, 0.f, 0.f, 1.f);  // x, y, z, w
  Eigen::Vector4f dual = Eigen::Vector4f::Zero();              // x, y, z, w

  // v' = R v + t from a unit rotation and a translation (double in, float out).
  static DualQuatf FromRotationTranslation(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation);
};

// Same in double precision (tests, reference implementations).
struct DualQuatd {
  Eigen::Vector4d real = Eigen::Vector4d(0.0, 0.0, 0.0, 1.0);
  Eigen::Vector4d dual = Eigen::Vector4d::Zero();
  static DualQuatd FromRotationTranslation(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation);
};

}  // namespace mocap::skin
