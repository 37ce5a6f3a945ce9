// SPDX-License-Identifier: MIT
#include "mocap/skin/skin_weights.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skin/auto_weights.h"
#include "skin_test_rig.h"

namespace mocap::skin {
namespace {

VariableInfluences Rows(const std::vector<std::vector<std::pair<uint16_t, float>>>& rows) {
  VariableInfluences v;
  v.offsets.push_back(0);
  for (const auto& r : rows) {
    for (const auto& [j, w] : r) {
      v.joints.push_back(j);
      v.weights.push_back(w);
    }
    v.offsets.push_back(static_cast<uint32_t>(v.joints.size()));
  }
  return v;
}

TEST(ToFixed, TruncatesSortsPadsAndRenormalizes) {
  const auto in = Rows({{{3, 0.1f}, {1, 0.5f}, {2, 0.3f}, {0, 0.1f}}, {{4, 1.0f}}, {{2, 0.25f}, {5, 0.25f}}});
  WeightReport r;
  const FixedInfluences f = ToFixed(in, 2, 6, r);
  ASSERT_EQ(f.vertex_count(), 3u);
  EXPECT_EQ(f.joints[0], 1);
  EXPECT_EQ(f.joints[1], 2);
  EXPECT_NEAR(f.weights[0], 0.625f, 1e-7);
  EXPECT_NEAR(f.weights[1], 0.375f, 1e-7);
  EXPECT_EQ(f.weights[3], 0.f);  // padding
  EXPECT_EQ(r.vertices_truncated, 1u);
  EXPECT_NEAR(r.max_truncated_weight, 0.2, 1e-6);
  EXPECT_EQ(r.vertices_renormalized, 2u);  // vertex 0 after truncation, vertex 2 (sum 0.5)
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(ValidateWeights(f, 6).ok());
  EXPECT_NE(r.Summary().find("truncated"), std::string::npos);
}

TEST(ToFixed, ReportsInvalidWeightsAndNeverHidesThem) {
  const auto in = Rows({{{0, std::numeric_limits<float>::quiet_NaN()}, {1, 1.f}}, {{0, -0.5f}}, {{9, 1.f}}, {}});
  WeightReport r;
  const FixedInfluences f = ToFixed(in, 4, 2, r);
  EXPECT_EQ(r.non_finite_or_negative, 2u);
  EXPECT_EQ(r.joint_out_of_range, 1u);
  EXPECT_EQ(r.vertices_without_weights, 3u);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(f.weights[0], 1.f);  // the valid influence of vertex 0 survives
  const WeightReport v = ValidateWeights(f, 2);
  EXPECT_EQ(v.vertices_without_weights, 3u);
}

TEST(ToFixed, MergesDuplicateJointsAndRejectsBadShapes) {
  WeightReport r;
  const FixedInfluences f = ToFixed(Rows({{{1, 0.25f}, {1, 0.25f}, {0, 0.5f}}}), 4, 2, r);
  EXPECT_EQ(r.duplicate_joints, 1u);
  EXPECT_NEAR(f.weights[0] + f.weights[1], 1.f, 1e-7);
  WeightReport bad;
  ToFixed(Rows({{{0, 1.f}}}), 9, 1, bad);
  EXPECT_TRUE(bad.size_mismatch);
  VariableInfluences broken = Rows({{{0, 1.f}}});
  broken.offsets.back() = 5;
  WeightReport bad2;
  ToFixed(broken, 4, 1, bad2);
  EXPECT_TRUE(bad2.size_mismatch);
}

TEST(ToVariable, RoundTripsThroughFixed) {
  const auto in = Rows({{{2, 0.75f}, {0, 0.25f}}, {{1, 1.f}}});
  WeightReport r;
  const VariableInfluences back = ToVariable(ToFixed(in, 4, 3, r));
  EXPECT_EQ(back.offsets, in.offsets);
  EXPECT_EQ(back.joints, in.joints);
  EXPECT_EQ(back.weights, in.weights);
}

TEST(ValidateWeights, FlagsSumsOffByMoreThanTolerance) {
  FixedInfluences f;
  f.influences_per_vertex = 2;
  f.joints = {0, 1, 0, 1};
  f.weights = {0.5f, 0.5f, 0.5f, 0.49f};
  const WeightReport r = ValidateWeights(f, 2);
  EXPECT_EQ(r.vertices_not_normalized, 1u);
  EXPECT_FALSE(r.ok());
}

Skeleton TwoBoneX() {
  Skeleton s;
  Transform t;
  s.AddJoint("a", -1, t);
  t.translation = Vec3(2, 0, 0);
  s.AddJoint("b", 0, t);
  s.end_sites.push_back({1, Vec3(2, 0, 0), ""});
  return s;
}

TEST(AutoWeights, RigidPicksNearestSegmentAndSmoothIsConvex) {
  const Skeleton s = TwoBoneX();
  const auto rest = RestModelTransforms(s);
  const auto segments = BoneSegments(s, rest);
  ASSERT_EQ(segments.size(), 2u);
  const test::Cylinder c = test::MakeCylinder(21, 16);
  const FixedInfluences rigid = AutoRigidWeights(c.mesh, segments);
  AutoWeightOptions o;
  o.influences = 2;
  const FixedInfluences smooth = AutoSmoothWeights(c.mesh, segments, o);
  EXPECT_TRUE(ValidateWeights(rigid, 2).ok());
  EXPECT_TRUE(ValidateWeights(smooth, 2).ok());
  for (size_t v = 0; v < c.mesh.vertex_count(); ++v) {
    const float x = c.mesh.positions[3 * v];
    if (x < 1.9f) {
      EXPECT_EQ(rigid.joints[v], 0);
    }
    if (x > 2.1f) {
      EXPECT_EQ(rigid.joints[v], 1);
    }
    EXPECT_GE(smooth.weights[2 * v], smooth.weights[2 * v + 1]);
  }
  // Binding: bind pose = rest, so skinning at rest is the identity.
  const SkinBinding b = BindToSkeleton(s, rest, smooth);
  EXPECT_EQ(b.influences.vertex_count(), c.mesh.vertex_count());
  EXPECT_LT((b.inverse_bind[1] * rest[1] - Mat4::Identity()).norm(), 1e-15);
}

}  // namespace
}  // namespace mocap::skin
