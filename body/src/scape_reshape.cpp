// SPDX-License-Identifier: MIT
#include "mocap/body/scape_reshape.h"

#include <Eigen/Dense>
#include <cmath>

namespace mocap::body {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kStep = 1e-4;  // finite differences: of the target's magnitude, in measurement units

VectorXd Selected(const BodyMeasurements& m, std::span<const Measurement> which) {
  VectorXd out(static_cast<Index>(which.size()));
  for (size_t i = 0; i < which.size(); ++i) out[static_cast<Index>(i)] = m[which[i]];
  return out;
}

BodyMeasurements MeasureBeta(const ScapeShapeSpace& space, std::span<const uint32_t> triangles, const VectorXd& beta,
                             const Vec3& up) {
  const std::vector<double> y = space.Positions(std::span<const double>(beta.data(), static_cast<size_t>(beta.size())));
  return MeasureBody(y, triangles, up);
}

}  // namespace

std::string LearnReshapeMap(std::span<const std::vector<double>> betas, std::span<const BodyMeasurements> measured,
                            std::span<const Measurement> which, ReshapeMap& map) {
  const size_t n = betas.size(), m = which.size();
  if (m == 0) return "no measurement to learn a map for";
  if (n != measured.size()) return "the bodies' coefficients and measurements differ in number";
  if (n < m + 2) {
    return std::to_string(n) + " training bodies cannot give a map of " + std::to_string(m) +
           " measurements (at least " + std::to_string(m + 2) + " are needed)";
  }
  size_t k = 0;
  for (const std::vector<double>& b : betas) k = std::max(k, b.size());
  MatrixXd x(static_cast<Index>(n), static_cast<Index>(m)), y = MatrixXd::Zero(static_cast<Index>(n), static_cast<Index>(k));
  for (size_t i = 0; i < n; ++i) {
    x.row(static_cast<Index>(i)) = Selected(measured[i], which).transpose();
    if (!x.row(static_cast<Index>(i)).allFinite()) {
      for (Measurement w : which) {
        if (!std::isfinite(measured[i][w])) return std::string(MeasurementName(w)) + " of training body " + std::to_string(i + 1) + " cannot be measured";
      }
    }
    for (size_t c = 0; c < betas[i].size(); ++c) y(static_cast<Index>(i), static_cast<Index>(c)) = betas[i][c];
  }
  map.measurements.assign(which.begin(), which.end());
  map.mean_measurements = x.colwise().mean().transpose();
  map.offset = y.colwise().mean().transpose();
  x.rowwise() -= map.mean_measurements.transpose();
  y.rowwise() -= map.offset.transpose();
  // Least squares x A^T = y, with the columns scaled to unit spread for the rank decision.
  const VectorXd spread = x.colwise().norm().transpose();
  for (Index c = 0; c < x.cols(); ++c) {
    if (!(spread[c] > 0)) return std::string(MeasurementName(which[static_cast<size_t>(c)])) + " does not vary over the training bodies";
  }
  const MatrixXd scaled = x * spread.cwiseInverse().asDiagonal();
  const Eigen::ColPivHouseholderQR<MatrixXd> qr(scaled);
  if (qr.rank() < static_cast<Index>(m)) return "the measurements do not vary independently over the training bodies";
  map.slopes = (spread.cwiseInverse().asDiagonal() * qr.solve(y)).transpose();
  return "";
}

ReshapeResult Reshape(const ScapeShapeSpace& space, std::span<const uint32_t> triangles, const ReshapeMap& map,
                      std::span<const double> beta0, std::span<const ReshapeTarget> targets,
                      const ReshapeOptions& options) {
  ReshapeResult result;
  const auto m = static_cast<Index>(map.measurements.size()), k = static_cast<Index>(space.component_count());
  VectorXd target(m), start = VectorXd::Zero(k);
  for (Index i = 0; i < std::min<Index>(k, static_cast<Index>(beta0.size())); ++i) start[i] = beta0[static_cast<size_t>(i)];
  for (Index i = 0; i < m; ++i) {
    const Measurement want = map.measurements[static_cast<size_t>(i)];
    bool found = false;
    for (const ReshapeTarget& t : targets) {
      if (t.measurement == want) target[i] = t.value, found = true;
    }
    if (!found) {
      result.failure = std::string("no target for ") + MeasurementName(want);
      return result;
    }
  }
  const MatrixXd slopes = map.slopes.topRows(std::min(k, map.slopes.rows()));
  auto beta_of = [&](const VectorXd& z) {
    VectorXd b = start;
    b.head(slopes.rows()) += slopes * z;
    return b;
  };
  result.before = MeasureBeta(space, triangles, start, options.up);
  VectorXd z = target - Selected(result.before, map.measurements);  // the linear map's guess
  for (;; ++result.iterations) {
    result.after = MeasureBeta(space, triangles, beta_of(z), options.up);
    const VectorXd residual = Selected(result.after, map.measurements) - target;
    if (!residual.allFinite()) {
      result.failure = "a measurement of the reshaped body cannot be taken";
      break;
    }
    if ((residual.array().abs() <= options.tolerance * target.array().abs()).all()) {
      result.reached = true;
      break;
    }
    if (result.iterations == options.max_iterations) {
      result.failure = "the targets were not reached in " + std::to_string(options.max_iterations) + " steps";
      break;
    }
    MatrixXd jacobian(m, m);
    for (Index j = 0; j < m; ++j) {
      VectorXd zj = z;
      const double h = kStep * std::max(std::abs(target[j]), 1e-12);
      zj[j] += h;
      jacobian.col(j) = (Selected(MeasureBeta(space, triangles, beta_of(zj), options.up), map.measurements) -
                         Selected(result.after, map.measurements)) / h;
    }
    const VectorXd step = jacobian.fullPivLu().solve(residual);
    if (!step.allFinite()) {
      result.failure = "the measurements stopped responding to the shape";
      break;
    }
    z -= step;
  }
  const VectorXd beta = beta_of(z);
  result.beta.assign(beta.data(), beta.data() + beta.size());
  return result;
}

}  // namespace mocap::body
