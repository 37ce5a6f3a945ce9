// SPDX-License-Identifier: MIT
#include "mocap/body/training_set.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>

namespace mocap::body {
namespace {

TEST(TrainingRandom, IsSplitMix64) {
  // The published first outputs of SplitMix64 for seeds 0 and 1234567.
  EXPECT_EQ(TrainingRandom(0).Next(), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(TrainingRandom(1234567).Next(), 6457827717110365317ull);
  TrainingRandom a(42), b(42);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.Next(), b.Next());
}

TEST(TrainingRandom, UniformBelowAndSphereHaveTheirMoments) {
  TrainingRandom r(5);
  const int n = 200000;
  double mean = 0, z2 = 0;
  Vec3 axis_mean = Vec3::Zero();
  int counts[7] = {};
  for (int i = 0; i < n; ++i) {
    const double u = r.Uniform();
    ASSERT_TRUE(u >= 0 && u < 1);
    mean += u;
    ++counts[r.Below(7)];
    const Vec3 v = r.UnitVector();
    ASSERT_NEAR(v.norm(), 1.0, 1e-12);
    axis_mean += v;
    z2 += v.z() * v.z();
  }
  EXPECT_NEAR(mean / n, 0.5, 0.005);
  EXPECT_LT((axis_mean / n).norm(), 0.01);
  EXPECT_NEAR(z2 / n, 1.0 / 3.0, 0.005);  // E[z^2] on the sphere
  for (int c : counts) EXPECT_NEAR(c, n / 7.0, 5 * std::sqrt(n / 7.0));
}

TEST(RandomPose, StaysWithinEachJointsCapAndKeepsTheRest) {
  Skeleton s;
  Transform rest;
  rest.rotation = Quat(Eigen::AngleAxisd(0.3, Vec3::UnitY()));
  s.AddJoint("root", -1, rest);
  s.AddJoint("spine01", 0, rest);
  s.AddJoint("upperarm01.L", 1, rest);
  s.AddJoint("jaw", 1, rest);
  TrainingRandom r(9);
  double largest[4] = {};
  for (int i = 0; i < 2000; ++i) {
    const std::vector<Quat> pose = RandomPose(s, r);
    ASSERT_EQ(pose.size(), 4u);
    for (size_t j = 0; j < 4; ++j) {
      const double angle = pose[j].angularDistance(s.rest_local[j].rotation) * 180 / std::numbers::pi;
      ASSERT_LE(angle, PoseAngleLimitDeg(s.names[j]) + 1e-9) << s.names[j];
      largest[j] = std::max(largest[j], angle);
    }
  }
  EXPECT_EQ(largest[0], 0.0);  // the root stays
  EXPECT_GT(largest[1], 14.0);  // spine: up to 15
  EXPECT_GT(largest[2], 58.0);  // upper arm: up to 60
  EXPECT_EQ(largest[3], 0.0);  // the face stays
}

TEST(RandomShapeMix, DistinctTargetsWithWeightsOnTheSimplex) {
  TrainingRandom r(3);
  std::set<size_t> sizes;
  for (int i = 0; i < 1000; ++i) {
    const ShapeMix m = RandomShapeMix(30, 3, r);
    ASSERT_GE(m.targets.size(), 1u);
    ASSERT_LE(m.targets.size(), 3u);
    ASSERT_EQ(m.weights.size(), m.targets.size());
    sizes.insert(m.targets.size());
    EXPECT_EQ(std::set<uint32_t>(m.targets.begin(), m.targets.end()).size(), m.targets.size());
    double sum = 0;
    for (size_t k = 0; k < m.targets.size(); ++k) {
      ASSERT_LT(m.targets[k], 30u);
      ASSERT_GE(m.weights[k], 0.0);
      sum += m.weights[k];
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
  }
  EXPECT_EQ(sizes.size(), 3u);
  EXPECT_TRUE(RandomShapeMix(0, 3, r).targets.empty());
  EXPECT_EQ(RandomShapeMix(1, 3, r).targets, std::vector<uint32_t>{0});
}

}  // namespace
}  // namespace mocap::body
