// SPDX-License-Identifier: MIT
// Per-part Procrustes (scape_procrustes.h): exact on rigid motions, the convention of the local
// rotations it gives, its errors on the limb posed by the vertex solve and on the MakeHuman body
// posed by DQS as `scape synth` poses it, and a pose model trained from its rotations against one
// trained from the true rotations.
#include "mocap/body/scape_procrustes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>

#include "mocap/body/scape_body.h"
#include "mocap/body/scape_conventions.h"
#include "mocap/body/scape_training.h"
#include "mocap/body/training_set.h"
#include "mocap/formats/makehuman.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skin/skinner.h"
#include "scape_test_mesh.h"
#include "test_data.h"

namespace mocap::body {
namespace {

using test::MakeLimbModel;
using test::RestRotations;

// Double rounding of a 3x3 SVD and of sums over a few hundred vertices.
constexpr double kExactRad = 1e-12;

Quat AxisAngle(double angle, const Vec3& axis) { return Quat(Eigen::AngleAxisd(angle, axis.normalized())); }
double AngleBetween(const Mat3& a, const Mat3& b) { return Eigen::AngleAxisd(Mat3(a.transpose() * b)).angle(); }

std::vector<Mat3> WorldRotations(const Skeleton& sk, std::span<const Quat> local) {
  std::vector<Mat3> world(local.size());
  for (size_t j = 0; j < local.size(); ++j) {
    const Mat3 r = local[j].normalized().toRotationMatrix();
    world[j] = sk.parents[j] < 0 ? r : Mat3(world[static_cast<size_t>(sk.parents[j])] * r);
  }
  return world;
}

// R_part of every part by the conventions (scape_conventions.h), from a pose's local rotations.
std::vector<Mat3> TruePartRotations(const ScapeModel& m, std::span<const Quat> local) {
  const std::vector<Mat3> world = WorldRotations(m.skeleton, local);
  const std::vector<Mat3> rest = WorldRotations(m.skeleton, RestRotations(m.skeleton));
  std::vector<Mat3> parts;
  for (const ScapePart& p : m.parts) {
    const size_t d = static_cast<size_t>(p.driving_joint);
    parts.push_back(PartRotation(world[d], rest[d]));
  }
  return parts;
}

double LargestAngle(std::span<const Mat3> a, std::span<const Mat3> b) {
  double worst = 0;
  for (size_t p = 0; p < a.size(); ++p) worst = std::max(worst, AngleBetween(a[p], b[p]));
  return worst;
}

TEST(ScapeProcrustes, RigidMotionOfTheWholeBodyIsRecoveredExactly) {
  const ScapeModel m = MakeLimbModel();
  const Mat3 turn = AxisAngle(2.7, Vec3(0.4, -1, 0.3)).toRotationMatrix();
  const Vec3 shift(3, -2, 0.5);
  std::vector<double> moved(m.template_positions.size());
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    const Vec3 p = turn * Eigen::Map<const Vec3>(&m.template_positions[3 * v]) + shift;
    for (int c = 0; c < 3; ++c) moved[3 * v + size_t(c)] = p[c];
  }
  const std::vector<Mat3> parts = EstimatePartRotations(m, moved);
  ASSERT_EQ(parts.size(), m.parts.size());
  for (const Mat3& r : parts) {
    EXPECT_LE(AngleBetween(r, turn), kExactRad);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  }
  // Every part turned alike: the root turns, the child keeps its rest local rotation.
  const std::vector<Quat> local = LocalRotationsFromParts(m, parts);
  ASSERT_EQ(local.size(), 2u);
  EXPECT_LE(local[0].angularDistance(Quat(turn) * m.skeleton.rest_local[0].rotation), kExactRad);
  EXPECT_LE(local[1].angularDistance(m.skeleton.rest_local[1].rotation), kExactRad);
  EXPECT_TRUE(EstimatePartRotations(m, std::vector<double>(6, 0.0)).empty());
}

TEST(ScapeProcrustes, MirroredPartStillGetsAProperRotation) {
  const ScapeModel m = MakeLimbModel();
  std::vector<double> mirrored = m.template_positions;
  for (size_t v = 0; v < m.vertex_count(); ++v) mirrored[3 * v] = -mirrored[3 * v];  // x -> -x: det -1
  for (const Mat3& r : EstimatePartRotations(m, mirrored)) {
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
    EXPECT_LE((r.transpose() * r - Mat3::Identity()).norm(), 1e-12);
  }
}

TEST(ScapeProcrustes, LimbPosedByTheSolveGivesItsPartRotations) {
  const ScapeModel m = MakeLimbModel();
  const ScapeSolver solver = *ScapeSolver::Factor(m);
  const ScapeBody body = *ScapeBody::Bind(m, solver, {});
  ScapeSolver::Scratch scratch;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> y(m.template_positions.size());
  double worst = 0, worst_ratio = 0;
  for (int i = 0; i < 20; ++i) {
    std::vector<Quat> q = RestRotations(m.skeleton);
    q[0] = q[0] * AxisAngle(2.0 * u(rng), Vec3(u(rng), u(rng), u(rng)));
    q[1] = q[1] * AxisAngle(1.0 * u(rng), Vec3(u(rng), u(rng), u(rng)));
    ASSERT_TRUE(body.Evaluate({q, {}}, y, scratch));
    const std::vector<Mat3> truth = TruePartRotations(m, q);
    const double error = LargestAngle(EstimatePartRotations(m, y), truth);
    worst = std::max(worst, error);
    worst_ratio = std::max(worst_ratio, error / AngleBetween(truth[0], truth[1]));
  }
  // Not exact: the solve spreads the bend over the triangles near the joint (a rigid-part model
  // cannot bend one triangle), so each half is curved there and its best rigid fit turns toward
  // the other half's rotation, by a fraction of the bend.
  std::printf("limb posed by the solve, 20 poses (bends up to 1 rad): largest R_part error %.3g deg, at most %.3g of "
              "the bend\n", worst * kRadToDeg, worst_ratio);
  EXPECT_LE(worst_ratio, 0.15);  // measured 0.115 (5.5 deg)
}

TEST(ScapeProcrustes, LocalRotationsGiveBackThePartRotations) {
  const ScapeModel m = MakeLimbModel();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::vector<Mat3> parts = {AxisAngle(2.5, Vec3(u(rng), u(rng), u(rng))).toRotationMatrix(),
                                   AxisAngle(1.2, Vec3(u(rng), u(rng), u(rng))).toRotationMatrix()};
  const std::vector<Quat> local = LocalRotationsFromParts(m, parts);
  EXPECT_LE(LargestAngle(TruePartRotations(m, local), parts), kExactRad);
  EXPECT_TRUE(LocalRotationsFromParts(m, std::span<const Mat3>(parts).first(1)).empty());
}

// ---- the MakeHuman body, posed as `scape synth` poses it --------------------------------------

// Sets every joint that drives no part of `m` to its rest rotation.
void KeepDrivingJoints(const ScapeModel& m, std::vector<Quat>& local) {
  std::vector<uint8_t> drives(local.size(), 0);
  for (const ScapePart& p : m.parts) drives[static_cast<size_t>(p.driving_joint)] = 1;
  for (size_t j = 0; j < local.size(); ++j) {
    if (!drives[j]) local[j] = m.skeleton.rest_local[j].rotation;
  }
}

struct PosedSet {
  std::vector<ScapeTrainingMesh> meshes;  // DQS positions, true local rotations
};

struct MakeHumanSet {
  ScapeModel model;  // the template of `scape train`: dominant-joint parts merged, Q = I, S = I
  // Random poses of the 20 part-driving joints (the others at rest): a part then moves as one
  // joint turns it, up to the skin's blend across its joints.
  PosedSet train, held_out;
  PosedSet synth;  // random poses of every joint, as `scape synth` draws them
};

// Poses of `random` (RandomPose, as synth draws them) skinned by DQS with the body's influences,
// root at rest; with `driving_only`, the joints that drive no part of `parts` stay at rest.
PosedSet Pose(const formats::MakeHumanBody& body, const ScapeModel& parts, int count, uint64_t seed,
              bool driving_only) {
  skin::SkinnerOptions options;
  options.method = skin::SkinningMethod::kDualQuat;
  options.max_influences = static_cast<int>(std::clamp<uint32_t>(body.max_influences, 1, 8));
  skin::Skinner skinner;
  skin::WeightReport report;
  std::string error;
  EXPECT_TRUE(skinner.Init(body.skinned, options, report, error)) << error;
  const Skeleton& sk = body.skeleton;
  std::vector<Transform> local(sk.rest_local.begin(), sk.rest_local.end());
  std::vector<Mat4> model(local.size());
  std::vector<float> positions(body.skinned.mesh.positions.size());
  TrainingRandom random(seed);
  PosedSet set;
  for (int i = 0; i < count; ++i) {
    ScapeTrainingMesh mesh;
    mesh.local_rotations = RandomPose(sk, random);
    if (driving_only) KeepDrivingJoints(parts, mesh.local_rotations);
    for (size_t j = 0; j < local.size(); ++j) local[j].rotation = mesh.local_rotations[j];
    LocalToModelJob{sk.parents, local, model}.Run();
    EXPECT_TRUE(skinner.Run(model, positions, {}));
    mesh.positions.assign(positions.begin(), positions.end());
    set.meshes.push_back(std::move(mesh));
  }
  return set;
}

void Load(MakeHumanSet& s) {
  formats::MakeHumanOptions options;
  options.compute_normals = false;
  const auto folder = (mocap::test::SharedData() / "body_models" / "makehuman").string();
  const ParseResult<formats::MakeHumanBody> mh = formats::LoadMakeHuman(formats::MakeHumanFolderPaths(folder), options);
  ASSERT_TRUE(mh.ok()) << mh.diagnostics.FormatAll();
  ParseResult<ScapeModel> rigid = RigidScapeModel(mh.value->skeleton, mh.value->skinned);
  ASSERT_TRUE(rigid.ok()) << rigid.diagnostics.FormatAll();
  s.model = std::move(*rigid.value);
  ASSERT_EQ(MergeScapeParts(s.model, MakeHumanPartJoints(s.model.skeleton)), "");
  s.train = Pose(*mh.value, s.model, 20, 1, true);
  s.held_out = Pose(*mh.value, s.model, 5, 2, true);
  s.synth = Pose(*mh.value, s.model, 20, 1, false);
}

const MakeHumanSet& Set() {
  static MakeHumanSet set;
  static const bool loaded = (Load(set), true);
  (void)loaded;
  return set;
}

#define MOCAP_REQUIRE_MAKEHUMAN_SET() \
  MOCAP_REQUIRE_SHARED();             \
  ASSERT_EQ(Set().model.parts.size(), 20u) << "the MakeHuman template did not load"

TEST(ScapeProcrustesMakeHuman, NonDrivingJointsKeepTheirRestRotation) {
  MOCAP_REQUIRE_MAKEHUMAN_SET();
  const ScapeModel& m = Set().model;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Mat3> parts;
  for (size_t p = 0; p < m.parts.size(); ++p) {
    parts.push_back(AxisAngle(1.5 * u(rng), Vec3(u(rng), u(rng), u(rng))).toRotationMatrix());
  }
  const std::vector<Quat> local = LocalRotationsFromParts(m, parts);
  ASSERT_EQ(local.size(), static_cast<size_t>(m.skeleton.joint_count()));
  EXPECT_LE(LargestAngle(TruePartRotations(m, local), parts), kExactRad);
  std::vector<uint8_t> drives(local.size(), 0);
  for (const ScapePart& p : m.parts) drives[static_cast<size_t>(p.driving_joint)] = 1;
  size_t kept = 0;
  for (size_t j = 0; j < local.size(); ++j) {
    if (drives[j]) continue;
    EXPECT_LE(local[j].angularDistance(m.skeleton.rest_local[j].rotation), kExactRad) << m.skeleton.names[j];
    ++kept;
  }
  EXPECT_GT(kept, 100u);  // MakeHuman: 163 joints, 20 of them drive parts
}

// Mean and largest R_part error over the meshes and parts of `set` (the part of the largest in `worst`).
std::pair<double, double> PartRotationErrors(const ScapeModel& m, const PosedSet& set, std::string& worst) {
  double sum = 0, largest = 0;
  for (const ScapeTrainingMesh& mesh : set.meshes) {
    const std::vector<Mat3> estimated = EstimatePartRotations(m, mesh.positions);
    const std::vector<Mat3> truth = TruePartRotations(m, mesh.local_rotations);
    for (size_t p = 0; p < truth.size(); ++p) {
      const double angle = AngleBetween(estimated[p], truth[p]);
      sum += angle;
      if (angle > largest) worst = m.parts[p].name;
      largest = std::max(largest, angle);
    }
  }
  return {sum / static_cast<double>(set.meshes.size() * m.parts.size()), largest};
}

TEST(ScapeProcrustesMakeHuman, DqsPosesGiveTheirPartRotations) {
  MOCAP_REQUIRE_MAKEHUMAN_SET();
  const MakeHumanSet& s = Set();
  std::string worst, worst_synth;
  const auto [mean, largest] = PartRotationErrors(s.model, s.train, worst);
  const auto [mean_synth, largest_synth] = PartRotationErrors(s.model, s.synth, worst_synth);
  std::printf("makehuman DQS poses, R_part error (%zu poses x %zu parts): driving joints turned mean %.3g deg max %.3g "
              "(%s); every joint turned (synth's poses) mean %.3g max %.3g (%s)\n",
              s.train.meshes.size(), s.model.parts.size(), mean * kRadToDeg, largest * kRadToDeg, worst.c_str(),
              mean_synth * kRadToDeg, largest_synth * kRadToDeg, worst_synth.c_str());
  // The skin blends across each joint, so no part moves rigidly; the worst are the small parts
  // next to a joint that turns far (the clavicles beside the shoulders: 5 deg on average) and the
  // root between the legs and the spine. Measured: mean 1.59 deg, max 10.7 (root).
  EXPECT_LE(mean, 2.0 * kDegToRad);
  EXPECT_LE(largest, 14.0 * kDegToRad);
  // synth also turns joints inside a part (upperarm02 within the upper arm's part, the fingers in
  // the hand's, spine04 in spine05's): the best rigid fit then lies between the joints' rotations.
  EXPECT_GT(largest_synth, largest);
}

// Held-out vertex error of `model` (S = I) in poses given by `rotations` of each mesh.
VertexError HeldOutError(const ScapeModel& model, const PosedSet& held_out, bool procrustes) {
  const ScapeSolver solver = *ScapeSolver::Factor(model);
  const ScapeBody body = *ScapeBody::Bind(model, solver, {});
  ScapeSolver::Scratch scratch;
  std::vector<double> y(model.template_positions.size());
  VertexError total;
  for (const ScapeTrainingMesh& m : held_out.meshes) {
    const std::vector<Quat> q = procrustes ? EstimatePoseRotations(model, m.positions) : m.local_rotations;
    EXPECT_TRUE(body.Evaluate({q, {}}, y, scratch));
    const VertexError e = TranslationFreeVertexError(y, m.positions);
    total.mean += e.mean / static_cast<double>(held_out.meshes.size());
    total.max = std::max(total.max, e.max);
  }
  return total;
}

TEST(ScapeProcrustesMakeHuman, PoseModelFromEstimatedRotationsIsCloseToTheTrueOnes) {
  MOCAP_REQUIRE_MAKEHUMAN_SET();
  const MakeHumanSet& s = Set();
  ScapeModel from_truth = s.model, from_procrustes = s.model;
  ASSERT_EQ(LearnPoseModel(from_truth, s.train.meshes), "");
  std::vector<ScapeTrainingMesh> estimated = s.train.meshes;
  for (ScapeTrainingMesh& m : estimated) m.local_rotations = EstimatePoseRotations(s.model, m.positions);
  ASSERT_EQ(LearnPoseModel(from_procrustes, estimated), "");
  const VertexError rigid = HeldOutError(s.model, s.held_out, false);
  const VertexError truth = HeldOutError(from_truth, s.held_out, false);
  const VertexError procrustes = HeldOutError(from_procrustes, s.held_out, false);
  const VertexError procrustes_both = HeldOutError(from_procrustes, s.held_out, true);
  std::printf("makehuman held-out poses (%zu; %zu training, dm): rigid mean %.4g max %.4g; trained on true rotations "
              "mean %.4g max %.4g; on Procrustes rotations mean %.4g max %.4g (held-out rotations by Procrustes too: "
              "mean %.4g max %.4g)\n",
              s.held_out.meshes.size(), s.train.meshes.size(), rigid.mean, rigid.max, truth.mean, truth.max,
              procrustes.mean, procrustes.max, procrustes_both.mean, procrustes_both.max);
  // Measured (dm): rigid 0.141, true rotations 0.0771, Procrustes 0.0819 (0.0709 when the
  // held-out poses' rotations come from Procrustes too, i.e. each part's best rigid fit).
  EXPECT_LT(truth.mean, 0.7 * rigid.mean);
  EXPECT_LE(procrustes.mean, 1.15 * truth.mean);
}

}  // namespace
}  // namespace mocap::body
