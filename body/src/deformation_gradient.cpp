// SPDX-License-Identifier: MIT
#include "mocap/body/deformation_gradient.h"

#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/LU>

namespace mocap::body {

Eigen::Matrix3d TriangleFrame(std::span<const float> positions, std::span<const uint32_t> triangles, size_t t) {
  auto vertex = [&](size_t corner) {
    const size_t v = triangles[3 * t + corner];
    return Eigen::Vector3d(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
  };
  const Eigen::Vector3d v1 = vertex(0);
  const Eigen::Vector3d e1 = vertex(1) - v1;
  const Eigen::Vector3d e2 = vertex(2) - v1;
  const Eigen::Vector3d cross = e1.cross(e2);
  const double length = cross.norm();
  Eigen::Matrix3d frame;
  frame.col(0) = e1;
  frame.col(1) = e2;
  frame.col(2) = length > 0 ? Eigen::Vector3d(cross / std::sqrt(length)) : Eigen::Vector3d::Zero();
  return frame;
}

DeformationGradients ComputeDeformationGradients(std::span<const float> rest, std::span<const float> deformed,
                                                 std::span<const uint32_t> triangles) {
  DeformationGradients out;
  const size_t count = triangles.size() / 3;
  out.gradients.resize(count, Eigen::Matrix3d::Identity());
  for (size_t t = 0; t < count; ++t) {
    const Eigen::FullPivLU<Eigen::Matrix3d> rest_frame(TriangleFrame(rest, triangles, t));
    if (!rest_frame.isInvertible()) {
      out.degenerate.push_back(static_cast<uint32_t>(t));
      continue;
    }
    out.gradients[t] = TriangleFrame(deformed, triangles, t) * rest_frame.inverse();
  }
  return out;
}

}  // namespace mocap::body
