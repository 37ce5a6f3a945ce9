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

// B as a float32 file holds A: rotations and translations rounded to float32, frame time
// written as 0.0333333 (a rounded 1/30).
Motion Float32Copy(const Motion& a) {
  Motion b = a;
  b.clip.frame_time_s = 0.0333333;
  for (Quat& q : b.clip.rotations) {
    q = QuatFromXYZW(static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()),
                     static_cast<float>(q.w()));
  }
  for (Vec3& t : b.clip.translation_keys) t = t.cast<float>().cast<double>();
  for (Vec3& t : b.clip.static_translations) t = t.cast<float>().cast<double>();
  return b;
}

void ExpectSameFigures(const DiffReport& ab, const DiffReport& ba) {
  EXPECT_EQ(ab.frames_compared, ba.frames_compared);
  EXPECT_EQ(ab.interpolated_a, ba.interpolated_b);
  EXPECT_EQ(ab.interpolated_b, ba.interpolated_a);
  EXPECT_EQ(ab.max_position, ba.max_position);
  EXPECT_NEAR(ab.max_world_rotation_deg, ba.max_world_rotation_deg, 1e-12);
  EXPECT_NEAR(ab.max_local_rotation_deg, ba.max_local_rotation_deg, 1e-12);
  EXPECT_EQ(ab.worst_joint, ba.worst_joint);
  ASSERT_EQ(ab.joints.size(), ba.joints.size());
  for (size_t p = 0; p < ab.joints.size(); ++p) {
    EXPECT_EQ(ab.joints[p].max_position, ba.joints[p].max_position) << ab.joints[p].name_a;
    EXPECT_EQ(ab.joints[p].mean_position, ba.joints[p].mean_position) << ab.joints[p].name_a;
  }
}

TEST(DiffMotions, SymmetricAcrossRatesAndFloat32Times) {
  const Motion a = Arm();
  // Float32 storage at (nearly) the same times: every frame pairs with its twin.
  const Motion b = Float32Copy(a);
  const DiffReport ab = DiffMotions(a, b), ba = DiffMotions(b, a);
  EXPECT_EQ(ab.frames_compared, 20);
  EXPECT_FALSE(ab.resampled);
  ExpectSameFigures(ab, ba);
  EXPECT_GT(ab.max_local_rotation_deg, 0.0);
  EXPECT_LT(ab.max_local_rotation_deg, 1e-4);  // float32 quaternions: about 1e-5 degrees
  // Another rate (50 fps, from a float32-rounded start): the union of both frame times, each
  // side interpolated where it has no frame, and still the same figures either way round.
  Motion c = a;
  c.clip = ResampleClip(a.clip, FrameRate::Rational(50, 1), {});
  c.clip.start_time_s = static_cast<float>(1e-7);
  const DiffReport ac = DiffMotions(a, c), ca = DiffMotions(c, a);
  EXPECT_TRUE(ac.resampled);
  EXPECT_GT(ac.interpolated_a, 0);
  EXPECT_GT(ac.interpolated_b, 0);
  EXPECT_GT(ac.frames_compared, 20);
  ExpectSameFigures(ac, ca);
}

TEST(DiffMotions, OneChannelOfOneFrameByOneDegreeIsNamed) {
  const Motion a = Arm();
  Motion b = Float32Copy(a);
  // Frame 7 of "spine": the first (outermost, ZYX) angle one degree more.
  const size_t i = b.clip.index(7, 1);
  Vec3 euler = EulerFromQuat(b.clip.rotations[i], EulerOrder::kZYX);
  euler[2] += 1.0 * kDegToRad;
  b.clip.rotations[i] = QuatFromEuler(euler, EulerOrder::kZYX);
  for (const auto& [ref, other] : {std::pair<const Motion*, const Motion*>{&a, &b}, {&b, &a}}) {
    const DiffReport r = DiffMotions(*ref, *other);
    EXPECT_EQ(r.worst_joint, "spine");
    EXPECT_NEAR(r.max_local_rotation_deg, 1.0, 1e-4);
    ASSERT_EQ(r.joints[1].name_a, "spine");
    EXPECT_EQ(r.joints[1].worst_frame, 7);
    EXPECT_NEAR(r.joints[1].worst_time_s, ref->clip.start_time_s + 7 * ref->clip.frame_time_s, 1e-12);
    EXPECT_LT(r.joints[0].max_local_rotation_deg, 1e-4);  // float32 noise only
  }
}

TEST(DiffMotions, LocalRotationIsRelativeToTheMatchedAncestor) {
  // B has an extra unmatched joint above "hips" that carries hips' rotation (as an ASF root
  // above the bone of a BVH root): world poses agree, and so must the local errors.
  const Motion a = Arm();
  Motion b;
  b.skeleton.AddJoint("root", -1, Transform{});
  for (int32_t j = 0; j < a.skeleton.joint_count(); ++j) {
    b.skeleton.AddJoint(a.skeleton.names[j], j == 0 ? 0 : a.skeleton.parents[j] + 1, a.skeleton.rest_local[j]);
  }
  b.clip = Clip::AtRest(b.skeleton, a.clip.frame_count, a.clip.frame_time_s);
  for (int64_t f = 0; f < a.clip.frame_count; ++f) {
    b.clip.rotations[b.clip.index(f, 0)] = a.clip.rotations[a.clip.index(f, 0)];
    b.clip.rotations[b.clip.index(f, 1)] = QuatIdentity();
    for (int32_t j = 1; j < a.skeleton.joint_count(); ++j) {
      b.clip.rotations[b.clip.index(f, j + 1)] = a.clip.rotations[a.clip.index(f, j)];
    }
  }
  const DiffReport r = DiffMotions(a, b);
  EXPECT_EQ(r.unmatched_b, std::vector<std::string>{"root"});
  EXPECT_LT(r.max_world_rotation_deg, 1e-9);
  EXPECT_LT(r.max_local_rotation_deg, 1e-9);
}

TEST(DiffMotions, DifferentRatesAreComparedAtCommonTimes) {
  const Motion a = Arm();
  Motion b = a;
  b.clip = ResampleClip(a.clip, FrameRate::Rational(60, 1), {});
  const DiffReport r = DiffMotions(a, b);
  EXPECT_TRUE(r.resampled);
  // The union of both frame times: every 60 fps frame (A's 20 among them), A interpolated halfway.
  EXPECT_EQ(r.frames_compared, b.clip.frame_count);
  EXPECT_EQ(r.interpolated_a, b.clip.frame_count - 20);
  EXPECT_EQ(r.interpolated_b, 0);
  EXPECT_LT(r.max_position, 1e-12);
}

}  // namespace
}  // namespace mocap
