// SPDX-License-Identifier: MIT
#include "mocap/retarget/foot_contacts.h"

#include <gtest/gtest.h>

#include <cmath>

namespace mocap::retarget {
namespace {

// Closed-form IK in double precision: the end lands on reachable goals to ~1e-12.
constexpr double kIkTol = 1e-9;

TEST(SolveTwoBoneIk, ReachesGoalsInsideTheWorkspace) {
  const Vec3 a(0, 1, 0), b(0, 0.5, 0.05), c(0, 0, 0);
  const double l1 = (b - a).norm(), l2 = (c - b).norm();
  for (int i = 0; i < 50; ++i) {
    const double t = i / 50.0;
    const Vec3 goal = a + (0.3 + 0.65 * t) * (l1 + l2) * Vec3(std::sin(3 * t), -std::cos(2 * t), 0.3 * t).normalized();
    const TwoBoneIkResult r = SolveTwoBoneIk(a, b, c, goal, Vec3::UnitZ());
    const Vec3 b1 = a + r.root_delta * (b - a);
    const Vec3 c1 = b1 + r.mid_delta * (c - b);
    EXPECT_TRUE(r.reached);
    EXPECT_LT((c1 - goal).norm(), kIkTol) << i;
    EXPECT_NEAR((b1 - a).norm(), l1, kIkTol);  // rigid segments
  }
}

TEST(SolveTwoBoneIk, ClampsGoalsOutOfReach) {
  const Vec3 a(0, 1, 0), b(0, 0.5, 0.05), c(0, 0, 0);
  const TwoBoneIkResult r = SolveTwoBoneIk(a, b, c, Vec3(0, -5, 0), Vec3::UnitZ());
  EXPECT_FALSE(r.reached);
  const Vec3 b1 = a + r.root_delta * (b - a);
  const Vec3 c1 = b1 + r.mid_delta * (c - b);
  EXPECT_GT((c1 - a).normalized().dot(Vec3(0, -1, 0)), 1 - 1e-9);  // pointing at the goal
}

TEST(SolveTwoBoneIk, BendsAStraightChainTowardsThePole) {
  const Vec3 a(0, 1, 0), b(0, 0.5, 0), c(0, 0, 0);
  const TwoBoneIkResult r = SolveTwoBoneIk(a, b, c, Vec3(0, 0.2, 0), Vec3::UnitZ());
  const Vec3 b1 = a + r.root_delta * (b - a);
  EXPECT_GT(b1.z(), 0.1);
}

TEST(DetectContacts, FindsStanceAndSkipsSwing) {
  // A foot that rests for 30 frames, swings (raised, fast) for 20, rests for 30.
  std::vector<Vec3> p;
  for (int f = 0; f < 80; ++f) {
    if (f < 30) p.emplace_back(0, 0, 0);
    else if (f < 50) p.emplace_back(0, 0.3 * std::sin((f - 29) * kPi / 21), (f - 29) * 0.05);
    else p.emplace_back(0, 0, 21 * 0.05);
  }
  const auto c = DetectContacts(p, 1.0 / 30, 1.0, ContactOptions{});
  for (int f = 0; f < 28; ++f) EXPECT_TRUE(c[static_cast<size_t>(f)]) << f;
  for (int f = 33; f < 47; ++f) EXPECT_FALSE(c[static_cast<size_t>(f)]) << f;
  for (int f = 52; f < 80; ++f) EXPECT_TRUE(c[static_cast<size_t>(f)]) << f;
  EXPECT_EQ(FootSkating(p, c, 1.0 / 30, 1.0), 0.0);
}

TEST(FootSkating, MeasuresHorizontalSpeedInLegLengths) {
  std::vector<Vec3> p;
  for (int f = 0; f < 10; ++f) p.emplace_back(0.01 * f, 0.5 * f, 0);  // vertical motion is ignored
  const std::vector<uint8_t> c(10, 1);
  EXPECT_NEAR(FootSkating(p, c, 0.1, 2.0), 0.01 / 0.1 / 2.0, 1e-12);
}

}  // namespace
}  // namespace mocap::retarget
