// SPDX-License-Identifier: MIT
#include "mocap/skin/motion_driver.h"

#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cmath>

#include "mocap/skeleton/local_to_model_job.h"

namespace mocap::skin {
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

}  // namespace

std::string DriveReport::Summary() const {
  std::string s = mode == DriveMode::kDirect ? "direct" : "world-delta";
  s += ", " + std::to_string(matched) + " joints matched by name";
  if (!unmatched_target.empty()) s += ", " + std::to_string(unmatched_target.size()) + " mesh joints kept at rest";
  if (!unmatched_source.empty()) s += ", " + std::to_string(unmatched_source.size()) + " motion joints ignored";
  if (mode == DriveMode::kWorldDelta) s += ", length scale " + std::to_string(scale);
  return s;
}

void SampleLocal(const Skeleton& skeleton, const Clip& clip, double time_s, std::vector<Transform>& local) {
  const size_t joints = static_cast<size_t>(skeleton.joint_count());
  local.resize(joints);
  if (clip.frame_count <= 0) {
    for (size_t j = 0; j < joints; ++j) local[j] = skeleton.rest_local[j];
    return;
  }
  double f = clip.frame_time_s > 0 ? (time_s - clip.start_time_s) / clip.frame_time_s : 0.0;
  if (!std::isfinite(f)) f = 0;
  f = std::clamp(f, 0.0, static_cast<double>(clip.frame_count - 1));
  const int64_t f0 = static_cast<int64_t>(std::floor(f));
  const int64_t f1 = std::min<int64_t>(f0 + 1, clip.frame_count - 1);
  const double a = f - static_cast<double>(f0);
  for (size_t j = 0; j < joints; ++j) {
    const Transform t0 = clip.Local(f0, static_cast<int32_t>(j));
    if (a == 0.0 || f1 == f0) {
      local[j] = t0;
      continue;
    }
    const Transform t1 = clip.Local(f1, static_cast<int32_t>(j));
    Transform t;
    t.translation = (1 - a) * t0.translation + a * t1.translation;
    t.rotation = t0.rotation.slerp(a, t1.rotation).normalized();
    t.scale = (1 - a) * t0.scale + a * t1.scale;
    local[j] = t;
  }
}

bool MotionDriver::Init(const Skeleton& target, const Motion& source, const DriveOptions& options,
                        DriveReport& report, std::string& error) {
  target_ = &target;
  source_ = &source;
  report = DriveReport{};
  if (const std::string e = source.clip.Validate(source.skeleton); !e.empty()) {
    error = "motion: " + e;
    return false;
  }
  const size_t tn = static_cast<size_t>(target.joint_count());
  source_of_target_.assign(tn, -1);
  std::vector<uint8_t> source_used(static_cast<size_t>(source.skeleton.joint_count()), 0);
  for (size_t j = 0; j < tn; ++j) {
    if (auto m = source.skeleton.FindJoint(target.names[j])) {
      source_of_target_[j] = *m;
      source_used[static_cast<size_t>(*m)] = 1;
      ++report.matched;
    } else {
      report.unmatched_target.push_back(target.names[j]);
    }
  }
  for (size_t m = 0; m < source_used.size(); ++m) {
    if (!source_used[m]) report.unmatched_source.push_back(source.skeleton.names[m]);
  }
  if (report.matched == 0) {
    error = "no joint name of the motion matches the mesh skeleton";
    return false;
  }
  target_rest_model_ = RestModelTransforms(target);
  source_rest_model_ = RestModelTransforms(source.skeleton);

  // Do the rest poses agree (same local rest transforms for every matched joint)?
  bool same_rest = true;
  for (size_t j = 0; j < tn && same_rest; ++j) {
    const int32_t m = source_of_target_[j];
    if (m < 0) continue;
    const Transform& a = target.rest_local[j];
    const Transform& b = source.skeleton.rest_local[static_cast<size_t>(m)];
    const double len = std::max({1.0, a.translation.norm(), b.translation.norm()});
    if ((a.translation - b.translation).norm() > options.rest_tolerance * len ||
        std::min((a.rotation.coeffs() - b.rotation.coeffs()).norm(), (a.rotation.coeffs() + b.rotation.coeffs()).norm()) >
            options.rest_tolerance) {
      same_rest = false;
    }
    const int32_t tp = target.parents[j];
    const int32_t sp = source.skeleton.parents[static_cast<size_t>(m)];
    if ((tp < 0) != (sp < 0) || (tp >= 0 && source_of_target_[static_cast<size_t>(tp)] != sp)) same_rest = false;
  }
  mode_ = options.mode == DriveMode::kAuto ? (same_rest ? DriveMode::kDirect : DriveMode::kWorldDelta) : options.mode;
  report.mode = mode_;

  axes_ = Mat3::Identity();
  scale_ = 1.0;
  if (mode_ == DriveMode::kWorldDelta && options.fit_axes) {
    std::vector<Vec3> p, q;
    for (size_t j = 0; j < tn; ++j) {
      const int32_t m = source_of_target_[j];
      if (m < 0) continue;
      p.push_back(source_rest_model_[static_cast<size_t>(m)].topRightCorner<3, 1>());
      q.push_back(target_rest_model_[j].topRightCorner<3, 1>());
    }
    if (p.size() >= 3) {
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
      if (var_p > 0 && sv(1) > 1e-9 * sv(0) && sv(0) > 0) {
        Eigen::Vector3d d(1, 1, (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1);
        Mat3 r = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
        double angle = 0;
        const Mat3 snapped = NearestAxisPermutation(r, angle);
        if (angle < 20.0 * kDegToRad) r = snapped;
        axes_ = r;
        scale_ = (sv(0) + sv(1) + d(2) * sv(2)) / var_p;
        if (!(scale_ > 0) || !std::isfinite(scale_)) scale_ = 1.0;
        double res = 0;
        for (size_t i = 0; i < p.size(); ++i) res += (q[i] - qc - scale_ * axes_ * (p[i] - pc)).squaredNorm();
        report.axis_fit_residual = std::sqrt(res / static_cast<double>(p.size()));
      }
    }
  }
  report.axes = axes_;
  report.scale = scale_;
  return true;
}

void MotionDriver::Evaluate(double time_s, std::vector<Mat4>& model_from_joint) const {
  const Skeleton& target = *target_;
  const size_t tn = static_cast<size_t>(target.joint_count());
  SampleLocal(source_->skeleton, source_->clip, time_s, source_local_);
  model_from_joint.resize(tn);
  if (mode_ == DriveMode::kDirect) {
    target_local_.resize(tn);
    for (size_t j = 0; j < tn; ++j) {
      const int32_t m = source_of_target_[j];
      target_local_[j] = m < 0 ? target.rest_local[j] : source_local_[static_cast<size_t>(m)];
    }
    LocalToModelJob{target.parents, target_local_, model_from_joint}.Run();
    return;
  }
  source_model_.resize(source_local_.size());
  LocalToModelJob{source_->skeleton.parents, source_local_, source_model_}.Run();
  for (size_t j = 0; j < tn; ++j) {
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

}  // namespace mocap::skin
