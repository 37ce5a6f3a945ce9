// SPDX-License-Identifier: MIT
#include "mocap/body/scape_shape_space.h"

#include <algorithm>

namespace mocap::body {

std::optional<ScapeShapeSpace> ScapeShapeSpace::Make(const ScapeModel& model, const ScapeSolver& solver,
                                                     const ScapePose& pose, std::string* error) {
  const size_t k = model.shape.component_count();
  const size_t n = model.template_positions.size();
  ScapeShapeSpace space;
  space.mean_.resize(static_cast<Eigen::Index>(n));
  space.basis_.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(k));
  ScapeSolver::Scratch scratch;
  std::vector<double> beta(k, 0.0), y(n);
  for (size_t i = 0; i <= k; ++i) {  // i = 0: beta = 0, then each unit coefficient
    if (i > 0) beta[i - 1] = 1;
    std::optional<ScapeBody> body = ScapeBody::Bind(model, solver, beta, error);
    if (!body) return std::nullopt;
    if (!body->Evaluate(pose, y, scratch)) {
      if (error) *error = "the pose does not have the model skeleton's joint count";
      return std::nullopt;
    }
    const Eigen::Map<const Eigen::VectorXd> yi(y.data(), static_cast<Eigen::Index>(n));
    if (i == 0)
      space.mean_ = yi;
    else
      space.basis_.col(static_cast<Eigen::Index>(i - 1)) = yi - space.mean_;
    if (i > 0) beta[i - 1] = 0;
  }
  return space;
}

void ScapeShapeSpace::Positions(std::span<const double> beta, std::span<double> positions) const {
  const auto k = static_cast<Eigen::Index>(std::min(beta.size(), component_count()));
  Eigen::Map<Eigen::VectorXd> out(positions.data(), mean_.size());
  out = mean_ + basis_.leftCols(k) * Eigen::Map<const Eigen::VectorXd>(beta.data(), k);
}

std::vector<double> ScapeShapeSpace::Positions(std::span<const double> beta) const {
  std::vector<double> y(static_cast<size_t>(mean_.size()));
  Positions(beta, y);
  return y;
}

}  // namespace mocap::body
