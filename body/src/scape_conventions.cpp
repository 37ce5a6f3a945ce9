// SPDX-License-Identifier: MIT
#include "mocap/body/scape_conventions.h"

#include <cmath>

namespace mocap::body {

Vec3 JointTwist(const Quat& rest_local_rotation, const Quat& local_rotation) {
  Quat relative = (rest_local_rotation.conjugate() * local_rotation).normalized();
  // q and -q are one rotation; w >= 0 picks the representative whose angle lies in [0, pi].
  if (relative.w() < 0) relative.coeffs() = -relative.coeffs();
  const Vec3 axis_sin = relative.vec();  // axis * sin(angle / 2)
  const double sin_half = axis_sin.norm();
  if (sin_half == 0) return Vec3::Zero();
  // atan2 keeps full precision for small angles, where acos(w) would not.
  const double angle = 2 * std::atan2(sin_half, relative.w());
  return axis_sin * (angle / sin_half);
}

TwistInput MakeTwistInput(const Vec3& twist1, const Vec3& twist2) {
  TwistInput input;
  input << twist1, twist2, 1.0;
  return input;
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
