// SPDX-License-Identifier: MIT
// SCAPE training on the synthetic limb: part merging, the pose model recovered from meshes of a
// known model whose Q is a linear function of a twist, the shape model and shape fitting.
#include "mocap/body/scape_training.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "mocap/body/scape_body.h"
#include "scape_test_mesh.h"

namespace mocap::body {
namespace {

using test::LimbOptions;
using test::MakeLimbModel;
using test::RestRotations;

Quat AxisAngle(double angle, const Vec3& axis) { return Quat(Eigen::AngleAxisd(angle, axis.normalized())); }

TEST(ScapeParts, MergeJoinsEachJointIntoItsNearestDrivingAncestor) {
  ScapeModel m;
  m.skeleton.AddJoint("root", -1, Transform{});
  m.skeleton.AddJoint("a", 0, Transform{});
  m.skeleton.AddJoint("b", 1, Transform{});
  m.skeleton.AddJoint("c", 2, Transform{});
  m.skeleton.AddJoint("d", 0, Transform{});
  m.parts = {{"root", 0, {0, 1}}, {"a", 1, {1, 2}}, {"b", 2, {2, 3}}, {"c", 3, {3, -1}}, {"d", 4, {4, -1}}};
  m.triangle_parts = {0, 1, 2, 3, 4, 3};
  const std::vector<int32_t> driving = {0, 2, 4};
  ASSERT_EQ(MergeScapeParts(m, driving), "");
  ASSERT_EQ(m.parts.size(), 3u);
  EXPECT_EQ(m.parts[0].name, "root");
  EXPECT_EQ(m.parts[1].name, "b");
  EXPECT_EQ(m.parts[2].name, "d");
  EXPECT_EQ(m.triangle_parts, (std::vector<uint32_t>{0, 0, 1, 1, 2, 1}));
  // The root part: its first two child parts' joints; leaves: their joint and the parent part's.
  EXPECT_EQ(m.parts[0].regression_joints, (std::array<int32_t, 2>{2, 4}));
  EXPECT_EQ(m.parts[1].regression_joints, (std::array<int32_t, 2>{2, 0}));
  EXPECT_EQ(m.parts[2].regression_joints, (std::array<int32_t, 2>{4, 0}));
  const std::vector<int32_t> no_root = {2};
  EXPECT_NE(MergeScapeParts(m, no_root), "");
  EXPECT_EQ(m.parts.size(), 3u) << "a failed merge leaves the model as it was";
}

// The known model: Q of every "lower" triangle = I + G twist(lower)_x + H twist(lower)_z (G, H fixed
// 3x3 matrices), the "upper" ones I + K twist(lower)_x; both parts regress on joint 1 only.
ScapeModel KnownPoseModel() {
  LimbOptions o;
  o.rings = 9;
  o.segments = 8;
  ScapeModel m = MakeLimbModel(o);
  m.parts[0].regression_joints = {1, -1};
  Mat3 g, h, k;
  g << 0.3, 0.0, 0.1, 0.0, -0.2, 0.0, 0.1, 0.0, 0.3;
  h << 0.0, 0.2, 0.0, 0.2, 0.1, 0.0, 0.0, 0.0, -0.1;
  k << 0.1, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.1;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const bool lower = m.triangle_parts[t] == 1;
    for (int e = 0; e < 9; ++e) {
      double* a = &m.pose_regression[kScapeCoefficientsPerTriangle * t + 7 * e];
      a[0] = lower ? g(e / 3, e % 3) : k(e / 3, e % 3);
      a[2] = lower ? h(e / 3, e % 3) : 0.0;
    }
  }
  return m;
}

std::vector<Quat> RandomLimbPose(const ScapeModel& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Quat> q = RestRotations(m.skeleton);
  q[0] = q[0] * AxisAngle(0.4 * u(rng), Vec3(u(rng), u(rng), u(rng)));
  q[1] = q[1] * AxisAngle(0.8 * u(rng), Vec3(u(rng), 0.3 * u(rng), u(rng)));
  return q;
}

struct Generated {
  std::vector<ScapeTrainingMesh> meshes;
};

Generated Generate(const ScapeModel& truth, int count, uint32_t seed) {
  const ScapeSolver solver = *ScapeSolver::Factor(truth);
  const ScapeBody body = *ScapeBody::Bind(truth, solver, {});
  ScapeSolver::Scratch scratch;
  std::mt19937 rng(seed);
  Generated g;
  for (int i = 0; i < count; ++i) {
    ScapeTrainingMesh mesh;
    mesh.local_rotations = RandomLimbPose(truth, rng);
    mesh.positions.resize(truth.template_positions.size());
    EXPECT_TRUE(body.Evaluate({mesh.local_rotations, {}}, mesh.positions, scratch));
    g.meshes.push_back(std::move(mesh));
  }
  return g;
}

VertexError MeanError(const ScapeModel& model, const Generated& data) {
  const ScapeSolver solver = *ScapeSolver::Factor(model);
  const ScapeBody body = *ScapeBody::Bind(model, solver, {});
  ScapeSolver::Scratch scratch;
  VertexError total;
  std::vector<double> y(model.template_positions.size());
  for (const ScapeTrainingMesh& m : data.meshes) {
    EXPECT_TRUE(body.Evaluate({m.local_rotations, {}}, y, scratch));
    const VertexError e = TranslationFreeVertexError(y, m.positions);
    total.mean += e.mean / static_cast<double>(data.meshes.size());
    total.max = std::max(total.max, e.max);
  }
  return total;
}

TEST(ScapePoseTraining, RecoversAKnownLinearPoseModel) {
  const ScapeModel truth = KnownPoseModel();
  const Generated train = Generate(truth, 40, 1), held_out = Generate(truth, 10, 2);
  ScapeModel rigid = truth;
  rigid.pose_regression = IdentityPoseRegression(truth.triangle_count());
  ScapeModel learned = rigid;
  ScapeTrainingOptions options;
  options.ridge = 1e-6;
  ASSERT_EQ(LearnPoseModel(learned, train.meshes, options), "");
  const VertexError r = MeanError(rigid, held_out), l = MeanError(learned, held_out);
  std::printf("limb held-out poses: rigid mean %.4g max %.4g, learned mean %.4g max %.4g\n", r.mean, r.max, l.mean,
              l.max);
  EXPECT_GT(r.mean, 0.01);  // the known Q does move the vertices
  // Measured: rigid mean 0.0133 max 0.065, learned mean 0.0013 max 0.0099. Not zero: the training
  // meshes come from the vertex solve, whose edges are the least-squares compromise of the
  // predicted ones (which do not fit together), and the learned Q fits those edges.
  EXPECT_LT(l.mean, 0.15 * r.mean);
  EXPECT_LT(l.max, 0.25 * r.max);
  // The constant term of Q's diagonal and the coefficient of twist x, in a lower triangle away
  // from the part boundary (smoothness pulls the boundary toward the other part's Q).
  const size_t t = truth.triangle_count() - 3;
  for (int e : {0, 4, 8}) {
    const size_t at = kScapeCoefficientsPerTriangle * t + 7 * size_t(e);
    EXPECT_NEAR(learned.pose_regression[at + 6], 1.0, 0.05) << e;
    EXPECT_NEAR(learned.pose_regression[at + 0], truth.pose_regression[at + 0], 0.05) << e;
  }
}

TEST(ScapePoseTraining, RefusesMismatchedPoses) {
  ScapeModel m = MakeLimbModel();
  std::vector<ScapeTrainingMesh> poses(1);
  poses[0].positions.assign(6, 0.0);
  poses[0].local_rotations = RestRotations(m.skeleton);
  EXPECT_NE(LearnPoseModel(m, poses), "");
  EXPECT_NE(LearnPoseModel(m, {}), "");
}

// Bodies of the limb scaled by (1 + a) across and (1 + b) along its axis about its root.
std::vector<double> ScaledLimb(const ScapeModel& m, double a, double b) {
  const Vec3 root = m.skeleton.rest_local[0].translation;
  std::vector<double> out(m.template_positions.size());
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    const Vec3 d = Eigen::Map<const Vec3>(&m.template_positions[3 * v]) - root;
    const Vec3 p = root + Vec3(d.x() * (1 + a), d.y() * (1 + b), d.z() * (1 + a));
    for (int c = 0; c < 3; ++c) out[3 * v + size_t(c)] = p[c];
  }
  return out;
}

TEST(ScapeShapeTraining, TwoScalingsGiveTwoComponentsAndFitHeldOutBodies) {
  ScapeModel m = MakeLimbModel();
  std::vector<std::vector<double>> bodies;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int i = 0; i < 12; ++i) bodies.push_back(ScaledLimb(m, u(rng), u(rng)));
  ShapeTrainingReport report;
  ASSERT_EQ(LearnShapeModel(m, bodies, 0, 0.999, &report), "");
  std::printf("limb shapes: explained variance");
  for (double v : report.explained_variance) std::printf(" %.6f", v);
  std::printf("; %zu components kept\n", m.shape.component_count());
  EXPECT_EQ(m.shape.component_count(), 2u);  // S = diag(1 + a, 1 + b, 1 + a) is linear in (a, b)
  EXPECT_GT(report.explained_variance[1], 0.999);
  const ScapeSolver solver = *ScapeSolver::Factor(m);
  const ScapeShapeFitter fitter(m);
  ASSERT_TRUE(fitter.ok());
  for (auto [a, b] : {std::pair{0.2, -0.1}, std::pair{-0.25, 0.25}}) {
    const std::vector<double> target = ScaledLimb(m, a, b);
    const std::vector<double> beta = FitShapeCoefficients(m, target);
    EXPECT_EQ(fitter.Coefficients(target), beta);  // one factorization for many meshes, the same answers
    std::vector<double> y;
    ASSERT_TRUE(EvaluateScape(m, solver, RestRotations(m.skeleton), beta, y));
    const VertexError e = TranslationFreeVertexError(y, target);
    std::printf("limb shape fit (%.2f, %.2f): mean %.3g max %.3g\n", a, b, e.mean, e.max);
    EXPECT_LT(e.max, 1e-3);  // of a limb 1 long
  }
  EXPECT_NE(LearnShapeModel(m, bodies, 0, 1.5), "");
}

// After the best common translation (the mean offset), one vertex of four moved by 0.4 along x
// is 0.4 * 3/4 away and the other three 0.4 / 4.
TEST(ScapeVertexError, DistancesAreTakenAfterTheMeanOffset) {
  const std::vector<double> target = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::vector<double> predicted = target;
  for (size_t i = 0; i < predicted.size(); ++i) predicted[i] += 1.0 + double(i % 3);  // a shift (1, 2, 3)
  predicted[3] += 0.4;
  const std::vector<double> d = TranslationFreeVertexDistances(predicted, target);
  ASSERT_EQ(d.size(), 4u);
  EXPECT_NEAR(d[1], 0.3, 1e-12);
  for (size_t v : {0u, 2u, 3u}) EXPECT_NEAR(d[v], 0.1, 1e-12) << v;
  const VertexError e = TranslationFreeVertexError(predicted, target);
  EXPECT_NEAR(e.mean, 0.15, 1e-12);
  EXPECT_NEAR(e.max, 0.3, 1e-12);
}

}  // namespace
}  // namespace mocap::body
