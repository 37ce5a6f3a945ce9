// SPDX-License-Identifier: MIT
#include "mocap/body/scape_conventions.h"

#include <cmath>

namespace mocap::body {

Vec3 JointTwist(const Quat& rest_relative_rotation, const Quat& relative_rotation) {
  Quat relative = (rest_relative_rotation.conjugate() * relative_rotation).normalized();
  // q and -q are one rotation; w >= 0 picks the representative whose angle lies in [0, pi].
  if (relative.w() < 0) relative.coeffs() = -relative.coeffs();
  const Vec3 axis_sin = relative.vec();  // axis * sin(angle / 2)
  const double sin_half = axis_sin.norm();
  if (sin_half == 0) return Vec3::Zero();
  // atan2 keeps full precision for small angles, where acos(w) would not.
  const double angle = 2 * std::atan2(sin_half, relative.w());
  return axis_sin * (angle / sin_half);
}

Vec3 RegressionTwist(const Mat3& rest_reference, const Mat3& rest_joint, const Mat3& reference, const Mat3& joint) {
  return JointTwist(Quat(rest_reference.transpose() * rest_joint), Quat(reference.transpose() * joint));
}

std::vector<int32_t> TwistReferences(std::span<const int32_t> parents, std::span<const uint8_t> is_driving) {
  std::vector<int32_t> reference(parents.size(), -1);
  for (size_t j = 0; j < parents.size(); ++j) {
    const int32_t p = parents[j];
    if (p >= 0) reference[j] = is_driving[static_cast<size_t>(p)] ? p : reference[static_cast<size_t>(p)];
  }
  return reference;
}

TwistInput MakeTwistInput(const Vec3& twist1, const Vec3& twist2) {
  TwistInput input;
  input << twist1, twist2, 1.0;
  return input;
}

std::vector<Mat3> WorldRotations(std::span<const int32_t> parents, std::span<const Quat> local_rotations) {
  std::vector<Mat3> world(parents.size());
  for (size_t j = 0; j < parents.size(); ++j) {
    const Mat3 local = local_rotations[j].normalized().toRotationMatrix();
    world[j] = parents[j] < 0 ? local : Mat3(world[static_cast<size_t>(parents[j])] * local);
  }
  return world;
}

TwistInput PartTwistInput(const std::array<int32_t, 2>& regression, std::span<const int32_t> references,
                          std::span<const Mat3> rest_world, std::span<const Mat3> world) {
  Vec3 twist[2] = {Vec3::Zero(), Vec3::Zero()};
  for (int i = 0; i < 2; ++i) {
    const int32_t j = regression[static_cast<size_t>(i)];
    if (j < 0) continue;
    const int32_t a = references[static_cast<size_t>(j)];
    const Mat3 identity = Mat3::Identity();
    twist[i] = RegressionTwist(a < 0 ? identity : rest_world[static_cast<size_t>(a)], rest_world[static_cast<size_t>(j)],
                               a < 0 ? identity : world[static_cast<size_t>(a)], world[static_cast<size_t>(j)]);
  }
  return MakeTwistInput(twist[0], twist[1]);
}

Mat3 PoseDeformation(std::span<const double> coefficients, const TwistInput& input) {
  Mat3 q;
  for (int entry = 0; entry < kScapeMatrixEntries; ++entry) {
    const Eigen::Map<const TwistInput> a(coefficients.data() + kScapeTwistInputs * entry);
    q(entry / 3, entry % 3) = a.dot(input);
  }
  return q;
}

Mat3 ShapeDeformation(std::span<const double> mean, std::span<const double> components, size_t triangle_count,
                      size_t triangle, std::span<const double> beta) {
  const size_t stride = kScapeMatrixEntries * triangle_count;  // one component
  const size_t first = kScapeMatrixEntries * triangle;
  Mat3 s;
  for (int entry = 0; entry < kScapeMatrixEntries; ++entry) {
    double value = mean[first + entry];
    for (size_t i = 0; i < beta.size(); ++i) value += beta[i] * components[i * stride + first + entry];
    s(entry / 3, entry % 3) = value;
  }
  return s;
}

std::array<Vec3, 2> TemplateEdges(std::span<const double> positions, std::span<const uint32_t> triangles, size_t k) {
  auto corner = [&](int c) {
    const size_t v = triangles[3 * k + static_cast<size_t>(c)];
    return Vec3(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
  };
  const Vec3 first = corner(0);
  return {corner(1) - first, corner(2) - first};
}

}  // namespace mocap::body
