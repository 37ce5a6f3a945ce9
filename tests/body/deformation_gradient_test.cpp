// SPDX-License-Identifier: MIT
// Deformation gradients: an affine map of a mesh is recovered exactly on every triangle, a
// rigid motion gives its rotation, degenerate rest triangles are reported.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <vector>

#include "mocap/body/deformation_gradient.h"

namespace mocap::body {
namespace {

// A tetrahedron's surface: four non-degenerate triangles in general position.
const std::vector<float> kRest = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0.2f, 0.3f, 1};
const std::vector<uint32_t> kTriangles = {0, 1, 2, 0, 1, 3, 1, 2, 3, 0, 2, 3};

std::vector<float> Apply(const Eigen::Matrix3d& a, const Eigen::Vector3d& b) {
  std::vector<float> out;
  for (size_t v = 0; v < kRest.size() / 3; ++v) {
    const Eigen::Vector3d p = a * Eigen::Vector3d(kRest[3 * v], kRest[3 * v + 1], kRest[3 * v + 2]) + b;
    for (int k = 0; k < 3; ++k) out.push_back(static_cast<float>(p[k]));
  }
  return out;
}

TEST(DeformationGradients, RigidMotionGivesItsRotation) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const DeformationGradients g = ComputeDeformationGradients(kRest, Apply(r, Eigen::Vector3d(4, -1, 2)), kTriangles);
  ASSERT_EQ(g.gradients.size(), 4u);
  EXPECT_TRUE(g.degenerate.empty());
  for (const Eigen::Matrix3d& t : g.gradients) EXPECT_LE((t - r).norm(), 1e-5);
}

TEST(DeformationGradients, MapsRestEdgesOntoDeformedEdges) {
  Eigen::Matrix3d a;
  a << 1.5, 0.2, 0, -0.1, 0.8, 0.3, 0, 0.4, 1.2;
  const std::vector<float> deformed = Apply(a, Eigen::Vector3d::Zero());
  const DeformationGradients g = ComputeDeformationGradients(kRest, deformed, kTriangles);
  for (size_t t = 0; t < g.gradients.size(); ++t) {
    const Eigen::Matrix3d rest = TriangleFrame(kRest, kTriangles, t);
    const Eigen::Matrix3d out = TriangleFrame(deformed, kTriangles, t);
    EXPECT_LE((g.gradients[t] * rest.leftCols<2>() - out.leftCols<2>()).norm(), 1e-5) << "triangle " << t;
  }
}

TEST(DeformationGradients, ReportsDegenerateRestTriangles) {
  const std::vector<float> rest = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  const std::vector<uint32_t> triangle = {0, 1, 2};
  const DeformationGradients g = ComputeDeformationGradients(rest, rest, triangle);
  ASSERT_EQ(g.degenerate.size(), 1u);
  EXPECT_EQ(g.degenerate[0], 0u);
  EXPECT_TRUE(g.gradients[0].isIdentity());
}

}  // namespace
}  // namespace mocap::body
