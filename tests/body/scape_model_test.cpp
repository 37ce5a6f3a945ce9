// SPDX-License-Identifier: MIT
// ScapeModel invariants: each violation is found, with the field and element that locate it and
// a message naming it; the rigid model built from a skinned mesh takes its parts from the
// dominant joints.
#include "mocap/body/scape_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "mocap/skeleton/local_to_model_job.h"
#include "scape_test_mesh.h"

namespace mocap::body {
namespace {

using test::MakeLimbModel;

struct Breakage {
  const char* what;
  std::function<void(ScapeModel&)> apply;
  ScapeField field;
  size_t element;
  const char* message_part;
};

TEST(ScapeModel, LimbIsValid) { EXPECT_EQ(MakeLimbModel().Validate(), ""); }

TEST(ScapeModel, FindsEachViolationWithItsLocation) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Breakage> cases = {
      {"skeleton", [](ScapeModel& m) { m.skeleton.parents[1] = 5; }, ScapeField::kSkeleton, 0, "skeleton"},
      {"nan position", [&](ScapeModel& m) { m.template_positions[7] = nan; }, ScapeField::kTemplatePositions, 7,
       "non-finite"},
      {"short positions", [](ScapeModel& m) { m.template_positions.pop_back(); }, ScapeField::kTemplatePositions, 0,
       "3 per vertex"},
      {"index", [](ScapeModel& m) { m.triangles[10] = 100000; }, ScapeField::kTriangles, 10, "vertex 100000"},
      {"repeated", [](ScapeModel& m) { m.triangles[5] = m.triangles[3]; }, ScapeField::kTriangles, 5, "twice"},
      {"unused vertex",
       [](ScapeModel& m) {
         m.template_positions.insert(m.template_positions.end(), {0, 0, 0});
       },
       ScapeField::kTemplatePositions, 3 * 156, "vertex 156 lies in no triangle"},
      {"parts size", [](ScapeModel& m) { m.triangle_parts.pop_back(); }, ScapeField::kTriangleParts, 0,
       "triangle parts"},
      {"part index", [](ScapeModel& m) { m.triangle_parts[4] = 2; }, ScapeField::kTriangleParts, 4, "part 2 of 2"},
      {"driving joint", [](ScapeModel& m) { m.parts[1].driving_joint = 2; }, ScapeField::kParts, 1, "driving joint 2"},
      {"regression joint", [](ScapeModel& m) { m.parts[0].regression_joints[1] = -2; }, ScapeField::kParts, 0,
       "regression joint -2"},
      {"same regression joint",
       [](ScapeModel& m) {
         m.parts[0].regression_joints = {1, 1};
       },
       ScapeField::kParts, 0, "twice"},
      {"part name", [](ScapeModel& m) { m.parts[1].name = "upper"; }, ScapeField::kParts, 1, "named twice"},
      {"regression size", [](ScapeModel& m) { m.pose_regression.resize(10); }, ScapeField::kPoseRegression, 0,
       "expected 18144"},
      {"regression nan", [&](ScapeModel& m) { m.pose_regression[99] = nan; }, ScapeField::kPoseRegression, 99,
       "non-finite"},
      {"mean size", [](ScapeModel& m) { m.shape.mean.push_back(1); }, ScapeField::kShapeMean, 0, "shape mean"},
      {"components size", [](ScapeModel& m) { m.shape.variances = {1.0}; }, ScapeField::kShapeComponents, 0,
       "expected 2592"},
      {"component inf",
       [](ScapeModel& m) {
         m.shape.variances = {1.0};
         m.shape.components.assign(m.shape.mean.size(), 0.0);
         m.shape.components[12] = std::numeric_limits<double>::infinity();
       },
       ScapeField::kShapeComponents, 12, "non-finite"},
      {"negative variance",
       [](ScapeModel& m) {
         m.shape.variances = {-1.0};
         m.shape.components.assign(m.shape.mean.size(), 0.0);
       },
       ScapeField::kShapeVariances, 0, "negative"},
  };
  for (const Breakage& c : cases) {
    ScapeModel m = MakeLimbModel();
    c.apply(m);
    const std::optional<ScapeModelIssue> issue = FindScapeModelIssue(m);
    ASSERT_TRUE(issue) << c.what;
    EXPECT_EQ(issue->field, c.field) << c.what << ": " << issue->message;
    EXPECT_EQ(issue->element, c.element) << c.what << ": " << issue->message;
    EXPECT_NE(issue->message.find(c.message_part), std::string::npos) << c.what << ": " << issue->message;
    EXPECT_EQ(m.Validate(), issue->message);
  }
}

// A limb skinned to its two joints: the lower rings weigh on "upper", the upper rings on "lower",
// with a blend across the middle ring.
skin::SkinnedMesh SkinnedLimb(const ScapeModel& limb) {
  skin::SkinnedMesh s;
  for (double x : limb.template_positions) s.mesh.positions.push_back(static_cast<float>(x));
  s.mesh.triangles = limb.triangles;
  s.binding.joints = {0, 1};
  for (const Mat4& m : RestModelTransforms(limb.skeleton)) s.binding.inverse_bind.push_back(m.inverse());
  std::vector<std::vector<std::pair<uint16_t, float>>> lists(limb.vertex_count());
  for (size_t v = 0; v < lists.size(); ++v) {
    const double y = limb.template_positions[3 * v + 1] - 1.0;  // 0 .. 1 along the limb
    const float lower = static_cast<float>(std::clamp((y - 0.4) / 0.2, 0.0, 1.0));
    lists[v] = {{0, 1 - lower}, {1, lower}};
  }
  s.binding.influences = skin::InfluencesFromLists(lists);
  return s;
}

TEST(RigidScapeModel, PartsFollowTheDominantJoints) {
  const ScapeModel limb = MakeLimbModel();
  const ParseResult<ScapeModel> rigid = RigidScapeModel(limb.skeleton, SkinnedLimb(limb));
  ASSERT_TRUE(rigid.ok()) << rigid.diagnostics.FormatAll();
  const ScapeModel& m = *rigid.value;
  ASSERT_EQ(m.parts.size(), 2u);
  EXPECT_EQ(m.parts[0].name, "upper");
  EXPECT_EQ(m.parts[0].driving_joint, 0);
  EXPECT_EQ(m.parts[0].regression_joints, (std::array<int32_t, 2>{0, 1}));
  EXPECT_EQ(m.parts[1].regression_joints, (std::array<int32_t, 2>{1, -1}));
  // The limb's own split is at mid-height too, where the blend crosses 1/2.
  EXPECT_EQ(m.triangle_parts, limb.triangle_parts);
  EXPECT_EQ(m.pose_regression, IdentityPoseRegression(m.triangle_count()));
  EXPECT_EQ(m.shape.mean, IdentityShapeBasis(m.triangle_count()).mean);
  for (size_t i = 0; i < m.template_positions.size(); ++i) {
    EXPECT_EQ(m.template_positions[i], static_cast<double>(static_cast<float>(limb.template_positions[i])));
  }
}

TEST(RigidScapeModel, RefusesABindPoseOtherThanTheRest) {
  const ScapeModel limb = MakeLimbModel();
  skin::SkinnedMesh s = SkinnedLimb(limb);
  s.binding.inverse_bind[1](1, 3) += 0.01;
  const ParseResult<ScapeModel> rigid = RigidScapeModel(limb.skeleton, s);
  ASSERT_FALSE(rigid.ok());
  EXPECT_EQ(rigid.diagnostics.items()[0].code, DiagCode::kBodyModelData);
  EXPECT_NE(rigid.diagnostics.items()[0].message.find("'lower' is not the skeleton's rest pose"), std::string::npos);
}

TEST(RigidScapeModel, RefusesATriangleWithoutWeights) {
  const ScapeModel limb = MakeLimbModel();
  skin::SkinnedMesh s = SkinnedLimb(limb);
  std::vector<std::vector<std::pair<uint16_t, float>>> lists(limb.vertex_count(), {{0, 1.0f}});
  for (uint32_t v : {limb.triangles[0], limb.triangles[1], limb.triangles[2]}) lists[v] = {};
  s.binding.influences = skin::InfluencesFromLists(lists);
  const ParseResult<ScapeModel> rigid = RigidScapeModel(limb.skeleton, s);
  ASSERT_FALSE(rigid.ok());
  EXPECT_NE(rigid.diagnostics.items()[0].message.find("triangle 0 has no skin weight"), std::string::npos);
}

}  // namespace
}  // namespace mocap::body
