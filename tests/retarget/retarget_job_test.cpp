// SPDX-License-Identifier: MIT
#include "mocap/retarget/retarget_job.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <iostream>

#include "mocap/skeleton/local_to_model_job.h"
#include "retarget_test_util.h"
#include "test_math.h"

namespace mocap::retarget {
namespace {

using test::ErrorStats;
using test::LoadShared;

// Source and target positions compared after retargeting a motion onto the same rig: the
// two differ only by double rounding in a few quaternion products per joint.
constexpr double kIdentityTol = 1e-9;
// Scaled copies: same, relative to the motion's extent.
constexpr double kScaledRelTol = 1e-6;
// Acceptance bounds for model-space bone directions on foreign rigs.
constexpr double kMeanDirectionDeg = 2.0;
constexpr double kMaxDirectionDeg = 10.0;

void ExpectSameMotion(const Skeleton& s, const Clip& a, const Clip& b, double pos_tol, double scale_b = 1.0) {
  ASSERT_EQ(a.frame_count, b.frame_count);
  std::vector<Vec3> ja, ea, jb, eb;
  ErrorStats pos, rot;
  for (int64_t f = 0; f < a.frame_count; ++f) {
    FramePositions(s, a, f, ja, ea);
    FramePositions(s, b, f, jb, eb);
    for (size_t j = 0; j < ja.size(); ++j) pos.Add((scale_b * ja[j] - jb[j]).norm(), s.names[j]);
    for (int32_t j = 0; j < s.joint_count(); ++j) {
      rot.Add(RotationAngle(a.rotations[a.index(f, j)], b.rotations[b.index(f, j)]), s.names[static_cast<size_t>(j)]);
    }
  }
  std::cout << "position error " << pos.Summary() << "\nlocal rotation error (rad) " << rot.Summary() << "\n";
  EXPECT_LE(pos.max, pos_tol) << pos.Summary();
  EXPECT_LE(rot.max, test::kAngleTolRad) << rot.Summary();
}

TEST(Retargeter, OwnSkeletonIsIdentity) {
  MOCAP_REQUIRE_SHARED();
  auto m = LoadShared("bvh/cmu_cgspeed/01_01.bvh");
  ASSERT_TRUE(m);
  const JointMap map = BuildJointMap(m->skeleton, m->skeleton);
  EXPECT_TRUE(map.unmapped_target.empty());
  const Retargeter rt(m->skeleton, m->skeleton, map);
  const RetargetResult r = rt.Run(m->clip, RetargetOptions{});
  EXPECT_EQ(r.clip.Validate(m->skeleton), "");
  EXPECT_NEAR(r.root_scale, 1.0, 1e-12);
  ExpectSameMotion(m->skeleton, m->clip, r.clip, kIdentityTol);
}

TEST(Retargeter, ScaledCopyGivesScaledPositions) {
  MOCAP_REQUIRE_SHARED();
  auto m = LoadShared("bvh/cmu_cgspeed/01_01.bvh");
  ASSERT_TRUE(m);
  constexpr double kScale = 2.5;
  Skeleton big = m->skeleton;
  for (Transform& t : big.rest_local) t.translation *= kScale;
  for (EndSite& e : big.end_sites) e.offset *= kScale;
  const JointMap map = BuildJointMap(m->skeleton, big);
  const Retargeter rt(m->skeleton, big, map);
  const RetargetResult r = rt.Run(m->clip, RetargetOptions{});
  EXPECT_NEAR(r.root_scale, kScale, 1e-12);
  const double extent = kScale * MotionExtent(m->skeleton, m->clip).diagonal;
  // Compare with the source scaled: positions of `big` driven by r.clip vs kScale * source.
  ASSERT_EQ(r.clip.frame_count, m->clip.frame_count);
  ErrorStats pos;
  std::vector<Vec3> ja, ea, jb, eb;
  for (int64_t f = 0; f < m->clip.frame_count; ++f) {
    FramePositions(m->skeleton, m->clip, f, ja, ea);
    FramePositions(big, r.clip, f, jb, eb);
    for (size_t j = 0; j < ja.size(); ++j) pos.Add((kScale * ja[j] - jb[j]).norm(), big.names[j]);
  }
  std::cout << "scaled copy position error " << pos.Summary() << " (extent " << extent << ")\n";
  EXPECT_LE(pos.max, kScaledRelTol * extent) << pos.Summary();
}

// Independent check of the bone directions, with the skeleton module's matrix FK.
ErrorStats DirectionErrors(const Motion& src, const Skeleton& tgt, const Clip& out, const JointMap& map) {
  const std::pair<Role, Role> bones[] = {
      {Role::kLeftUpperArm, Role::kLeftLowerArm},   {Role::kLeftLowerArm, Role::kLeftHand},
      {Role::kRightUpperArm, Role::kRightLowerArm}, {Role::kRightLowerArm, Role::kRightHand},
      {Role::kLeftUpperLeg, Role::kLeftLowerLeg},   {Role::kLeftLowerLeg, Role::kLeftFoot},
      {Role::kRightUpperLeg, Role::kRightLowerLeg}, {Role::kRightLowerLeg, Role::kRightFoot},
      {Role::kLeftFoot, Role::kLeftToes},           {Role::kRightFoot, Role::kRightToes},
      {Role::kNeck, Role::kHead},                   {Role::kLeftShoulder, Role::kLeftUpperArm},
      {Role::kRightShoulder, Role::kRightUpperArm}, {Role::kSpine, Role::kChest},
      {Role::kRightUpperLeg, Role::kLeftUpperLeg}};  // the last one: pelvis orientation
  const auto fs = AnimatedModelTransforms(src.skeleton, src.clip, 0, src.clip.frame_count);
  const auto ft = AnimatedModelTransforms(tgt, out, 0, out.frame_count);
  const size_t js = static_cast<size_t>(src.skeleton.joint_count()), jt = static_cast<size_t>(tgt.joint_count());
  ErrorStats e;
  for (const auto& [a, b] : bones) {
    if (map.source[a] < 0 || map.source[b] < 0 || map.target[a] < 0 || map.target[b] < 0) continue;
    for (int64_t f = 0; f < out.frame_count; ++f) {
      const size_t o_s = static_cast<size_t>(f) * js, o_t = static_cast<size_t>(f) * jt;
      const Vec3 ds = fs[o_s + static_cast<size_t>(map.source[b])].block<3, 1>(0, 3) -
                      fs[o_s + static_cast<size_t>(map.source[a])].block<3, 1>(0, 3);
      const Vec3 dt = ft[o_t + static_cast<size_t>(map.target[b])].block<3, 1>(0, 3) -
                      ft[o_t + static_cast<size_t>(map.target[a])].block<3, 1>(0, 3);
      if (ds.norm() == 0 || dt.norm() == 0) continue;
      e.Add(std::atan2(ds.cross(dt).norm(), ds.dot(dt)) * kRadToDeg, std::string(RoleName(a)) + " frame " + std::to_string(f));
    }
  }
  return e;
}

struct Target {
  const char* name;
  const char* file;  // "makehuman" = the MakeHuman body folder
};

class CrossRig : public ::testing::TestWithParam<Target> {};

TEST_P(CrossRig, BonesPointTheSameWayAndFeetDoNotSkate) {
  MOCAP_REQUIRE_SHARED();
  auto src = LoadShared("bvh/cmu_cgspeed/01_01.bvh");
  ASSERT_TRUE(src);
  std::optional<Skeleton> tgt;
  if (std::string(GetParam().file) == "makehuman") {
    tgt = test::LoadMakeHumanSkeleton();
  } else if (auto m = LoadShared(GetParam().file)) {
    tgt = m->skeleton;
  }
  ASSERT_TRUE(tgt);
  const JointMap map = BuildJointMap(src->skeleton, *tgt);
  const Retargeter rt(src->skeleton, *tgt, map);
  for (FeetMode feet : {FeetMode::kNone, FeetMode::kLock}) {
    RetargetOptions options;
    options.feet = feet;
    const RetargetResult r = rt.Run(src->clip, options);
    ASSERT_EQ(r.clip.Validate(*tgt), "");
    const ErrorStats e = DirectionErrors(*src, *tgt, r.clip, map);
    const DirectionStats lib = BoneDirectionAgreement(src->skeleton, src->clip, *tgt, r.clip, map);
    const char* mode = feet == FeetMode::kLock ? "lock" : "none";
    std::printf("[%s feet=%s] bone direction angle: mean %.4f deg, max %.4f deg (%zu samples, worst %s); "
                "all mapped bones: mean %.4f max %.4f (%lld bones, worst %s)\n",
                GetParam().name, mode, e.mean(), e.max, e.count, e.max_at.c_str(), lib.mean_deg, lib.max_deg,
                static_cast<long long>(lib.bones), lib.worst_bone.c_str());
    std::printf("[%s feet=%s] root scale %.5f, ground offset %.5f, contacts L %lld R %lld frames, IK out of reach %lld; skating "
                "(leg lengths/s): source %.5f, target before %.5f, after %.5f\n",
                GetParam().name, mode, r.root_scale, r.ground_offset, static_cast<long long>(r.feet.contact_frames[0]),
                static_cast<long long>(r.feet.contact_frames[1]), static_cast<long long>(r.feet.ik_unreachable_frames), r.feet.source_skating, r.feet.target_skating_before,
                r.feet.target_skating_after);
    EXPECT_GT(e.count, 0u);
    EXPECT_LE(e.mean(), kMeanDirectionDeg) << e.Summary();
    EXPECT_LE(e.max, kMaxDirectionDeg) << e.Summary();
    EXPECT_LE(lib.mean_deg, kMeanDirectionDeg);
    EXPECT_LE(lib.max_deg, kMaxDirectionDeg);
    EXPECT_GT(r.feet.contact_frames[0] + r.feet.contact_frames[1], 0);
    if (feet == FeetMode::kLock) {
      EXPECT_LE(r.feet.target_skating_after, r.feet.source_skating);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Cmu0101, CrossRig,
                         ::testing::Values(Target{"makehuman", "makehuman"},
                                           Target{"mixamo", "bvh/mixamo/test_freebvh.bvh"},
                                           Target{"rigged_figure", "gltf/RiggedFigure/RiggedFigure.glb"},
                                           Target{"cesium_man", "gltf/CesiumMan/CesiumMan.glb"}),
                         [](const auto& param_info) {
                           std::string n = param_info.param.name;
                           std::erase(n, '_');
                           return n;
                         });

}  // namespace
}  // namespace mocap::retarget

namespace mocap::retarget {
namespace {

// The twist about the bone (degrees, 0 to 180) of a joint's local rotation against its rest
// rotation, the bone being the offset of `child` in the joint's frame.
double TwistDeg(const Skeleton& s, const Clip& clip, int64_t frame, int32_t joint, int32_t child) {
  const Quat relative = s.rest_local[static_cast<size_t>(joint)].rotation.conjugate() * clip.rotations[clip.index(frame, joint)];
  const Vec3 axis = s.rest_local[static_cast<size_t>(child)].translation.normalized();
  return 2 * std::atan2(std::abs(relative.vec().dot(axis)), std::abs(relative.w())) * 180 / kPi;
}

// Bandai-Namco's files lay every chain along one axis at zero rotations (the legs to +x and -x,
// the spine to +x): a rest pose whose bones carry no twist that a standing body's would share.
// The source's reference pose is then a standing frame of the clip, and the thighs of the
// MakeHuman body turn about themselves as little as a person's do (from the rest pose they
// turned 107 to 170 degrees on average).
TEST(Retargeter, ASourceRestPoseThatIsNoStandingBodyUsesAStandingFrame) {
  MOCAP_REQUIRE_SHARED();
  const std::optional<Skeleton> body = test::LoadMakeHumanSkeleton();
  ASSERT_TRUE(body);
  for (const char* file : {"bvh/bandai_namco/dataset-1_bow_masculinity_001.bvh",
                           "bvh/bandai_namco/dataset-2_wave-left-hand_active_011.bvh"}) {
    SCOPED_TRACE(file);
    auto src = LoadShared(file);
    ASSERT_TRUE(src);
    const JointMap map = BuildJointMap(src->skeleton, *body);
    EXPECT_GT(StandingPoseAngle(map.source, src->skeleton, nullptr, -1), kMaxStandingAngleDeg);
    EXPECT_LT(StandingPoseAngle(map.source, src->skeleton, &src->clip, 0), kMaxStandingAngleDeg);
    const RetargetResult r = Retargeter(src->skeleton, *body, map, src->clip).Run(src->clip, {});
    ASSERT_EQ(r.clip.Validate(*body), "");
    bool noted = false;
    for (const Diagnostic& d : r.diagnostics.items()) noted |= d.message.find("is its reference pose") != std::string::npos;
    EXPECT_TRUE(noted);
    for (const char* side : {"L", "R"}) {
      const auto thigh = body->FindJoint(std::string("upperleg01.") + side);
      const auto child = body->FindJoint(std::string("upperleg02.") + side);
      ASSERT_TRUE(thigh && child);
      double sum = 0, most = 0;
      for (int64_t f = 0; f < r.clip.frame_count; ++f) {
        const double t = TwistDeg(*body, r.clip, f, *thigh, *child);
        sum += t;
        most = std::max(most, t);
      }
      const double mean = sum / static_cast<double>(r.clip.frame_count);
      std::printf("[bandai twist] %s thigh %s: mean %.1f max %.1f deg over %lld frames\n", file, side, mean, most,
                  static_cast<long long>(r.clip.frame_count));
      EXPECT_LT(mean, 25.0) << side;
      EXPECT_LT(most, 60.0) << side;
    }
    // Without the clip the rest pose stays the reference, and the thighs turn far (the bound
    // above would fail): what the reference pose is for.
    const RetargetResult from_rest = Retargeter(src->skeleton, *body, map).Run(src->clip, {});
    const auto thigh = body->FindJoint("upperleg01.L"), child = body->FindJoint("upperleg02.L");
    double sum = 0;
    for (int64_t f = 0; f < from_rest.clip.frame_count; ++f) sum += TwistDeg(*body, from_rest.clip, f, *thigh, *child);
    EXPECT_GT(sum / static_cast<double>(from_rest.clip.frame_count), 60.0);
  }
}

}  // namespace
}  // namespace mocap::retarget
