// SPDX-License-Identifier: MIT
#include "mocap/skeleton/coordinate_system.h"

#include <gtest/gtest.h>

#include <vector>

#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/euler.h"
#include "mocap/skeleton/local_to_model_job.h"

namespace mocap {
namespace {

std::vector<AxisSystem> AllAxisSystems() {
  std::vector<AxisSystem> all;
  for (int u = 0; u < 6; ++u) {
    for (int f = 0; f < 6; ++f) {
      for (Handedness h : {Handedness::kRight, Handedness::kLeft}) {
        AxisSystem a{static_cast<Axis>(u), static_cast<Axis>(f), h};
        if (a.valid()) all.push_back(a);
      }
    }
  }
  return all;
}

// A three-joint chain with a rest rotation, an animated root and a non-uniform scale.
Motion TestMotion() {
  Motion m;
  Transform root;
  root.translation = Vec3(1.0, 2.0, 3.0);
  root.rotation = QuatFromEuler(Vec3(0.1, 0.2, 0.3), EulerOrder::kZXY);
  m.skeleton.AddJoint("root", -1, root);
  Transform mid;
  mid.translation = Vec3(0.0, 4.0, 0.5);
  mid.rotation = QuatFromEuler(Vec3(-0.4, 0.0, 0.25), EulerOrder::kXYZ);
  m.skeleton.AddJoint("mid", 0, mid);
  Transform tip;
  tip.translation = Vec3(0.3, 0.0, 2.0);
  m.skeleton.AddJoint("tip", 1, tip);
  m.skeleton.end_sites.push_back(EndSite{2, Vec3(0.0, 1.0, 0.0), "tip_end"});
  m.clip = Clip::AtRest(m.skeleton, 3, 1.0 / 30);
  m.clip.scales.assign(m.clip.rotations.size(), Vec3(1.0, 2.0, 0.5));
  for (int64_t f = 0; f < 3; ++f) {
    m.clip.translation_key(f, 0) = Vec3(0.5 * f, 1.0, -2.0 * f);
    m.clip.rotations[m.clip.index(f, 1)] = QuatFromEuler(Vec3(0.3 * f, -0.2, 0.7), EulerOrder::kYZX);
  }
  return m;
}

std::vector<Mat4> WorldAt(const Motion& m, int64_t frame) {
  std::vector<Transform> local;
  for (int32_t j = 0; j < m.skeleton.joint_count(); ++j) local.push_back(m.clip.Local(frame, j));
  std::vector<Mat4> model(local.size());
  LocalToModelJob job{m.skeleton.parents, local, model};
  job.Run();
  return model;
}

TEST(CoordinateSystem, ZUpToGltfIsXZMinusY) {
  // Blender's glTF exporter: (x, y, z) in Blender (Z up, -Y forward) is (x, z, -y) in glTF.
  const Mat3 c = AxisChange(AxisSystem{Axis::kPosZ, Axis::kNegY, Handedness::kRight}, kGltfAxes);
  Mat3 expected;
  expected << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  EXPECT_EQ(c, expected);
  EXPECT_EQ(DefaultForward(Axis::kPosZ), Axis::kNegY);
}

TEST(CoordinateSystem, EveryAxisChangeIsASignedPermutationAndInvertsExactly) {
  const std::vector<AxisSystem> all = AllAxisSystems();
  ASSERT_EQ(all.size(), 48u);  // 6 up x 4 forward x 2 handedness
  for (const AxisSystem& a : all) {
    for (const AxisSystem& b : all) {
      const Mat3 ab = AxisChange(a, b);
      EXPECT_EQ(ab.cwiseAbs().colwise().sum(), Eigen::RowVector3d::Ones());
      EXPECT_EQ(AxisChange(b, a) * ab, Mat3::Identity());
      EXPECT_EQ(ab.determinant() < 0, a.handedness != b.handedness);
      // Up maps to up and forward to forward.
      EXPECT_EQ(ab * AxisVector(a.up), AxisVector(b.up));
      EXPECT_EQ(ab * AxisVector(a.forward), AxisVector(b.forward));
    }
  }
}

TEST(CoordinateSystem, QuaternionConjugationMatchesTheMatrixForm) {
  const Quat q = QuatFromEuler(Vec3(0.3, -1.1, 2.0), EulerOrder::kZYX);
  for (const AxisSystem& a : AllAxisSystems()) {
    CoordinateChange change;
    change.axes = AxisChange(a, kGltfAxes);
    Transform t;
    t.rotation = q;
    const Mat3 expected = change.axes * q.toRotationMatrix() * change.axes.transpose();
    EXPECT_TRUE(change.Apply(t).rotation.toRotationMatrix().isApprox(expected, 1e-14)) << AxisSystemName(a);
  }
}

TEST(CoordinateSystem, ChangeCoordinatesMapsEveryWorldTransform) {
  for (const AxisSystem& axes : AllAxisSystems()) {
    Motion m = TestMotion();
    m.skeleton.coords.meters_per_unit = 0.01;
    m.skeleton.coords.unit_origin = Origin::kOption;
    m.skeleton.coords.axes = axes;
    m.skeleton.coords.axes_origin = Origin::kOption;
    const Motion before = m;
    const CoordinateChange change = ChangeCoordinates(m, CoordinateSystem::Gltf());
    EXPECT_DOUBLE_EQ(change.scale, 0.01);
    EXPECT_EQ(m.skeleton.coords.meters_per_unit, 1.0);
    for (int64_t f = 0; f < 3; ++f) {
      const std::vector<Mat4> w0 = WorldAt(before, f), w1 = WorldAt(m, f);
      for (size_t j = 0; j < w0.size(); ++j) {
        EXPECT_TRUE(w1[j].isApprox(change.Apply(w0[j]), 1e-12)) << AxisSystemName(axes) << " joint " << j;
      }
    }
    EXPECT_TRUE(m.skeleton.end_sites[0].offset.isApprox(change.Point(before.skeleton.end_sites[0].offset)));
    // And back: the original values, up to rounding.
    ChangeCoordinates(m, before.skeleton.coords);
    for (size_t i = 0; i < m.clip.rotations.size(); ++i) {
      EXPECT_TRUE(m.clip.rotations[i].coeffs().isApprox(before.clip.rotations[i].coeffs(), 1e-15));
      const int64_t f = static_cast<int64_t>(i) / m.clip.joint_count;
      const int32_t j = static_cast<int32_t>(static_cast<int64_t>(i) % m.clip.joint_count);
      EXPECT_TRUE(m.clip.translation(f, j).isApprox(before.clip.translation(f, j), 1e-14));
      EXPECT_EQ(m.clip.scales[i], before.clip.scales[i]);
    }
  }
}

TEST(CoordinateSystem, UnknownUnitIsNotScaled) {
  Motion m = TestMotion();
  const Motion before = m;
  const CoordinateChange change = ChangeCoordinates(m, CoordinateSystem::Gltf());
  EXPECT_EQ(change.scale, 1.0);
  EXPECT_TRUE(change.is_identity());
  EXPECT_EQ(m.clip.translation_keys, before.clip.translation_keys);
  EXPECT_EQ(m.clip.static_translations, before.clip.static_translations);
  EXPECT_EQ(m.skeleton.coords.meters_per_unit, 1.0);  // the values are taken as metres
}

TEST(CoordinateSystem, UnitsParseAndName) {
  EXPECT_DOUBLE_EQ(*ParseUnit("m"), 1.0);
  EXPECT_DOUBLE_EQ(*ParseUnit("CM"), 0.01);
  EXPECT_DOUBLE_EQ(*ParseUnit("mm"), 0.001);
  EXPECT_DOUBLE_EQ(*ParseUnit("in"), 0.0254);
  EXPECT_DOUBLE_EQ(*ParseUnit("ft"), 0.3048);
  EXPECT_DOUBLE_EQ(*ParseUnit("0.0254"), 0.0254);
  EXPECT_FALSE(ParseUnit("auto"));
  EXPECT_FALSE(ParseUnit("-1"));
  EXPECT_FALSE(ParseUnit("0"));
  EXPECT_FALSE(ParseUnit("furlong"));
  EXPECT_EQ(UnitName(0.01), "cm");
  EXPECT_EQ(UnitName(0.0254), "in");
  EXPECT_EQ(UnitName(0.0564444444444), "0.0564444444 m");
  // CMU FAQ: metres = value * (1/0.45) * 2.54/100 = value * 0.056444.
  EXPECT_NEAR(AsfLengthToMetersPerUnit(0.45), 0.056444, 1e-6);
  EXPECT_NEAR(MetersPerUnitToAsfLength(AsfLengthToMetersPerUnit(0.45)), 0.45, 1e-15);
  EXPECT_NEAR(MetersPerUnitToAsfLength(1.0), 0.0254, 1e-15);
}

TEST(CoordinateSystem, AxesParse) {
  EXPECT_EQ(ParseAxis("z"), Axis::kPosZ);
  EXPECT_EQ(ParseAxis("+Y"), Axis::kPosY);
  EXPECT_EQ(ParseAxis("-x"), Axis::kNegX);
  EXPECT_FALSE(ParseAxis("w"));
  EXPECT_FALSE(ParseAxis("xy"));
  EXPECT_FALSE((AxisSystem{Axis::kPosY, Axis::kNegY, Handedness::kRight}.valid()));
}

TEST(CoordinateSystem, RestHeightAlongTheUpAxis) {
  Motion m = TestMotion();
  const double y_height = RestHeight(m);
  Motion z = m;
  AxisSystem z_up{Axis::kPosZ, Axis::kNegY, Handedness::kRight};
  CoordinateSystem target = z.skeleton.coords;
  target.axes = z_up;
  ChangeCoordinates(z, target);
  EXPECT_NEAR(RestHeight(z), y_height, 1e-12);
  EXPECT_GT(y_height, 4.0);
}

}  // namespace
}  // namespace mocap
