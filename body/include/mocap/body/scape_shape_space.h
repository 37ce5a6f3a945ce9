// SPDX-License-Identifier: MIT
// The bodies of a SCAPE model in one pose as an affine function of the shape coefficients:
//   Y(beta) = Y0 + sum_i beta_i D_i      (#V x 3 each)
// This is exact, not a linearization: the predicted edges R S(beta) Q vhat are affine in beta
// (S is), the vertex solve is linear in the edges, and placement translates each component by
// a target (independent of beta) minus a mean of solved vertices (scape_solver.h). So Y0 is the
// body of beta = 0 and D_i = Y(e_i) - Y0, K + 1 evaluations once; afterwards a body costs one
// matrix-vector product (3V x K), and its derivatives with respect to beta are the D_i.
// Fitting to silhouettes and reshaping by measurements both work in this space.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mocap/body/scape_body.h"

namespace mocap::body {

class ScapeShapeSpace {
 public:
  // The space of `model` in `pose` (all of the model's shape components). Nullopt with the
  // reason in `error` as ScapeBody::Bind, or when the pose does not fit the skeleton.
  static std::optional<ScapeShapeSpace> Make(const ScapeModel& model, const ScapeSolver& solver, const ScapePose& pose,
                                             std::string* error = nullptr);

  // Y(beta) into `positions` (#V x 3); coefficients past beta's end are 0, past the model's are
  // ignored.
  void Positions(std::span<const double> beta, std::span<double> positions) const;
  std::vector<double> Positions(std::span<const double> beta) const;

  size_t vertex_count() const { return static_cast<size_t>(mean_.size()) / 3; }
  size_t component_count() const { return static_cast<size_t>(basis_.cols()); }
  const Eigen::VectorXd& mean() const { return mean_; }    // 3V: Y0
  const Eigen::MatrixXd& basis() const { return basis_; }  // 3V x K: column i = D_i

 private:
  Eigen::VectorXd mean_;
  Eigen::MatrixXd basis_;
};

}  // namespace mocap::body
