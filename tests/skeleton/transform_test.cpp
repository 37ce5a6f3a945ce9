// SPDX-License-Identifier: MIT
// DecomposeTrs: TRS matrices come back exactly, reflections put the sign on x, shear and zero
// scales are reported, and the tolerance decides what counts as shear.
#include "mocap/skeleton/transform.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "test_math.h"

namespace mocap {
namespace {

constexpr double kInfinite = std::numeric_limits<double>::infinity();

Transform Trs(const Vec3& t, const Quat& r, const Vec3& s) {
  Transform x;
  x.translation = t;
  x.rotation = r;
  x.scale = s;
  return x;
}

TEST(DecomposeTrs, RecoversTranslationRotationAndScale) {
  const Transform in = Trs(Vec3(1, -2, 3), QuatFromXYZW(0.1, 0.2, 0.3, 0.9).normalized(), Vec3(2, 0.5, 3));
  Transform out;
  EXPECT_EQ(DecomposeTrs(in.ToMatrix(), 1e-5, out), TrsFit::kExact);
  EXPECT_TRUE(out.translation.isApprox(in.translation, 1e-14));
  EXPECT_TRUE(out.scale.isApprox(in.scale, 1e-14));
  EXPECT_TRUE(test::QuatNear(out.rotation, in.rotation, 1e-14));
  EXPECT_TRUE(out.ToMatrix().isApprox(in.ToMatrix(), 1e-14));
}

TEST(DecomposeTrs, ReflectionNegatesXScale) {
  const Transform in = Trs(Vec3::Zero(), QuatFromXYZW(0, 0.6, 0, 0.8), Vec3(-1.5, 2, 1));
  Transform out;
  EXPECT_EQ(DecomposeTrs(in.ToMatrix(), 1e-5, out), TrsFit::kExact);
  EXPECT_DOUBLE_EQ(out.scale.x(), -1.5);
  EXPECT_TRUE(out.ToMatrix().isApprox(in.ToMatrix(), 1e-14));
}

TEST(DecomposeTrs, ZeroScaleKeepsIdentityRotation) {
  const Transform in = Trs(Vec3(4, 5, 6), QuatFromXYZW(0, 0, 0.6, 0.8), Vec3(1, 0, 1));
  Transform out;
  out.rotation = QuatFromXYZW(1, 0, 0, 0);
  EXPECT_EQ(DecomposeTrs(in.ToMatrix(), 1e-5, out), TrsFit::kZeroScale);
  EXPECT_EQ(out.rotation.coeffs(), QuatIdentity().coeffs());
  EXPECT_EQ(out.translation, Vec3(4, 5, 6));
  EXPECT_NEAR(out.scale.y(), 0.0, 1e-15);
}

TEST(DecomposeTrs, ShearGivesTheNearestRotation) {
  Mat4 m = Mat4::Identity();
  m(0, 1) = 0.2;  // x picks up y: not a TRS
  Transform out;
  EXPECT_EQ(DecomposeTrs(m, 1e-4, out), TrsFit::kShear);
  const Mat3 r = out.rotation.toRotationMatrix();
  EXPECT_TRUE((r.transpose() * r).isApprox(Mat3::Identity(), 1e-12));
  // The polar factor of [[1, 0.2], [0, 1]]' normalized columns: a small rotation about z.
  EXPECT_GT(RotationAngle(out.rotation, QuatIdentity()), 0.01);
  EXPECT_LT(RotationAngle(out.rotation, QuatIdentity()), 0.2);
}

TEST(DecomposeTrs, ToleranceDecidesWhatCountsAsShear) {
  Mat4 m = Mat4::Identity();
  m(0, 1) = 3e-5;  // orthogonality error 3e-5 after normalization
  Transform out;
  EXPECT_EQ(DecomposeTrs(m, 1e-4, out), TrsFit::kExact);
  EXPECT_EQ(DecomposeTrs(m, 1e-5, out), TrsFit::kShear);
  // An infinite tolerance takes the normalized block as it is (three.js's decompose).
  EXPECT_EQ(DecomposeTrs(m, kInfinite, out), TrsFit::kExact);
  Mat3 block = m.topLeftCorner<3, 3>();
  for (int c = 0; c < 3; ++c) block.col(c).normalize();
  EXPECT_EQ(out.rotation.coeffs(), Quat(block).normalized().coeffs());
}

}  // namespace
}  // namespace mocap
