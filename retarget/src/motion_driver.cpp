// SPDX-License-Identifier: MIT
#include "mocap/retarget/motion_driver.h"

#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cmath>

#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skeleton/resample.h"

namespace mocap::retarget {
namespace {

Mat3 RotationPart(const Mat4& m) {
  Mat3 r = m.topLeftCorner<3, 3>();
  for (int c = 0; c < 3; ++c) {
    const double n = r.col(c).norm();
    if (n > 0) r.col(c) /= n;
  }
  return r;
}

// Nearest proper signed permutation matrix to r, and the angle between them.
Mat3 NearestAxisPermutation(const Mat3& r, double& angle_rad) {
  static const std::array<std::array<int, 3>, 6> perms = {{{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  Mat3 best = Mat3::Identity();
  double best_trace = -10;
  for (const auto& p : perms) {
    for (int signs = 0; signs < 8; ++signs) {
      Mat3 m = Mat3::Zero();
      for (int c = 0; c < 3; ++c) m(p[static_cast<size_t>(c)], c) = (signs >> c) & 1 ? -1.0 : 1.0;
      if (m.determinant() < 0) continue;
      const double tr = (m.transpose() * r).trace();
      if (tr > best_trace) {
        best_trace = tr;
        best = m;
      }
    }
  }
  angle_rad = std::acos(std::clamp((best_trace - 1.0) / 2.0, -1.0, 1.0));
  return best;
}

// Target joint -> source joint of the same name (-1 when none); fills the report's counts.
std::vector<int32_t> MatchByName(const Skeleton& target, const Skeleton& source, DriveReport& report) {
  std::vector<int32_t> source_of_target(static_cast<size_t>(target.joint_count()), -1);
  std::vector<uint8_t> source_used(static_cast<size_t>(source.joint_count()), 0);
  for (size_t j = 0; j < source_of_target.size(); ++j) {
    if (auto m = source.FindJoint(target.names[j])) {
      source_of_target[j] = *m;
      source_used[static_cast<size_t>(*m)] = 1;
      ++report.matched;
    } else {
      report.unmatched_target.push_back(target.names[j]);
    }
  }
  for (size_t m = 0; m < source_used.size(); ++m) {
    if (!source_used[m]) report.unmatched_source.push_back(source.names[m]);
  }
  return source_of_target;
}

// Do the rest poses agree: the same local rest transform (relative `tolerance`) and the same
// parent for every matched joint?
bool SameRest(const Skeleton& target, const Skeleton& source, const std::vector<int32_t>& source_of_target,
              double tolerance) {
  for (size_t j = 0; j < source_of_target.size(); ++j) {
    const int32_t m = source_of_target[j];
    if (m < 0) continue;
    const Transform& a = target.rest_local[j];
    const Transform& b = source.rest_local[static_cast<size_t>(m)];
    const double len = std::max({1.0, a.translation.norm(), b.translation.norm()});
    if ((a.translation - b.translation).norm() > tolerance * len ||
        std::min((a.rotation.coeffs() - b.rotation.coeffs()).norm(), (a.rotation.coeffs() + b.rotation.coeffs()).norm()) >
            tolerance) {
      return false;
    }
    const int32_t tp = target.parents[j];
    const int32_t sp = source.parents[static_cast<size_t>(m)];
    if ((tp < 0) != (sp < 0) || (tp >= 0 && source_of_target[static_cast<size_t>(tp)] != sp)) return false;
  }
  return true;
}

// Least-squares similarity q ~ qc + s * C * (p - pc) (Umeyama), C snapped to the nearest axis
// permutation within 20 degrees. False (nothing set) when the points do not determine it.
bool FitSimilarity(const std::vector<Vec3>& p, const std::vector<Vec3>& q, Mat3& axes, double& scale,
                   double& residual) {
  if (p.size() < 3) return false;
  Vec3 pc = Vec3::Zero(), qc = Vec3::Zero();
  for (size_t i = 0; i < p.size(); ++i) {
    pc += p[i];
    qc += q[i];
  }
  pc /= static_cast<double>(p.size());
  qc /= static_cast<double>(q.size());
  Mat3 h = Mat3::Zero();
  double var_p = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    h += (q[i] - qc) * (p[i] - pc).transpose();
    var_p += (p[i] - pc).squaredNorm();
  }
  const Eigen::JacobiSVD<Mat3> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(var_p > 0 && sv(1) > 1e-9 * sv(0) && sv(0) > 0)) return false;
  Eigen::Vector3d d(1, 1, (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1);
  Mat3 r = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
  double angle = 0;
  const Mat3 snapped = NearestAxisPermutation(r, angle);
  if (angle < 20.0 * kDegToRad) r = snapped;
  axes = r;
  scale = (sv(0) + sv(1) + d(2) * sv(2)) / var_p;
  if (!(scale > 0) || !std::isfinite(scale)) scale = 1.0;
  double res = 0;
  for (size_t i = 0; i < p.size(); ++i) res += (q[i] - qc - scale * axes * (p[i] - pc)).squaredNorm();
  residual = std::sqrt(res / static_cast<double>(p.size()));
  return true;
}

}  // namespace

std::string DriveReport::Summary() const {
  std::string s = mode == DriveMode::kDirect ? "direct" : "world-delta";
  s += ", " + std::to_string(matched) + " joints matched by name";
  if (!unmatched_target.empty()) s += ", " + std::to_string(unmatched_target.size()) + " mesh joints kept at rest";
  if (!unmatched_source.empty()) s += ", " + std::to_string(unmatched_source.size()) + " motion joints ignored";
  if (mode == DriveMode::kWorldDelta) s += ", length scale " + std::to_string(scale);
  return s;
}

bool MotionDriver::Init(const Skeleton& target, const Motion& source, const DriveOptions& options,
                        DriveReport& report, Diagnostics& diagnostics) {
  target_ = &target;
  source_ = &source;
  report = DriveReport{};
  if (const std::string e = source.clip.Validate(source.skeleton); !e.empty()) {
    diagnostics.Error(DiagCode::kInvalidModel, {}, "motion: " + e);
    return false;
  }
  source_of_target_ = MatchByName(target, source.skeleton, report);
  if (report.matched == 0) {
    diagnostics.Error(DiagCode::kRetargetMapping, {}, "no joint name of the motion matches the mesh skeleton");
    return false;
  }
  target_rest_model_ = RestModelTransforms(target);
  source_rest_model_ = RestModelTransforms(source.skeleton);
  const bool same_rest = SameRest(target, source.skeleton, source_of_target_, options.rest_tolerance);
  mode_ = options.mode == DriveMode::kAuto ? (same_rest ? DriveMode::kDirect : DriveMode::kWorldDelta) : options.mode;
  report.mode = mode_;
  axes_ = Mat3::Identity();
  scale_ = 1.0;
  if (mode_ == DriveMode::kWorldDelta && options.fit_axes) FitRestAxes(report);
  report.axes = axes_;
  report.scale = scale_;
  return true;
}

// C and s from the matched joints' rest positions (source -> target).
void MotionDriver::FitRestAxes(DriveReport& report) {
  std::vector<Vec3> p, q;
  for (size_t j = 0; j < source_of_target_.size(); ++j) {
    const int32_t m = source_of_target_[j];
    if (m < 0) continue;
    p.push_back(source_rest_model_[static_cast<size_t>(m)].topRightCorner<3, 1>());
    q.push_back(target_rest_model_[j].topRightCorner<3, 1>());
  }
  FitSimilarity(p, q, axes_, scale_, report.axis_fit_residual);
}

void MotionDriver::Evaluate(double time_s, std::vector<Mat4>& model_from_joint) const {
  const Skeleton& target = *target_;
  const Skeleton& source = source_->skeleton;
  SampleLocalPoseOrRest(source, source_->clip, time_s, source_local_);
  model_from_joint.resize(static_cast<size_t>(target.joint_count()));
  if (mode_ == DriveMode::kWorldDelta) {
    EvaluateWorldDelta(model_from_joint);
    return;
  }
  target_local_.resize(model_from_joint.size());
  for (size_t j = 0; j < target_local_.size(); ++j) {
    const int32_t m = source_of_target_[j];
    target_local_[j] = m < 0 ? target.rest_local[j] : source_local_[static_cast<size_t>(m)];
  }
  LocalToModelJob{target.parents, target_local_, model_from_joint}.Run();
}

// R_target_world = C * R_source_world * R_source_rest^T * C^T * R_target_rest (see the header).
void MotionDriver::EvaluateWorldDelta(std::vector<Mat4>& model_from_joint) const {
  const Skeleton& target = *target_;
  source_model_.resize(source_local_.size());
  LocalToModelJob{source_->skeleton.parents, source_local_, source_model_}.Run();
  for (size_t j = 0; j < model_from_joint.size(); ++j) {
    const int32_t p = target.parents[j];
    const int32_t m = source_of_target_[j];
    const Mat4 rest_local = target.rest_local[j].ToMatrix();
    Mat4 world = p < 0 ? rest_local : Mat4(model_from_joint[static_cast<size_t>(p)] * rest_local);
    if (m >= 0) {
      const size_t ms = static_cast<size_t>(m);
      const Mat3 delta = RotationPart(source_model_[ms]) * RotationPart(source_rest_model_[ms]).transpose();
      world.topLeftCorner<3, 3>() = axes_ * delta * axes_.transpose() * RotationPart(target_rest_model_[j]);
      if (p < 0) {
        const Vec3 moved = source_model_[ms].topRightCorner<3, 1>() - source_rest_model_[ms].topRightCorner<3, 1>();
        world.topRightCorner<3, 1>() = target_rest_model_[j].topRightCorner<3, 1>() + scale_ * (axes_ * moved);
      }
    }
    model_from_joint[j] = world;
  }
}

}  // namespace mocap::retarget
