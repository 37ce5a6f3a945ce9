// SPDX-License-Identifier: MIT
#include "mocap/skeleton/motion_diff.h"

#include <gtest/gtest.h>

#include "mocap/skeleton/euler.h"
#include "mocap/skeleton/resample.h"

namespace mocap {
namespace {

Motion Arm() {
  Motion m;
  m.skeleton.AddJoint("hips", -1, Transform{});
  Transform t;
  t.translation = Vec3(0, 10, 0);
  m.skeleton.AddJoint("spine", 0, t);
  t.translation = Vec3(5, 0, 0);
  m.skeleton.AddJoint("arm", 1, t);
  m.skeleton.AddJoint("hand", 2, t);
  m.clip = Clip::AtRest(m.skeleton, 20, 1.0 / 30);
  for (int64_t f = 0; f < 20; ++f) {
    for (int32_t j = 0; j < 4; ++j) {
      m.clip.rotations[m.clip.index(f, j)] = QuatFromEuler(Vec3(0.05 * f, 0.1 * j, 0.02 * f * j), EulerOrder::kZYX);
    }
  }
  return m;
}

TEST(DiffMotions, IdenticalMotionsAreExactlyZero) {
  const Motion a = Arm();
  const DiffReport r = DiffMotions(a, a);
  EXPECT_EQ(r.frames_compared, 20);
  EXPECT_EQ(r.max_position, 0.0);
  EXPECT_EQ(r.max_world_rotation_deg, 0.0);
  EXPECT_EQ(r.max_local_rotation_deg, 0.0);
  EXPECT_EQ(r.max_virtual_vertex, 0.0);
  EXPECT_TRUE(r.unmatched_a.empty());
}

TEST(DiffMotions, OneDegreeOnOneJointIsReportedThere) {
  const Motion a = Arm();
  Motion b = a;
  const Quat extra = QuatFromEuler(Vec3(0, 0, 1.0 * kDegToRad), EulerOrder::kXYZ);
  for (int64_t f = 0; f < 20; ++f) b.clip.rotations[b.clip.index(f, 2)] = b.clip.rotations[b.clip.index(f, 2)] * extra;
  const DiffReport r = DiffMotions(a, b);
  EXPECT_EQ(r.worst_joint, "arm");
  EXPECT_NEAR(r.max_local_rotation_deg, 1.0, 1e-9);
  EXPECT_NEAR(r.joints[2].max_world_rotation_deg, 1.0, 1e-9);
  EXPECT_EQ(r.joints[1].max_position, 0.0);  // parents untouched
  // The hand, 5 units out, moves by 2 * 5 * sin(0.5 degrees).
  EXPECT_NEAR(r.joints[3].max_position, 10 * std::sin(0.5 * kDegToRad), 1e-9);
}

TEST(DiffMotions, JointMapAndUnmatchedJoints) {
  const Motion a = Arm();
  Motion b = a;
  b.skeleton.names[3] = "Hand_R";
  DiffReport r = DiffMotions(a, b);
  ASSERT_EQ(r.unmatched_a.size(), 1u);
  EXPECT_EQ(r.unmatched_a[0], "hand");
  EXPECT_EQ(r.unmatched_b[0], "Hand_R");
  r = DiffMotions(a, b, {.joint_map = {{"hand", "Hand_R"}}});
  EXPECT_TRUE(r.unmatched_a.empty());
  EXPECT_EQ(r.joints.size(), 4u);
}

TEST(DiffMotions, DifferentRatesAreComparedAtCommonTimes) {
  const Motion a = Arm();
  Motion b = a;
  b.clip = ResampleClip(a.clip, FrameRate::Rational(60, 1), {});
  const DiffReport r = DiffMotions(a, b);
  EXPECT_TRUE(r.resampled);
  EXPECT_EQ(r.frames_compared, 20);
  EXPECT_LT(r.max_position, 1e-12);
}

}  // namespace
}  // namespace mocap
