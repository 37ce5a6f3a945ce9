// SPDX-License-Identifier: MIT
// SCAPE evaluation on the synthetic limb: the acceptance figures of the rigid model (Q = I,
// S = I) in the rest pose, under one global rotation and with a bent joint; the folded fast path
// against the conventions applied triangle by triangle; frames in parallel; clip frames.
#include "mocap/body/scape_body.h"

#include <gtest/gtest.h>

#include <random>

#include "mocap/body/scape_conventions.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "scape_test_mesh.h"

namespace mocap::body {
namespace {

using test::MakeLimbModel;
using test::RestRotations;
using test::TemplateExtent;

// The acceptance tolerance of issue 14: 1e-9 of the template's extent.
constexpr double kExactFraction = 1e-9;

Quat AxisAngle(double angle, const Vec3& axis) { return Quat(Eigen::AngleAxisd(angle, axis.normalized())); }
Vec3 Position(std::span<const double> y, size_t v) { return Vec3(y[3 * v], y[3 * v + 1], y[3 * v + 2]); }

struct Fixture {
  ScapeModel model = MakeLimbModel();
  ScapeSolver solver = *ScapeSolver::Factor(model);
  ScapeBody body = *ScapeBody::Bind(model, solver, {});
  ScapeSolver::Scratch scratch;

  std::vector<double> Evaluate(const ScapePose& pose) {
    std::vector<double> y(model.template_positions.size());
    EXPECT_TRUE(body.Evaluate(pose, y, scratch));
    return y;
  }
};

TEST(ScapeBody, RestPoseReproducesTheTemplate) {
  Fixture f;
  const std::vector<Quat> rest = RestRotations(f.model.skeleton);
  const std::vector<double> y = f.Evaluate({rest, {}});
  const double tolerance = kExactFraction * TemplateExtent(f.model);
  for (size_t i = 0; i < y.size(); ++i)
    ASSERT_NEAR(y[i], f.model.template_positions[i], tolerance) << "coordinate " << i;
}

TEST(ScapeBody, GlobalRotationReproducesTheRotatedPlacedTemplate) {
  Fixture f;
  const Quat turn = AxisAngle(2.2, Vec3(0.3, -1, 0.6));
  std::vector<Quat> rotations = RestRotations(f.model.skeleton);
  rotations[0] = turn * rotations[0];  // every world rotation turns by `turn`
  std::vector<Vec3> translations = {Vec3(4, -1, 2), f.model.skeleton.rest_local[1].translation};
  const std::vector<double> y = f.Evaluate({rotations, translations});
  const Vec3 rest_root = f.model.skeleton.rest_local[0].translation;
  const double tolerance = kExactFraction * TemplateExtent(f.model);
  for (size_t v = 0; v < f.model.vertex_count(); ++v) {
    const Vec3 expected = turn * (Position(f.model.template_positions, v) - rest_root) + translations[0];
    ASSERT_LE((Position(y, v) - expected).norm(), tolerance) << "vertex " << v;
  }
}

// Triangles whose vertex-sharing neighbours all lie in their own part.
std::vector<size_t> InteriorTriangles(const ScapeModel& m) {
  std::vector<int> part_of_vertex(m.vertex_count(), -1);  // -2: on triangles of two parts
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    int& p = part_of_vertex[m.triangles[i]];
    const int part = static_cast<int>(m.triangle_parts[i / 3]);
    p = p == -1 || p == part ? part : -2;
  }
  std::vector<size_t> interior;
  for (size_t k = 0; k < m.triangle_count(); ++k) {
    bool inside = true;
    for (size_t c = 0; c < 3; ++c) inside = inside && part_of_vertex[m.triangles[3 * k + c]] >= 0;
    if (inside) interior.push_back(k);
  }
  return interior;
}

// Change of a triangle's intrinsic shape: the largest entry of its edges' Gram matrix
// [e2.e2, e2.e3; e3.e3] posed minus rest, relative to the longer rest edge squared (0 for any
// rigid motion of the triangle, whatever its rotation).
double ShapeStrain(const ScapeModel& m, std::span<const double> y, size_t k) {
  const std::array<Vec3, 2> r = TemplateEdges(m.template_positions, m.triangles, k);
  const std::array<Vec3, 2> p = TemplateEdges(y, m.triangles, k);
  const double scale = std::max(r[0].squaredNorm(), r[1].squaredNorm());
  double worst = 0;
  for (int a = 0; a < 2; ++a) {
    for (int b = a; b < 2; ++b) worst = std::max(worst, std::abs(p[a].dot(p[b]) - r[a].dot(r[b])) / scale);
  }
  return worst;
}

// Largest relative edge error |(y_j - y_1) - R vhat_j| / |vhat_j| of triangle k.
double RigidEdgeError(const ScapeModel& m, std::span<const double> y, const Mat3& r, size_t k) {
  const std::array<Vec3, 2> rest = TemplateEdges(m.template_positions, m.triangles, k);
  const std::array<Vec3, 2> posed = TemplateEdges(y, m.triangles, k);
  return std::max((posed[0] - r * rest[0]).norm() / rest[0].norm(), (posed[1] - r * rest[1]).norm() / rest[1].norm());
}

// Bending the child joint: with Q = I the two parts' predictions disagree along the seam ring, and
// the least-squares solve spreads that disagreement over about a radius on both sides (the
// n = 1 mode of a harmonic field on a cylinder decays as exp(-distance / radius)). Figures
// measured on this limb (radius 0.1, 48 rings over length 1, 12 segments), 0.5 rad bend: seam
// triangles strain 0.199, interior triangles (all neighbours in their part) 0.131, interior ones
// two radii from the seam 0.0043 with edges 0.0114 from R_part vhat, four radii 0.0002.
TEST(ScapeBody, BentJointKeepsInteriorTrianglesRigid) {
  test::LimbOptions options;
  options.rings = 49;
  const ScapeModel m = MakeLimbModel(options);
  const ScapeSolver solver = *ScapeSolver::Factor(m);
  const ScapeBody body = *ScapeBody::Bind(m, solver, {});
  std::vector<Quat> rotations = RestRotations(m.skeleton);
  const Quat bend = AxisAngle(0.5, Vec3(0, 0, 1));  // in the child's rest frame
  rotations[1] = rotations[1] * bend;
  std::vector<double> y(m.template_positions.size());
  ScapeSolver::Scratch scratch;
  ASSERT_TRUE(body.Evaluate({rotations, {}}, y, scratch));

  const Mat3 child_rest = (m.skeleton.rest_local[0].rotation * m.skeleton.rest_local[1].rotation).toRotationMatrix();
  const Mat3 parts[2] = {Mat3::Identity(), child_rest * bend.toRotationMatrix() * child_rest.transpose()};
  const double seam_y = m.skeleton.rest_local[0].translation.y() + options.length / 2;
  auto distance_to_seam = [&](size_t k) {
    double d = options.length;
    for (size_t c = 0; c < 3; ++c)
      d = std::min(d, std::abs(m.template_positions[3 * m.triangles[3 * k + c] + 1] - seam_y));
    return d;
  };
  const std::vector<size_t> interior = InteriorTriangles(m);
  ASSERT_EQ(interior.size(), m.triangle_count() - 4 * 12u);  // two rings of triangles touch the seam
  double seam = 0, inside = 0, two_radii = 0, two_radii_edges = 0, four_radii_edges = 0;
  for (size_t k = 0; k < m.triangle_count(); ++k) {
    const double strain = ShapeStrain(m, y, k), distance = distance_to_seam(k);
    const double edges = RigidEdgeError(m, y, parts[m.triangle_parts[k]], k);
    if (distance == 0) seam = std::max(seam, strain);
    if (distance >= 2 * options.radius - 1e-9)
      two_radii = std::max(two_radii, strain), two_radii_edges = std::max(two_radii_edges, edges);
    if (distance >= 4 * options.radius - 1e-9) four_radii_edges = std::max(four_radii_edges, edges);
  }
  for (size_t k : interior) inside = std::max(inside, ShapeStrain(m, y, k));
  EXPECT_GT(seam, 0.15);  // the bend happened, and the seam takes it
  EXPECT_LE(inside, 0.15);
  EXPECT_LE(two_radii, 0.006);
  EXPECT_LE(two_radii_edges, 0.015);
  EXPECT_LE(four_radii_edges, 5e-4);
  // The root part stays where the root is: its anchor mean at the template's.
  const ScapeComponent& c = solver.components()[0];
  Vec3 mean = Vec3::Zero();
  for (uint32_t v : c.anchor_vertices) mean += Position(y, v);
  EXPECT_LE((mean / static_cast<double>(c.anchor_vertices.size()) - c.template_anchor_mean).norm(), 1e-12);
}

// A model with non-trivial Q (dense random regression) and S (mean and two components).
ScapeModel DeformingLimb() {
  ScapeModel m = MakeLimbModel();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (double& a : m.pose_regression) a += u(rng);
  for (double& s : m.shape.mean) s += u(rng);
  m.shape.components.resize(2 * m.shape.mean.size());
  for (double& c : m.shape.components) c = u(rng);
  m.shape.variances = {2.0, 1.0};
  return m;
}

TEST(ScapeBody, FoldedEdgesEqualTheConventionsTriangleByTriangle) {
  const ScapeModel m = DeformingLimb();
  const ScapeSolver solver = *ScapeSolver::Factor(m);
  const std::vector<double> beta = {0.7, -1.3};
  const ScapeBody body = *ScapeBody::Bind(m, solver, beta);
  std::vector<Quat> rotations = RestRotations(m.skeleton);
  rotations[0] = rotations[0] * AxisAngle(0.9, Vec3(1, 1, 0));
  rotations[1] = rotations[1] * AxisAngle(0.5, Vec3(0, 0.2, 1));
  std::vector<Vec3> edges(2 * m.triangle_count());
  ASSERT_TRUE(body.PredictEdges({rotations, {}}, edges));

  std::vector<Transform> rest = m.skeleton.rest_local, posed = rest;
  for (size_t j = 0; j < 2; ++j) posed[j].rotation = rotations[j];
  std::vector<Mat4> w_rest(2), w_pose(2);
  LocalToModelJob{m.skeleton.parents, rest, w_rest}.Run();
  LocalToModelJob{m.skeleton.parents, posed, w_pose}.Run();
  const Vec3 t0 = JointTwist(rest[0].rotation, rotations[0]), t1 = JointTwist(rest[1].rotation, rotations[1]);
  const TwistInput inputs[2] = {MakeTwistInput(t0, t1), MakeTwistInput(t1, Vec3::Zero())};
  for (size_t k = 0; k < m.triangle_count(); ++k) {
    const uint32_t p = m.triangle_parts[k];
    const auto d = static_cast<size_t>(m.parts[p].driving_joint);
    const Mat3 r = PartRotation(w_pose[d].topLeftCorner<3, 3>(), w_rest[d].topLeftCorner<3, 3>());
    const Mat3 s = ShapeDeformation(m.shape.mean, m.shape.components, m.triangle_count(), k, beta);
    const Mat3 q = PoseDeformation(std::span(m.pose_regression).subspan(63 * k, 63), inputs[p]);
    const std::array<Vec3, 2> vhat = TemplateEdges(m.template_positions, m.triangles, k);
    for (int j = 0; j < 2; ++j) {
      const Vec3 expected = PredictedEdge(r, s, q, vhat[j]);
      ASSERT_LE((edges[2 * k + j] - expected).norm(), 1e-13 * (1 + expected.norm())) << "triangle " << k;
    }
  }
}

TEST(ScapeBody, FramesInParallelEqualFramesOneByOne) {
  const ScapeModel m = DeformingLimb();
  const ScapeSolver solver = *ScapeSolver::Factor(m);
  const ScapeBody body = *ScapeBody::Bind(m, solver, std::vector<double>{0.3});
  std::vector<std::vector<Quat>> rotations;
  std::vector<ScapePose> poses;
  for (int f = 0; f < 7; ++f) {
    rotations.push_back(RestRotations(m.skeleton));
    rotations.back()[1] = rotations.back()[1] * AxisAngle(0.2 * f, Vec3(1, 0, 0.3));
  }
  for (const auto& r : rotations) poses.push_back({r, {}});
  const size_t per_frame = m.template_positions.size();
  std::vector<double> parallel(per_frame * poses.size());
  ASSERT_TRUE(body.EvaluateFrames(poses, parallel, 2));
  ScapeSolver::Scratch scratch;
  std::vector<double> one(per_frame);
  for (size_t f = 0; f < poses.size(); ++f) {
    ASSERT_TRUE(body.Evaluate(poses[f], one, scratch));
    EXPECT_TRUE(std::equal(one.begin(), one.end(), parallel.begin() + static_cast<ptrdiff_t>(per_frame * f)))
        << "frame " << f;
  }
  EXPECT_FALSE(body.EvaluateFrames(poses, std::span(parallel).first(per_frame), 2));
}

TEST(ScapeBody, ClipFramesCarryTheRootTranslation) {
  const ScapeModel m = MakeLimbModel();
  const ScapeSolver solver = *ScapeSolver::Factor(m);
  Clip clip = Clip::AtRest(m.skeleton, 2, 1.0 / 30);
  clip.translation_key(1, 0) += Vec3(0, 0, 2);
  clip.translation_animated[0] = 1;
  std::vector<double> y;
  std::string error;
  ASSERT_TRUE(EvaluateScape(m, solver, clip, 1, {}, y, &error)) << error;
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    ASSERT_LE((Position(y, v) - Position(m.template_positions, v) - Vec3(0, 0, 2)).norm(), 1e-12) << "vertex " << v;
  }
  EXPECT_FALSE(EvaluateScape(m, solver, clip, 2, {}, y, &error));
  EXPECT_NE(error.find("outside"), std::string::npos) << error;
}

TEST(ScapeBody, RefusesWhatDoesNotFit) {
  const ScapeModel m = DeformingLimb();
  const ScapeSolver solver = *ScapeSolver::Factor(m);
  std::string error;
  EXPECT_FALSE(ScapeBody::Bind(m, solver, std::vector<double>{1, 2, 3}, &error));
  EXPECT_NE(error.find("3 coefficients"), std::string::npos) << error;
  EXPECT_FALSE(ScapeBody::Bind(m, solver, std::vector<double>{std::nan("")}, &error));
  EXPECT_NE(error.find("not finite"), std::string::npos) << error;
  test::LimbOptions other;
  other.segments = 10;
  EXPECT_FALSE(ScapeBody::Bind(MakeLimbModel(other), solver, {}, &error));
  EXPECT_NE(error.find("another template"), std::string::npos) << error;
  const ScapeBody body = *ScapeBody::Bind(m, solver, {});
  const std::vector<Quat> one = {Quat::Identity()};
  std::vector<double> y(m.template_positions.size());
  ScapeSolver::Scratch scratch;
  EXPECT_FALSE(body.Evaluate({one, {}}, y, scratch));
  std::vector<double> result;
  EXPECT_FALSE(EvaluateScape(m, solver, one, {}, result, &error));
  EXPECT_NE(error.find("1 rotations for 2 joints"), std::string::npos) << error;
}

}  // namespace
}  // namespace mocap::body
