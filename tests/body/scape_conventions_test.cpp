// SPDX-License-Identifier: MIT
// The SCAPE conventions of scape_conventions.h, each pinned: the twist is the rotation relative
// to the joint's rest rotation (in its rest frame, angle in [0, pi]), Q's and S's row-major
// layouts, and the order R S Q, checked through a whole evaluation of a one-triangle model whose
// S and Q do not commute.
#include "mocap/body/scape_conventions.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <vector>

#include "mocap/body/scape_body.h"
#include "mocap/body/scape_solver.h"

namespace mocap::body {
namespace {

Quat AxisAngle(double angle, const Vec3& axis) { return Quat(Eigen::AngleAxisd(angle, axis.normalized())); }

TEST(ScapeConventions, TwistIsZeroAtRest) {
  const Quat rest = AxisAngle(1.1, Vec3(1, 2, 3));
  EXPECT_EQ(JointTwist(rest, rest), Vec3::Zero());
  EXPECT_EQ(JointTwist(rest, Quat(-rest.coeffs())), Vec3::Zero());
}

TEST(ScapeConventions, TwistIsTheRotationRelativeToRestInTheRestFrame) {
  // rest = 90 degrees about z; the joint turns 0.5 rad about its own (rest-frame) x axis. Relative
  // to rest in the rest frame that is (0.5, 0, 0); measured in the parent frame (local * rest^-1)
  // it would be (0, 0.5, 0).
  const Quat rest = AxisAngle(kPi / 2, Vec3(0, 0, 1));
  const Quat local = rest * AxisAngle(0.5, Vec3(1, 0, 0));
  EXPECT_LE((JointTwist(rest, local) - Vec3(0.5, 0, 0)).norm(), 1e-15);
}

TEST(ScapeConventions, TwistAngleLiesInZeroToPi) {
  const Vec3 axis = Vec3(1, -2, 0.5).normalized();
  const Quat rest = AxisAngle(0.3, Vec3(0, 1, 0));
  EXPECT_LE((JointTwist(rest, rest * AxisAngle(3.0, axis)) - 3.0 * axis).norm(), 1e-14);
  // 4 rad about the axis is 2 pi - 4 about its opposite.
  EXPECT_LE((JointTwist(rest, rest * AxisAngle(4.0, axis)) + (2 * kPi - 4.0) * axis).norm(), 1e-14);
  // q and -q: the same twist.
  const Quat q = rest * AxisAngle(2.0, axis);
  EXPECT_LE((JointTwist(rest, Quat(-q.coeffs())) - 2.0 * axis).norm(), 1e-14);
}

// A chain 0 -> 1 -> 2 where joints 0 and 2 drive parts and joint 1 (a twist bone, a spine
// segment) does not: joint 2's twist is measured against joint 0's frame, so joint 1's rotation
// is part of it; with joint 1 at rest it is joint 2's local rotation against rest.
TEST(ScapeConventions, TwistIsRelativeToTheAdjacentPartsFrame) {
  const std::vector<int32_t> parents = {-1, 0, 1, 2};
  const std::vector<uint8_t> driving = {1, 0, 1, 0};
  EXPECT_EQ(TwistReferences(parents, driving), (std::vector<int32_t>{-1, 0, 0, 2}));
  const std::vector<Quat> rest = {AxisAngle(0.4, Vec3(0, 1, 0)), AxisAngle(0.7, Vec3(1, 0, 1)),
                                  AxisAngle(-0.3, Vec3(0, 0, 1)), Quat::Identity()};
  std::vector<Quat> posed = {rest[0] * AxisAngle(1.2, Vec3(1, 1, 0)), rest[1] * AxisAngle(0.6, Vec3(1, 0, 0)),
                             rest[2] * AxisAngle(0.8, Vec3(0, 1, 0.3)), rest[3]};
  const std::vector<int32_t> refs = TwistReferences(parents, driving);
  const std::vector<Mat3> rest_world = WorldRotations(parents, rest);
  auto twist_of_2 = [&](const std::vector<Quat>& pose) {
    return PartTwistInput({2, -1}, refs, rest_world, WorldRotations(parents, pose)).head<3>().eval();
  };
  const Vec3 expected = JointTwist(rest[1] * rest[2], posed[1] * posed[2]);
  EXPECT_LE((twist_of_2(posed) - expected).norm(), 1e-14);
  EXPECT_GT((twist_of_2(posed) - JointTwist(rest[2], posed[2])).norm(), 0.1);  // joint 1's turn is in it
  posed[1] = rest[1];
  EXPECT_LE((twist_of_2(posed) - JointTwist(rest[2], posed[2])).norm(), 1e-14);
  // The root (no reference) against its rest world rotation; joint 0's own turn does not move
  // joint 2's twist.
  EXPECT_LE((PartTwistInput({0, -1}, refs, rest_world, WorldRotations(parents, posed)).head<3>() -
             JointTwist(rest[0], posed[0])).norm(), 1e-14);
  std::vector<Quat> turned = posed;
  turned[0] = AxisAngle(2.0, Vec3(0, 0, 1));
  EXPECT_LE((twist_of_2(turned) - twist_of_2(posed)).norm(), 1e-14);
}

TEST(ScapeConventions, TwistKeepsPrecisionForTinyAngles) {
  const Vec3 axis = Vec3(0.3, 0.4, -1).normalized();
  const Vec3 t = JointTwist(Quat::Identity(), AxisAngle(1e-9, axis));
  EXPECT_LE((t - 1e-9 * axis).norm(), 1e-24);
}

TEST(ScapeConventions, PoseDeformationEntriesAreRowMajorWithSevenCoefficientsEach) {
  std::vector<double> a(kScapeCoefficientsPerTriangle, 0.0);
  a[7 * 1 + 6] = 2.0;  // entry 1 = row 0, column 1: the constant
  a[7 * 6 + 1] = 3.0;  // entry 6 = row 2, column 0: t1.y
  a[7 * 5 + 5] = 1.0;  // entry 5 = row 1, column 2: t2.z
  const Mat3 q = PoseDeformation(a, MakeTwistInput(Vec3(0, 5, 0), Vec3(0, 0, 7)));
  Mat3 expected = Mat3::Zero();
  expected(0, 1) = 2.0;
  expected(2, 0) = 15.0;
  expected(1, 2) = 7.0;
  EXPECT_EQ(q, expected);
}

TEST(ScapeConventions, IdentityRegressionGivesIdentityForAnyTwist) {
  const std::vector<double> a = IdentityPoseRegression(3);
  for (size_t k = 0; k < 3; ++k) {
    const auto coefficients = std::span(a).subspan(kScapeCoefficientsPerTriangle * k, kScapeCoefficientsPerTriangle);
    EXPECT_EQ(PoseDeformation(coefficients, MakeTwistInput(Vec3(1, 2, 3), Vec3(-4, 5, 6))), Mat3::Identity());
  }
}

TEST(ScapeConventions, ShapeIsMeanPlusWeightedComponentsRowMajorPerTriangle) {
  // Two triangles, two components; triangle 1's values are what must come out.
  std::vector<double> mean(18, 0.0), components(36, 0.0);
  mean[9 + 3] = 1.0;             // triangle 1, row 1, column 0
  components[9 + 3] = 10.0;      // component 0
  components[18 + 9 + 2] = 4.0;  // component 1, triangle 1, row 0, column 2
  const std::vector<double> beta = {0.5, -2.0};
  const Mat3 s = ShapeDeformation(mean, components, 2, 1, beta);
  Mat3 expected = Mat3::Zero();
  expected(1, 0) = 1.0 + 0.5 * 10.0;
  expected(0, 2) = -8.0;
  EXPECT_EQ(s, expected);
  // A shorter beta means zeros for the rest.
  EXPECT_EQ(ShapeDeformation(mean, components, 2, 1, std::vector<double>{0.5})(0, 2), 0.0);
}

TEST(ScapeConventions, TemplateEdgesStartAtTheFirstVertex) {
  const std::vector<double> positions = {9, 9, 9, 1, 2, 3, 2, 2, 3, 1, 5, 3};
  const std::vector<uint32_t> triangles = {1, 2, 3};
  const std::array<Vec3, 2> e = TemplateEdges(positions, triangles, 0);
  EXPECT_EQ(e[0], Vec3(1, 0, 0));
  EXPECT_EQ(e[1], Vec3(0, 3, 0));
}

// A one-triangle model whose S and Q do not commute, evaluated in a pose: the solved triangle's
// edges are exactly R S Q vhat (two edges, three vertices: the solve is exact), and no other order.
TEST(ScapeConventions, EvaluationAppliesQThenSThenR) {
  ScapeModel m;
  Transform rest;
  rest.rotation = AxisAngle(0.4, Vec3(1, 0, 0));
  rest.translation = Vec3(1, 2, 3);
  m.skeleton.AddJoint("root", -1, rest);
  m.template_positions = {1, 2, 3, 2, 2, 3, 1, 3, 3.5};
  m.triangles = {0, 1, 2};
  m.triangle_parts = {0};
  m.parts = {{"body", 0, {0, -1}}};
  Mat3 q0, s0, s1;
  q0 << 1, 0, 0.4, 0.2, 1, 0, 0, -0.3, 1;
  s0 << 1.2, 0.3, 0, 0, 0.9, 0.2, 0.1, 0, 1.1;
  s1 << 0, 0, 0.5, 0, 0, 0, 0, 0, 0;
  m.pose_regression.assign(kScapeCoefficientsPerTriangle, 0.0);
  for (int e = 0; e < 9; ++e) m.pose_regression[7 * e + 6] = q0(e / 3, e % 3);
  m.pose_regression[7 * 0 + 0] = 0.5;  // Q(0, 0) += 0.5 * twist(root).x
  for (int e = 0; e < 9; ++e) m.shape.mean.push_back(s0(e / 3, e % 3));
  for (int e = 0; e < 9; ++e) m.shape.components.push_back(s1(e / 3, e % 3));
  m.shape.variances = {1.0};
  ASSERT_EQ(m.Validate(), "");

  const Vec3 relative_axis = Vec3(0.2, 1, 0.3).normalized();
  const std::vector<Quat> pose = {rest.rotation * AxisAngle(0.6, relative_axis)};
  const std::vector<double> beta = {0.8};
  const std::optional<ScapeSolver> solver = ScapeSolver::Factor(m);
  ASSERT_TRUE(solver);
  std::vector<double> y;
  std::string error;
  ASSERT_TRUE(EvaluateScape(m, *solver, pose, beta, y, &error)) << error;

  const Mat3 r = rest.rotation.toRotationMatrix() * AxisAngle(0.6, relative_axis).toRotationMatrix() *
                 rest.rotation.toRotationMatrix().transpose();
  Mat3 q = q0;
  q(0, 0) += 0.5 * 0.6 * relative_axis.x();
  const Mat3 s = s0 + 0.8 * s1;
  ASSERT_GT((s * q - q * s).norm(), 0.1) << "the test needs S and Q that do not commute";
  const Vec3 p0(y[0], y[1], y[2]), p1(y[3], y[4], y[5]), p2(y[6], y[7], y[8]);
  const Vec3 v2(1, 0, 0), v3(0, 1, 0.5);
  EXPECT_LE((p1 - p0 - r * s * q * v2).norm(), 1e-12);
  EXPECT_LE((p2 - p0 - r * s * q * v3).norm(), 1e-12);
  for (const Mat3& other : {Mat3(r * q * s), Mat3(s * r * q), Mat3(q * s * r), Mat3(s * q * r), Mat3(q * r * s)}) {
    EXPECT_GT((p1 - p0 - other * v2).norm() + (p2 - p0 - other * v3).norm(), 1e-3);
  }
  // Placement: the triangle's mean where the root's rigid pose transform carries the template's.
  const Vec3 template_mean = (Vec3(1, 2, 3) + Vec3(2, 2, 3) + Vec3(1, 3, 3.5)) / 3;
  EXPECT_LE(((p0 + p1 + p2) / 3 - (r * (template_mean - rest.translation) + rest.translation)).norm(), 1e-12);
}

}  // namespace
}  // namespace mocap::body
