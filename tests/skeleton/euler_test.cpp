// SPDX-License-Identifier: MIT
#include "mocap/skeleton/euler.h"

#include <gtest/gtest.h>

#include <random>

#include "test_math.h"

namespace mocap {
namespace {

Mat3 Rx(double a) { return AxisRotation(0, a); }
Mat3 Ry(double a) { return AxisRotation(1, a); }
Mat3 Rz(double a) { return AxisRotation(2, a); }

TEST(EulerOrder, EveryOrderMatchesExplicitProduct) {
  const Vec3 e(0.3, -0.7, 1.1);
  const double x = e.x(), y = e.y(), z = e.z();
  struct Case {
    EulerOrder order;
    Mat3 expected;
  };
  const Case cases[] = {
      {EulerOrder::kXYZ, Rz(z) * Ry(y) * Rx(x)}, {EulerOrder::kXZY, Ry(y) * Rz(z) * Rx(x)},
      {EulerOrder::kYXZ, Rz(z) * Rx(x) * Ry(y)}, {EulerOrder::kYZX, Rx(x) * Rz(z) * Ry(y)},
      {EulerOrder::kZXY, Ry(y) * Rx(x) * Rz(z)}, {EulerOrder::kZYX, Rx(x) * Ry(y) * Rz(z)},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(EulerOrderName(c.order));
    EXPECT_TRUE(MatrixFromEuler(e, c.order).isApprox(c.expected, 1e-14));
    EXPECT_TRUE(QuatFromEuler(e, c.order).toRotationMatrix().isApprox(c.expected, 1e-14));
  }
}

TEST(EulerOrder, AxisRotationIsRightHanded) {
  // +90 degrees about z takes +x to +y (right-handed, column vectors).
  EXPECT_TRUE((Rz(kPi / 2) * Vec3::UnitX()).isApprox(Vec3::UnitY(), 1e-15));
  EXPECT_TRUE((Rx(kPi / 2) * Vec3::UnitY()).isApprox(Vec3::UnitZ(), 1e-15));
  EXPECT_TRUE((Ry(kPi / 2) * Vec3::UnitZ()).isApprox(Vec3::UnitX(), 1e-15));
}

TEST(EulerOrder, NamesRoundTripAndAxes) {
  for (EulerOrder o : kAllEulerOrders) {
    EXPECT_EQ(ParseEulerOrder(EulerOrderName(o)), o);
    const auto ax = EulerAxes(o);
    EXPECT_EQ(EulerOrderFromAxes(ax[0], ax[1], ax[2]), o);
  }
  EXPECT_EQ(ParseEulerOrder("zyx"), EulerOrder::kZYX);
  EXPECT_FALSE(ParseEulerOrder("XXY").has_value());
  EXPECT_FALSE(ParseEulerOrder("XY").has_value());
  EXPECT_EQ(EulerAxes(EulerOrder::kYXZ), (std::array<int, 3>{1, 0, 2}));
}

TEST(EulerDecomposition, RoundTripsRandomRotations) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-kPi, kPi);
  for (EulerOrder o : kAllEulerOrders) {
    for (int i = 0; i < 2000; ++i) {
      const Mat3 m = MatrixFromEuler(Vec3(u(rng), u(rng) * 0.5, u(rng)), o);
      const Vec3 e = EulerFromMatrix(m, o);
      ASSERT_TRUE(MatrixFromEuler(e, o).isApprox(m, 1e-12)) << EulerOrderName(o);
      const auto ax = EulerAxes(o);
      EXPECT_LE(std::abs(e[ax[1]]), kPi / 2 + 1e-15);
    }
  }
}

TEST(EulerDecomposition, StableAtGimbalLock) {
  for (EulerOrder o : kAllEulerOrders) {
    const auto ax = EulerAxes(o);
    for (double middle : {kPi / 2, -kPi / 2, kPi / 2 - 1e-9, -kPi / 2 + 1e-12}) {
      for (double a : {0.0, 0.4, -2.9}) {
        Vec3 in = Vec3::Zero();
        in[ax[0]] = a;
        in[ax[1]] = middle;
        in[ax[2]] = 0.25;
        const Mat3 m = MatrixFromEuler(in, o);
        const Vec3 e = EulerFromMatrix(m, o);
        ASSERT_TRUE(e.allFinite());
        EXPECT_LT((MatrixFromEuler(e, o) - m).norm(), 1e-12) << EulerOrderName(o) << " middle " << middle;
        EXPECT_NEAR(GimbalMargin(m, o), kPi / 2 - std::abs(middle), 1e-6);
      }
    }
  }
}

TEST(EulerDecomposition, NearSolutionIsContinuousAndExact) {
  // A track that spins 3 full turns about the first axis and crosses gimbal lock: the
  // near-solution must never jump by more than the per-frame change.
  for (EulerOrder o : kAllEulerOrders) {
    const auto ax = EulerAxes(o);
    Vec3 prev = Vec3::Zero();
    for (int f = 0; f <= 720; ++f) {
      Vec3 in = Vec3::Zero();
      in[ax[0]] = f * 3.0 * 2 * kPi / 720;
      in[ax[1]] = 1.6 * std::sin(f * 0.02);  // exceeds 90 degrees: other branch
      in[ax[2]] = 0.5 * std::cos(f * 0.03);
      const Mat3 m = MatrixFromEuler(in, o);
      const Vec3 e = EulerFromMatrixNear(m, o, prev);
      ASSERT_LT((MatrixFromEuler(e, o) - m).norm(), 1e-11);
      if (f > 0) {
        ASSERT_LT((e - prev).cwiseAbs().maxCoeff(), 0.2) << EulerOrderName(o) << " frame " << f;
      }
      prev = e;
    }
  }
}

TEST(EulerDecomposition, NearSolutionThroughExactGimbalLock) {
  for (EulerOrder o : kAllEulerOrders) {
    const auto ax = EulerAxes(o);
    Vec3 prev = Vec3::Zero();
    prev[ax[0]] = 0.3;
    prev[ax[2]] = 0.2;
    Vec3 in = prev;
    in[ax[1]] = kPi / 2;
    const Mat3 m = MatrixFromEuler(in, o);
    const Vec3 e = EulerFromMatrixNear(m, o, prev);
    EXPECT_LT((MatrixFromEuler(e, o) - m).norm(), 1e-12);
    EXPECT_NEAR(e[ax[2]], prev[ax[2]], 1e-12);  // the third angle stays where it was
  }
}

}  // namespace
}  // namespace mocap
