// SPDX-License-Identifier: MIT
// Reshaping a SCAPE body by measurements (after Allen et al. 2003 and Zhou et al. 2010): a linear
// map from measurements (body_measurements.h) to shape coefficients, learned over training bodies,
//   beta ~ offset + A (m - mean_m)       (least squares over the bodies; A is K x M)
// then a person's beta0 is moved along A's columns only, beta = beta0 + A z, with z solving
// m(beta) = target for the M named measurements. The rest of beta0 (its component outside the
// span of A, which the measurements do not explain) is kept exactly. The map is learned for the
// measurements that are set, so the others follow as they correlate over the training bodies.
// z: the linear map's guess (z = target - m(beta0)), then Newton's method with a finite-difference
// Jacobian (M + 1 bodies a step, cheap in a ScapeShapeSpace) until every named measurement is
// within `tolerance` of its target, relatively.
#pragma once

#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "mocap/body/body_measurements.h"
#include "mocap/body/scape_shape_space.h"

namespace mocap::body {

struct ReshapeMap {
  std::vector<Measurement> measurements;  // M, the map's inputs
  Eigen::MatrixXd slopes;                 // K x M: A
  Eigen::VectorXd offset;                 // K: beta at the mean measurements
  Eigen::VectorXd mean_measurements;      // M
};

// The map for `which` (M distinct measurements) from training bodies (N >= M + 2; beta and the
// body's measurements each). Empty on success, else why not (too few bodies, a measurement that
// is NaN for a body, measurements that do not vary independently over the bodies).
std::string LearnReshapeMap(std::span<const std::vector<double>> betas, std::span<const BodyMeasurements> measured,
                            std::span<const Measurement> which, ReshapeMap& map);

struct ReshapeTarget {
  Measurement measurement = Measurement::kHeight;
  double value = 0;  // the mesh's units (volume: cubed)
};

struct ReshapeOptions {
  double tolerance = 1e-4;  // relative
  int max_iterations = 20;  // Newton steps
  Vec3 up = Vec3::UnitY();
};

struct ReshapeResult {
  std::vector<double> beta;         // K
  BodyMeasurements before, after;   // of Y(beta0), Y(beta)
  int iterations = 0;               // Newton steps taken
  bool reached = false;             // every target within tolerance
  std::string failure;              // why not reached
};

// `targets`: one per measurement of the map, in any order.
ReshapeResult Reshape(const ScapeShapeSpace& space, std::span<const uint32_t> triangles, const ReshapeMap& map,
                      std::span<const double> beta0, std::span<const ReshapeTarget> targets,
                      const ReshapeOptions& options = {});

}  // namespace mocap::body
