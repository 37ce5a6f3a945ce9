// SPDX-License-Identifier: MIT
#include "mocap/retarget/motion_driver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>

#include "mocap/skeleton/local_to_model_job.h"

namespace mocap::retarget {
namespace {

// A chain of joints "a", "b", "c", ... with the given rest offsets from the parent.
Skeleton Chain(std::initializer_list<Vec3> offsets) {
  Skeleton s;
  const char* names[] = {"a", "b", "c", "d"};
  int32_t parent = -1;
  for (const Vec3& offset : offsets) {
    Transform t;
    t.translation = offset;
    parent = s.AddJoint(names[s.joint_count()], parent, t);
  }
  return s;
}

TEST(MotionDriver, DirectModeReproducesTheMotionOnItsOwnSkeleton) {
  const Skeleton s = Chain({Vec3::Zero(), Vec3(2, 0, 0)});
  Motion m{s, Clip::AtRest(s, 3, 0.5)};
  m.clip.rotations[m.clip.index(2, 1)] = Quat(Eigen::AngleAxisd(1.0, Vec3::UnitZ()));
  MotionDriver d;
  DriveReport report;
  Diagnostics diagnostics;
  ASSERT_TRUE(d.Init(s, m, DriveOptions{}, report, diagnostics)) << diagnostics.FormatAll();
  EXPECT_EQ(report.mode, DriveMode::kDirect);
  std::vector<Mat4> model;
  d.Evaluate(1.0, model);
  const auto expect = AnimatedModelTransforms(s, m.clip, 2, 3);
  EXPECT_LT((model[1] - expect[1]).norm(), 1e-12);
  d.Evaluate(0.75, model);  // halfway between frames 1 and 2: slerp to 0.5 rad
  EXPECT_NEAR(std::atan2(model[1](1, 0), model[1](0, 0)), 0.5, 1e-12);
}

TEST(MotionDriver, WorldDeltaCarriesRotationsAcrossAxisSystems) {
  // Source: the same bones in a Z-up, doubled-length frame (x, y, z)_src = 2 (x, -z, y); the
  // third joint, off the line in both skeletons, makes the axis fit non-degenerate.
  const Skeleton tgt = Chain({Vec3::Zero(), Vec3(2, 0, 0), Vec3(0, 2, 0)});
  const Skeleton src = Chain({Vec3::Zero(), Vec3(4, 0, 0), Vec3(0, 0, 4)});
  // Bend the source's joint b by 90 degrees about the source's z (= target y).
  Motion m{src, Clip::AtRest(src, 1, 1.0)};
  m.clip.rotations[m.clip.index(0, 1)] = Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()));
  MotionDriver d;
  DriveReport report;
  Diagnostics diagnostics;
  ASSERT_TRUE(d.Init(tgt, m, DriveOptions{}, report, diagnostics)) << diagnostics.FormatAll();
  EXPECT_EQ(report.mode, DriveMode::kWorldDelta);
  EXPECT_NEAR(report.scale, 0.5, 1e-9);
  std::vector<Mat4> model;
  d.Evaluate(0, model);
  // Target rotation of b: 90 degrees about target y (source z maps to target y).
  const Mat3 expected = Eigen::AngleAxisd(kPi / 2, Vec3::UnitY()).toRotationMatrix();
  EXPECT_LT((model[1].topLeftCorner<3, 3>() - expected).norm(), 1e-9);
}

TEST(MotionDriver, NoMatchingNameIsAMappingError) {
  const Skeleton s = Chain({Vec3::Zero()});
  Skeleton other;
  other.AddJoint("x", -1, Transform{});
  const Motion m{other, Clip::AtRest(other, 1, 1.0)};
  MotionDriver d;
  DriveReport report;
  Diagnostics diagnostics;
  EXPECT_FALSE(d.Init(s, m, DriveOptions{}, report, diagnostics));
  ASSERT_EQ(diagnostics.error_count(), 1u);
  EXPECT_EQ(diagnostics.items()[0].code, DiagCode::kRetargetMapping);
  EXPECT_EQ(diagnostics.items()[0].message, "no joint name of the motion matches the mesh skeleton");
}

}  // namespace
}  // namespace mocap::retarget
