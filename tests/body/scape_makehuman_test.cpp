// SPDX-License-Identifier: MIT
// The rigid SCAPE model (Q = I, S = I, dominant-joint parts) of the MakeHuman body
// (shared/data/body_models/makehuman): the acceptance figures of issue 14 on a real template of
// 13,380 vertices and 26,756 triangles.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "mocap/body/scape_body.h"
#include "mocap/body/scape_conventions.h"
#include "mocap/body/scape_training.h"
#include "mocap/formats/makehuman.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "scape_test_mesh.h"
#include "test_data.h"

namespace mocap::body {
namespace {

using test::RestRotations;
using test::TemplateExtent;

constexpr double kExactFraction = 1e-9;  // issue 14: 1e-9 of the template's extent

Vec3 Position(std::span<const double> y, size_t v) { return Vec3(y[3 * v], y[3 * v + 1], y[3 * v + 2]); }

struct MakeHumanScape {
  ScapeModel model;
  std::optional<ScapeSolver> solver;
  std::optional<ScapeBody> body;
};

// Loaded once for the suite (the factorization is the slow part), in place: the body refers to
// the solver, which must not move.
void Load(MakeHumanScape& s) {
  formats::MakeHumanOptions options;
  options.compute_normals = false;
  const auto folder = (mocap::test::SharedData() / "body_models" / "makehuman").string();
  const ParseResult<formats::MakeHumanBody> mh = formats::LoadMakeHuman(formats::MakeHumanFolderPaths(folder), options);
  EXPECT_TRUE(mh.ok()) << mh.diagnostics.FormatAll();
  if (!mh.ok()) return;
  ParseResult<ScapeModel> model = RigidScapeModel(mh.value->skeleton, mh.value->skinned);
  EXPECT_TRUE(model.ok()) << model.diagnostics.FormatAll();
  if (!model.ok()) return;
  s.model = std::move(*model.value);
  const auto start = std::chrono::steady_clock::now();
  std::string error;
  s.solver = ScapeSolver::Factor(s.model, &error);
  EXPECT_TRUE(s.solver) << error;
  if (!s.solver) return;
  std::printf("makehuman scape: %zu vertices, %zu triangles, %zu parts, %zu components, factor nnz %zu, %.0f ms\n",
              s.model.vertex_count(), s.model.triangle_count(), s.model.parts.size(), s.solver->components().size(),
              s.solver->factor_nonzeros(),
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  s.body = ScapeBody::Bind(s.model, *s.solver, {}, &error);
  EXPECT_TRUE(s.body) << error;
}

const MakeHumanScape& Scape() {
  static MakeHumanScape scape;
  static const bool loaded = (Load(scape), true);
  (void)loaded;
  return scape;
}

#define MOCAP_REQUIRE_MAKEHUMAN_SCAPE() \
  MOCAP_REQUIRE_SHARED();               \
  ASSERT_TRUE(Scape().body) << "the MakeHuman SCAPE model did not load"

std::vector<double> Evaluate(const ScapePose& pose) {
  std::vector<double> y(Scape().model.template_positions.size());
  ScapeSolver::Scratch scratch;
  EXPECT_TRUE(Scape().body->Evaluate(pose, y, scratch));
  return y;
}

TEST(ScapeMakeHuman, TemplateIsTheBodyGroup) {
  MOCAP_REQUIRE_MAKEHUMAN_SCAPE();
  EXPECT_EQ(Scape().model.vertex_count(), 13380u);
  EXPECT_EQ(Scape().model.triangle_count(), 26756u);
}

TEST(ScapeMakeHuman, RestPoseReproducesTheTemplate) {
  MOCAP_REQUIRE_MAKEHUMAN_SCAPE();
  const ScapeModel& m = Scape().model;
  const std::vector<double> y = Evaluate({RestRotations(m.skeleton), {}});
  const double tolerance = kExactFraction * TemplateExtent(m);
  double worst = 0;
  for (size_t i = 0; i < y.size(); ++i) worst = std::max(worst, std::abs(y[i] - m.template_positions[i]));
  std::printf("makehuman rest pose: largest error %.3g (tolerance %.3g)\n", worst, tolerance);
  EXPECT_LE(worst, tolerance);
}

TEST(ScapeMakeHuman, GlobalRotationReproducesTheRotatedPlacedTemplate) {
  MOCAP_REQUIRE_MAKEHUMAN_SCAPE();
  const ScapeModel& m = Scape().model;
  std::vector<Quat> rotations = RestRotations(m.skeleton);
  const Quat turn(Eigen::AngleAxisd(1.9, Vec3(0.2, 1, -0.4).normalized()));
  rotations[0] = turn * rotations[0];
  std::vector<Vec3> translations;
  for (const Transform& t : m.skeleton.rest_local) translations.push_back(t.translation);
  translations[0] += Vec3(3, -2, 7);
  const std::vector<double> y = Evaluate({rotations, translations});
  const Vec3 rest_root = m.skeleton.rest_local[0].translation;
  double worst = 0;
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    const Vec3 expected = turn * (Position(m.template_positions, v) - rest_root) + translations[0];
    worst = std::max(worst, (Position(y, v) - expected).norm());
  }
  EXPECT_LE(worst, kExactFraction * TemplateExtent(m));
}

TEST(ScapeMakeHuman, BentElbowKeepsTrianglesAwayFromItRigid) {
  MOCAP_REQUIRE_MAKEHUMAN_SCAPE();
  const ScapeModel& m = Scape().model;
  const auto elbow = m.skeleton.FindJoint("lowerarm01.L"), wrist = m.skeleton.FindJoint("wrist.L");
  ASSERT_TRUE(elbow && wrist);
  // Flex the elbow about an axis across the forearm (a twist about the forearm's own axis would be
  // the axially symmetric mode, which spreads along the whole forearm instead of decaying).
  const std::vector<Mat4> rest = RestModelTransforms(m.skeleton);
  const Vec3 elbow_at = rest[static_cast<size_t>(*elbow)].topRightCorner<3, 1>();
  const Vec3 forearm = rest[static_cast<size_t>(*wrist)].topRightCorner<3, 1>() - elbow_at;
  const Vec3 across =
      rest[static_cast<size_t>(*elbow)].topLeftCorner<3, 3>().transpose() * forearm.cross(Vec3(0, 0, 1)).normalized();
  std::vector<Quat> rotations = RestRotations(m.skeleton);
  rotations[static_cast<size_t>(*elbow)] =
      rotations[static_cast<size_t>(*elbow)] * Quat(Eigen::AngleAxisd(0.5, across));
  const std::vector<double> y = Evaluate({rotations, {}});
  // Strain as in scape_body_test.cpp (the largest Gram-matrix change of a triangle's two edges,
  // relative to its longer rest edge squared), by distance of the triangle's nearest corner from
  // the elbow, in bands of 1 dm (the forearm is about 2.5 dm long, 0.4 dm in radius). Measured:
  // 0.226 within 1 dm, 0.055 at 1-2 dm, 0.032 at 2-3 dm (the wrist), 0.0039 beyond.
  double strain_in_band[4] = {0, 0, 0, 0};
  for (size_t k = 0; k < m.triangle_count(); ++k) {
    const std::array<Vec3, 2> r = TemplateEdges(m.template_positions, m.triangles, k);
    const std::array<Vec3, 2> p = TemplateEdges(y, m.triangles, k);
    double strain = 0, distance = 1e300;
    for (int a = 0; a < 2; ++a) {
      for (int b = a; b < 2; ++b) strain = std::max(strain, std::abs(p[a].dot(p[b]) - r[a].dot(r[b])));
    }
    strain /= std::max(r[0].squaredNorm(), r[1].squaredNorm());
    for (size_t c = 0; c < 3; ++c) {
      distance = std::min(distance, (Position(m.template_positions, m.triangles[3 * k + c]) - elbow_at).norm());
    }
    double& band = strain_in_band[std::min<size_t>(3, static_cast<size_t>(distance))];
    band = std::max(band, strain);
  }
  std::printf("makehuman elbow bent 0.5 rad: strain within 1 dm %.4f, 1-2 dm %.4f, 2-3 dm %.4f, beyond %.4g\n",
              strain_in_band[0], strain_in_band[1], strain_in_band[2], strain_in_band[3]);
  EXPECT_GT(strain_in_band[0], 0.1);  // the bend happened, and the elbow takes it
  EXPECT_LE(strain_in_band[1], 0.07);
  EXPECT_LE(strain_in_band[2], 0.04);
  EXPECT_LE(strain_in_band[3], 0.005);
}


TEST(ScapeMakeHuman, MergedPartsAreTheTwentyDrivingJoints) {
  MOCAP_REQUIRE_MAKEHUMAN_SCAPE();
  ScapeModel m = Scape().model;
  const Skeleton& sk = m.skeleton;
  const std::vector<uint32_t> old_parts = m.triangle_parts;
  const std::vector<ScapePart> old = m.parts;
  ASSERT_EQ(MergeScapeParts(m, MakeHumanPartJoints(sk)), "");
  std::printf("makehuman parts: %zu dominant-joint parts merged into %zu:", old.size(), m.parts.size());
  for (const ScapePart& p : m.parts) std::printf(" %s", p.name.c_str());
  std::printf("\n");
  ASSERT_EQ(m.parts.size(), 20u);
  EXPECT_EQ(m.Validate(), "");
  // Every triangle moved to the nearest part-driving ancestor (or self) of its old joint.
  for (size_t k = 0; k < m.triangle_count(); ++k) {
    int32_t j = old[old_parts[k]].driving_joint;
    const int32_t d = m.parts[m.triangle_parts[k]].driving_joint;
    while (j >= 0 && j != d) j = sk.parents[static_cast<size_t>(j)];
    ASSERT_EQ(j, d) << "triangle " << k;
  }
  auto joint = [&](const char* name) { return *sk.FindJoint(name); };
  auto part = [&](const char* name) {
    for (const ScapePart& p : m.parts) {
      if (p.name == name) return p;
    }
    ADD_FAILURE() << "no part " << name;
    return ScapePart{};
  };
  EXPECT_EQ(part("lowerarm01.L").regression_joints, (std::array<int32_t, 2>{joint("lowerarm01.L"), joint("wrist.L")}));
  EXPECT_EQ(part("wrist.R").regression_joints, (std::array<int32_t, 2>{joint("wrist.R"), joint("lowerarm01.R")}));
  EXPECT_EQ(part("foot.L").regression_joints, (std::array<int32_t, 2>{joint("foot.L"), joint("lowerleg01.L")}));
  EXPECT_EQ(part("upperleg01.R").regression_joints, (std::array<int32_t, 2>{joint("upperleg01.R"), joint("lowerleg01.R")}));
  const std::array<int32_t, 2> root = part("root").regression_joints;
  EXPECT_NE(root[0], root[1]);
  for (int32_t j : root) {
    EXPECT_TRUE(j == joint("spine05") || j == joint("upperleg01.L") || j == joint("upperleg01.R")) << j;
  }
}

}  // namespace
}  // namespace mocap::body
