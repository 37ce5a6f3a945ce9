// SPDX-License-Identifier: MIT
// The affine shape space (scape_shape_space.h) and reshaping by measurements (scape_reshape.h) on
// the MakeHuman shape model of makehuman_shape_model.h: issue 16 asks that requested heights and
// volumes be reached within 0.5% and that the coefficients the measurements do not explain stay.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdio>

#include "makehuman_shape_model.h"
#include "mocap/body/scape_reshape.h"

namespace mocap::body {
namespace {

using test::ShapeModel;

constexpr double kReached = 0.005;  // issue 16: within 0.5%

TEST(ScapeShapeSpace, MatchesTheModelsEvaluation) {
  MOCAP_REQUIRE_SHAPE_MODEL();
  const test::ShapeModelFixture& f = ShapeModel();
  const std::vector<double> beta = test::UnseenShape(f.model, 5);
  std::vector<double> expected;
  std::string error;
  ASSERT_TRUE(EvaluateScape(f.model, *f.solver, test::RestRotations(f.model.skeleton), beta, expected, &error)) << error;
  const std::vector<double> y = f.space->Positions(beta);
  double worst = 0;
  for (size_t i = 0; i < y.size(); ++i) worst = std::max(worst, std::abs(y[i] - expected[i]));
  EXPECT_LE(worst, 1e-9 * test::TemplateExtent(f.model));
}

// The map over the training bodies (their fitted coefficients, the model's bodies measured).
ReshapeMap HeightVolumeMap() {
  const test::ShapeModelFixture& f = ShapeModel();
  const ScapeShapeFitter fitter(f.model);
  std::vector<std::vector<double>> betas;
  std::vector<BodyMeasurements> measured;
  for (const std::vector<double>& b : f.bodies) {
    betas.push_back(fitter.Coefficients(b));
    measured.push_back(MeasureBody(f.space->Positions(betas.back()), f.model.triangles, Vec3::UnitY()));
  }
  ReshapeMap map;
  const Measurement which[] = {Measurement::kHeight, Measurement::kVolume};
  EXPECT_EQ(LearnReshapeMap(betas, measured, which, map), "");
  return map;
}

TEST(ScapeReshape, ReachesHeightAndVolumeAndKeepsTheRest) {
  MOCAP_REQUIRE_SHAPE_MODEL();
  const test::ShapeModelFixture& f = ShapeModel();
  const ReshapeMap map = HeightVolumeMap();
  ASSERT_EQ(map.slopes.cols(), 2);
  // The projector onto what the measurements do not explain (the complement of A's columns).
  const Eigen::MatrixXd a = map.slopes;
  const Eigen::MatrixXd outside = Eigen::MatrixXd::Identity(a.rows(), a.rows()) - a * (a.transpose() * a).inverse() * a.transpose();
  const double changes[5][2] = {{1.03, 1.10}, {0.97, 0.95}, {1.0, 1.08}, {1.05, 1.0}, {0.98, 1.12}};
  double worst = 0, outside_change = 0;
  for (int i = 0; i < 5; ++i) {
    const std::vector<double> beta0 = test::UnseenShape(f.model, 300 + static_cast<uint64_t>(i));
    const BodyMeasurements m0 = MeasureBody(f.space->Positions(beta0), f.model.triangles, Vec3::UnitY());
    const ReshapeTarget targets[] = {{Measurement::kHeight, changes[i][0] * m0[Measurement::kHeight]},
                                     {Measurement::kVolume, changes[i][1] * m0[Measurement::kVolume]}};
    const ReshapeResult r = Reshape(*f.space, f.model.triangles, map, beta0, targets);
    ASSERT_TRUE(r.reached) << r.failure;
    // Measured again, independently of the reshape's own bookkeeping.
    const BodyMeasurements m = MeasureBody(f.space->Positions(r.beta), f.model.triangles, Vec3::UnitY());
    for (const ReshapeTarget& t : targets) worst = std::max(worst, std::abs(m[t.measurement] / t.value - 1));
    Eigen::VectorXd change(a.rows());
    for (Eigen::Index c = 0; c < change.size(); ++c) change[c] = r.beta[static_cast<size_t>(c)] - beta0[static_cast<size_t>(c)];
    outside_change = std::max(outside_change, (outside * change).norm() / change.norm());
    std::printf("reshape %d: height %.3f -> %.3f (target %.3f), volume %.2f -> %.2f (target %.2f), waist %.3f -> %.3f, "
                "%d Newton steps\n",
                i, m0[Measurement::kHeight], m[Measurement::kHeight], targets[0].value, m0[Measurement::kVolume],
                m[Measurement::kVolume], targets[1].value, m0[Measurement::kWaist], m[Measurement::kWaist], r.iterations);
  }
  std::printf("reshape: worst relative miss %.2e; change outside the measured directions %.2e of the change\n", worst,
              outside_change);
  EXPECT_LT(worst, kReached);
  EXPECT_LT(outside_change, 1e-9);
}

TEST(ScapeReshape, MapNeedsEnoughVaryingBodies) {
  std::vector<std::vector<double>> betas(3, std::vector<double>{1, 2});
  std::vector<BodyMeasurements> measured(3);
  for (BodyMeasurements& m : measured) m.values.fill(1.0);
  const Measurement both[] = {Measurement::kHeight, Measurement::kVolume};
  ReshapeMap map;
  EXPECT_EQ(LearnReshapeMap(betas, measured, both, map),
            "3 training bodies cannot give a map of 2 measurements (at least 4 are needed)");
  const Measurement one[] = {Measurement::kHeight};
  EXPECT_EQ(LearnReshapeMap(betas, measured, one, map), "height does not vary over the training bodies");
  betas.resize(4, std::vector<double>{1, 2});
  measured.resize(4);
  for (size_t i = 0; i < 4; ++i) measured[i].values = {1.0 + i, 2.0 + 2.0 * i, 1, 1, 1};
  EXPECT_EQ(LearnReshapeMap(betas, measured, both, map), "the measurements do not vary independently over the training bodies");
}

}  // namespace
}  // namespace mocap::body
