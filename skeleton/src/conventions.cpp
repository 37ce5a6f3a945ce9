// SPDX-License-Identifier: MIT
#include "mocap/skeleton/conventions.h"

#include <cmath>

#include <Eigen/SVD>

#include "mocap/skeleton/transform.h"

namespace mocap {

Mat4 Transform::ToMatrix() const {
  Mat4 m = Mat4::Identity();
  m.topLeftCorner<3, 3>() = rotation.toRotationMatrix() * scale.asDiagonal();
  m.topRightCorner<3, 1>() = translation;
  return m;
}

double RotationAngle(const Quat& a, const Quat& b) {
  // 2 * atan2(|vec(a^-1 b)|, |w(a^-1 b)|) is accurate for small and large angles alike.
  const Quat d = a.conjugate() * b;
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

TrsFit DecomposeTrs(const Mat4& m, double orthogonality_tolerance, Transform& out) {
  out.translation = m.topRightCorner<3, 1>();
  Mat3 r = m.topLeftCorner<3, 3>();
  Vec3 s(r.col(0).norm(), r.col(1).norm(), r.col(2).norm());
  if (r.determinant() < 0) s.x() = -s.x();
  out.scale = s;
  if (s.cwiseAbs().minCoeff() < 1e-12) {
    out.rotation = QuatIdentity();
    return TrsFit::kZeroScale;
  }
  for (int c = 0; c < 3; ++c) r.col(c) /= s[c];
  TrsFit fit = TrsFit::kExact;
  if ((r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff() > orthogonality_tolerance) {
    fit = TrsFit::kShear;
    Eigen::JacobiSVD<Mat3> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
    r = svd.matrixU() * svd.matrixV().transpose();
  }
  out.rotation = Quat(r).normalized();
  return fit;
}

}  // namespace mocap
