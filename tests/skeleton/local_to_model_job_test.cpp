// SPDX-License-Identifier: MIT
#include "mocap/skeleton/local_to_model_job.h"

#include <gtest/gtest.h>

#include "mocap/skeleton/conventions.h"
#include "mocap/skeleton/euler.h"
#include "test_math.h"

namespace mocap {
namespace {

Skeleton Chain() {
  Skeleton s;
  Transform root;
  root.translation = Vec3(0, 1, 0);
  s.AddJoint("root", -1, root);
  Transform a;
  a.translation = Vec3(1, 0, 0);
  a.rotation = QuatFromEuler(Vec3(0, 0, kPi / 2), EulerOrder::kXYZ);  // rest rotation
  s.AddJoint("a", 0, a);
  Transform b;
  b.translation = Vec3(2, 0, 0);
  s.AddJoint("b", 1, b);
  s.AddJoint("second_root", -1, Transform{});
  s.end_sites.push_back({2, Vec3(0.5, 0, 0), "tip"});
  return s;
}

TEST(LocalToModelJob, RestPoseIsProductOfRestLocals) {
  const Skeleton s = Chain();
  ASSERT_EQ(s.Validate(), "");
  const std::vector<Mat4> a = RestModelTransforms(s);
  // A_b = R_root * R_a * R_b: b sits 2 units along the rotated x axis of a (world +y).
  EXPECT_TRUE((a[2].topRightCorner<3, 1>()).isApprox(Vec3(1, 3, 0), 1e-15));
  EXPECT_TRUE(a[3].isApprox(Mat4::Identity()));
}

TEST(LocalToModelJob, AnimatedFramesAndEndSites) {
  const Skeleton s = Chain();
  Clip clip = Clip::AtRest(s, 2, 1.0 / 30);
  ASSERT_EQ(clip.Validate(s), "");
  // Frame 1: root rotated -90 about z.
  clip.rotations[clip.index(1, 0)] = QuatFromEuler(Vec3(0, 0, -kPi / 2), EulerOrder::kXYZ);
  std::vector<Vec3> joints, sites;
  FramePositions(s, clip, 0, joints, sites);
  EXPECT_TRUE(sites[0].isApprox(Vec3(1, 3.5, 0), 1e-15));
  FramePositions(s, clip, 1, joints, sites);
  // Root rotation -90 z: local +x -> world -y, local +y -> world +x.
  EXPECT_LT(joints[1].norm(), 1e-12) << joints[1].transpose();
  EXPECT_TRUE(joints[2].isApprox(Vec3(2, 0, 0), 1e-12)) << joints[2].transpose();
  EXPECT_TRUE(sites[0].isApprox(Vec3(2.5, 0, 0), 1e-12));
}

TEST(LocalToModelJob, ValidateRejectsBadSpans) {
  const Skeleton s = Chain();
  std::vector<Mat4> out(2);
  LocalToModelJob job{s.parents, s.rest_local, out};
  EXPECT_FALSE(job.Validate());
  EXPECT_FALSE(job.Run());
  std::vector<int32_t> bad_parents = {-1, 2, 0, -1};
  std::vector<Mat4> out4(4);
  LocalToModelJob job2{bad_parents, s.rest_local, out4};
  EXPECT_FALSE(job2.Validate());
}

TEST(Skeleton, ValidateFindsViolations) {
  Skeleton s = Chain();
  EXPECT_EQ(s.Validate(), "");
  s.names[2] = s.names[1];
  EXPECT_NE(s.Validate().find("duplicate"), std::string::npos);
  s = Chain();
  s.parents[1] = 1;
  EXPECT_NE(s.Validate().find("precede"), std::string::npos);
  s = Chain();
  s.rest_local[0].translation.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(s.Validate().find("non-finite"), std::string::npos);
  EXPECT_EQ(Chain().FindJoint("b"), 2);
  EXPECT_FALSE(Chain().FindJoint("zz").has_value());
  EXPECT_EQ(Chain().Depth(2), 2);
}

TEST(Clip, KeepFramesAndHemisphere) {
  const Skeleton s = Chain();
  Clip clip = Clip::AtRest(s, 5, 0.5);
  clip.rotations[clip.index(3, 1)] = Quat(-clip.rotations[clip.index(3, 1)].coeffs());
  clip.MakeHemisphereContinuous();
  EXPECT_GE(clip.rotations[clip.index(3, 1)].coeffs().dot(clip.rotations[clip.index(2, 1)].coeffs()), 0);
  clip.KeepFrames(1, 4);
  EXPECT_EQ(clip.frame_count, 3);
  EXPECT_DOUBLE_EQ(clip.start_time_s, 0.5);
  EXPECT_EQ(clip.Validate(s), "");
}

TEST(PosePoints, JointOriginsAndEndSiteTipsOfTheFlaggedJoints) {
  Skeleton s;
  Transform root;
  root.translation = Vec3(1, 0, 0);
  Transform arm;
  arm.translation = Vec3(0, 2, 0);
  arm.rotation = Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()));
  s.AddJoint("root", -1, root);
  s.AddJoint("arm", 0, arm);
  s.end_sites.push_back({1, Vec3(3, 0, 0), ""});
  const std::vector<Mat4> rest = RestModelTransforms(s);
  const std::vector<Vec3> all = PosePoints(s, rest);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_LT((all[0] - Vec3(1, 0, 0)).norm(), 1e-15);
  EXPECT_LT((all[1] - Vec3(1, 2, 0)).norm(), 1e-15);
  EXPECT_LT((all[2] - Vec3(1, 5, 0)).norm(), 1e-14);  // the end site's +x turned to +y by the arm
  const std::vector<uint8_t> root_only = {1, 0};
  const std::vector<Vec3> some = PosePoints(s, rest, root_only);
  ASSERT_EQ(some.size(), 1u);  // the arm and its end site are not flagged
  EXPECT_LT((some[0] - Vec3(1, 0, 0)).norm(), 1e-15);
}

}  // namespace
}  // namespace mocap
