// SPDX-License-Identifier: MIT
// A small SCAPE shape model of the MakeHuman body for the silhouette and reshaping tests, built in
// memory: the rigid dominant-joint model (Q = I) with a shape basis learned from 16 bodies, each
// base.obj plus a convex mix of up to 3 of the shared targets (as `mocap scape synth` makes
// them), keeping 8 components; and the model's space of bodies in the rest pose. About a second
// in an optimized build (ctest runs each test in its own process, so each test pays it once).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <vector>

#include "mocap/body/scape_shape_space.h"
#include "mocap/body/scape_training.h"
#include "mocap/body/training_set.h"
#include "mocap/formats/makehuman.h"
#include "scape_test_mesh.h"
#include "test_data.h"

namespace mocap::body::test {

inline constexpr int kShapeBodies = 16;
inline constexpr int kShapeComponents = 8;

struct ShapeModelFixture {
  ScapeModel model;
  std::optional<ScapeSolver> solver;
  std::optional<ScapeShapeSpace> space;  // rest pose
  std::vector<std::vector<double>> bodies;  // the training bodies
};

inline std::vector<std::vector<double>> MakeHumanShapeBodies(const formats::MakeHumanBody& body, int count,
                                                             uint64_t seed) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(mocap::test::SharedData() / "body_models" / "makehuman" / "targets"))
    files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<formats::MakeHumanTarget> targets;
  for (const auto& f : files) {
    auto t = formats::ReadMakeHumanTarget(f.string(), body.obj_vertex_count);
    EXPECT_TRUE(t.ok()) << t.diagnostics.FormatAll();
    if (t.ok()) targets.push_back(std::move(*t.value));
  }
  TrainingRandom random(seed);
  const std::vector<float>& kept = body.skinned.mesh.positions;
  std::vector<std::vector<double>> bodies;
  std::vector<float> full(3 * body.obj_vertex_count);
  for (int i = 0; i < count && !targets.empty(); ++i) {
    std::fill(full.begin(), full.end(), 0.0f);
    for (size_t k = 0; k < body.source_vertex.size(); ++k) std::copy_n(&kept[3 * k], 3, &full[3 * size_t(body.source_vertex[k])]);
    const ShapeMix mix = RandomShapeMix(static_cast<uint32_t>(targets.size()), 3, random);
    for (size_t t = 0; t < mix.targets.size(); ++t) formats::ApplyMakeHumanTarget(targets[mix.targets[t]], mix.weights[t], full);
    std::vector<double>& b = bodies.emplace_back(kept.size());
    for (size_t k = 0; k < body.source_vertex.size(); ++k) {
      for (int a = 0; a < 3; ++a) b[3 * k + a] = full[3 * size_t(body.source_vertex[k]) + a];
    }
  }
  return bodies;
}

// Built in place: the space was made with the solver, which must not move.
inline void LoadShapeModel(ShapeModelFixture& f) {
  formats::MakeHumanOptions options;
  options.compute_normals = false;
  const auto folder = (mocap::test::SharedData() / "body_models" / "makehuman").string();
  const auto mh = formats::LoadMakeHuman(formats::MakeHumanFolderPaths(folder), options);
  ASSERT_TRUE(mh.ok()) << mh.diagnostics.FormatAll();
  auto rigid = RigidScapeModel(mh.value->skeleton, mh.value->skinned);
  ASSERT_TRUE(rigid.ok()) << rigid.diagnostics.FormatAll();
  f.model = std::move(*rigid.value);
  f.bodies = MakeHumanShapeBodies(*mh.value, kShapeBodies, 11);
  ASSERT_EQ(f.bodies.size(), static_cast<size_t>(kShapeBodies));
  ASSERT_EQ(LearnShapeModel(f.model, f.bodies, kShapeComponents, 1.0), "");
  std::string error;
  f.solver = ScapeSolver::Factor(f.model, &error);
  ASSERT_TRUE(f.solver) << error;
  const std::vector<Quat> rest = RestRotations(f.model.skeleton);
  f.space = ScapeShapeSpace::Make(f.model, *f.solver, {rest, {}}, &error);
  ASSERT_TRUE(f.space) << error;
}

inline const ShapeModelFixture& ShapeModel() {
  static ShapeModelFixture fixture;
  static const bool loaded = (LoadShapeModel(fixture), true);
  (void)loaded;
  return fixture;
}

#define MOCAP_REQUIRE_SHAPE_MODEL() \
  MOCAP_REQUIRE_SHARED();           \
  ASSERT_TRUE(::mocap::body::test::ShapeModel().space) << "the MakeHuman shape model did not build"

// Coefficients the model never saw: normal with the model's variances (Box-Muller on SplitMix64),
// clamped to 2.5 standard deviations.
inline std::vector<double> UnseenShape(const ScapeModel& model, uint64_t seed) {
  TrainingRandom random(seed);
  std::vector<double> beta;
  for (double v : model.shape.variances) {
    const double u1 = std::max(random.Uniform(), 1e-12), u2 = random.Uniform();
    const double z = std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
    beta.push_back(std::clamp(z, -2.5, 2.5) * std::sqrt(v));
  }
  return beta;
}

}  // namespace mocap::body::test
