// SPDX-License-Identifier: MIT
// Each rule of conventions.h, checked.
#include "mocap/skeleton/conventions.h"
#include "mocap/skeleton/coordinate_system.h"

#include <gtest/gtest.h>

#include <cstddef>

#include "mocap/skeleton/euler.h"
#include "mocap/skeleton/frame_rate.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skeleton/transform.h"
#include "test_math.h"

namespace mocap {
namespace {

TEST(Conventions, QuaternionStorageIsXyzw) {
  const Quat q = QuatFromXYZW(0.1, 0.2, 0.3, 0.9);
  EXPECT_EQ(q.coeffs()[0], 0.1);
  EXPECT_EQ(q.coeffs()[3], 0.9);
  EXPECT_EQ(q.x(), 0.1);
  EXPECT_EQ(q.w(), 0.9);
  const Quat p = QuatFromWXYZ(0.9, 0.1, 0.2, 0.3);
  EXPECT_EQ(p.coeffs(), q.coeffs());
  // Eigen stores x, y, z, w contiguously: the layout glTF and GPUs use.
  EXPECT_EQ(static_cast<const void*>(&q.coeffs()[0]), static_cast<const void*>(q.coeffs().data()));
  EXPECT_EQ(sizeof(Quat), 4 * sizeof(double));
}

TEST(Conventions, QuaternionIsHamiltonAndRightHanded) {
  // Hamilton: i*j = k. A +90 degree rotation about z maps x to y.
  const Quat i = QuatFromXYZW(1, 0, 0, 0), j = QuatFromXYZW(0, 1, 0, 0), k = QuatFromXYZW(0, 0, 1, 0);
  EXPECT_TRUE((i * j).coeffs().isApprox(k.coeffs()));
  const Quat rz = QuatFromEuler(Vec3(0, 0, kPi / 2), EulerOrder::kXYZ);
  EXPECT_TRUE((rz * Vec3::UnitX()).isApprox(Vec3::UnitY(), 1e-15));
}

TEST(Conventions, ColumnVectorsAndAFromBComposition) {
  // world_from_joint = world_from_parent * parent_from_joint: a child offset along x under a
  // parent rotated +90 degrees about z lands on +y.
  Transform parent;
  parent.rotation = QuatFromEuler(Vec3(0, 0, kPi / 2), EulerOrder::kXYZ);
  Transform child;
  child.translation = Vec3(2, 0, 0);
  const Mat4 world_from_child = parent.ToMatrix() * child.ToMatrix();
  EXPECT_TRUE((world_from_child.topRightCorner<3, 1>()).isApprox(Vec3(0, 2, 0), 1e-15));
}

TEST(Conventions, LocalTransformIsTranslateRotateScale) {
  Transform t;
  t.translation = Vec3(1, 2, 3);
  t.rotation = QuatFromEuler(Vec3(0, kPi / 2, 0), EulerOrder::kXYZ);
  t.scale = Vec3(2, 2, 2);
  // T * R * S * (1, 0, 0): scaled to 2, rotated +90 about y to (0, 0, -2), then translated.
  const Eigen::Vector4d v = t.ToMatrix() * Eigen::Vector4d(1, 0, 0, 1);
  EXPECT_TRUE(v.head<3>().isApprox(Vec3(1, 2, 1), 1e-15));
}

TEST(Conventions, EulerNamedByApplicationOrder) {
  // kXYZ applies x first: v' = Rz * Ry * Rx * v.
  const Vec3 e(0.2, 0.3, 0.4);
  const Mat3 expected = AxisRotation(2, 0.4) * AxisRotation(1, 0.3) * AxisRotation(0, 0.2);
  EXPECT_TRUE(MatrixFromEuler(e, EulerOrder::kXYZ).isApprox(expected, 1e-15));
}

TEST(Conventions, AnglesInRadiansAndUnitsExplicit) {
  EXPECT_DOUBLE_EQ(90.0 * kDegToRad, kPi / 2);
  EXPECT_DOUBLE_EQ(*ParseUnit("cm"), 0.01);
  EXPECT_DOUBLE_EQ(*ParseUnit("in"), 0.0254);
  EXPECT_FALSE(CoordinateSystem{}.unit_known());  // no silent guess
  EXPECT_EQ(CoordinateSystem{}.unit_origin, Origin::kUnknown);
}

TEST(Conventions, CanonicalAxesAreYUpZForwardRightHanded) {
  EXPECT_EQ(AxisVector(kGltfAxes.up), Vec3::UnitY());
  EXPECT_EQ(AxisVector(kGltfAxes.forward), Vec3::UnitZ());
  EXPECT_EQ(kGltfAxes.handedness, Handedness::kRight);
  // A motion whose file says nothing is taken to have these axes, and no unit.
  EXPECT_EQ(CoordinateSystem{}.axes, kGltfAxes);
}

TEST(Conventions, HemisphereAndGeodesicAngle) {
  const Quat q = QuatFromEuler(Vec3(0.3, 0, 0), EulerOrder::kXYZ);
  const Quat neg(-q.coeffs());
  EXPECT_NEAR(RotationAngle(q, neg), 0.0, 1e-15);
  EXPECT_GE(SameHemisphere(neg, q).coeffs().dot(q.coeffs()), 0.0);
  const Quat r = QuatFromEuler(Vec3(0.3 + 1e-3, 0, 0), EulerOrder::kXYZ);
  EXPECT_NEAR(RotationAngle(q, r), 1e-3, 1e-12);
}

TEST(FrameRate, DetectsRationalRatesFromWrittenDigits) {
  EXPECT_EQ(DetectFrameRate(0.0083333, "0.0083333").ToString(), "120");
  EXPECT_EQ(DetectFrameRate(0.0333333, "0.0333333").ToString(), "30");
  EXPECT_EQ(DetectFrameRate(0.041708, "0.041708").ToString(), "24000/1001");
  EXPECT_EQ(DetectFrameRate(1.0 / 30.0).ToString(), "30");
  EXPECT_EQ(DetectFrameRate(1001.0 / 30000.0).ToString(), "30000/1001");
  EXPECT_EQ(DetectFrameRate(0.016667, "0.016667").ToString(), "60");
  // Not near any candidate: kept as the double.
  const FrameRate odd = DetectFrameRate(0.0107, "0.0107");
  EXPECT_FALSE(odd.is_rational());
  EXPECT_DOUBLE_EQ(odd.frame_time_s(), 0.0107);
}

TEST(FrameRate, ParsesUserText) {
  EXPECT_EQ(ParseFrameRate("30")->ToString(), "30");
  EXPECT_EQ(ParseFrameRate("30000/1001")->ToString(), "30000/1001");
  EXPECT_EQ(ParseFrameRate("29.97")->ToString(), "30000/1001");
  EXPECT_EQ(ParseFrameRate("23.976")->ToString(), "24000/1001");
  EXPECT_FALSE(ParseFrameRate("-5").has_value());
  EXPECT_FALSE(ParseFrameRate("0").has_value());
  EXPECT_FALSE(ParseFrameRate("abc").has_value());
  EXPECT_FALSE(ParseFrameRate("30/0").has_value());
}

}  // namespace
}  // namespace mocap
