// SPDX-License-Identifier: MIT
#include "mocap/skin/skinning_palette.h"

#include <Eigen/SVD>

#include <cmath>

namespace mocap::skin {
namespace {

template <class V4>
void FillDualQuat(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& t, V4& real, V4& dual) {
  const Eigen::Quaterniond q = rotation.normalized();
  // dual = 0.5 * (t, 0) * q (Hamilton product with a pure quaternion).
  const Eigen::Vector3d qv = q.vec();
  const double qw = q.w();
  const Eigen::Vector3d dv = 0.5 * (qw * t + t.cross(qv));
  const double dw = -0.5 * t.dot(qv);
  using S = typename V4::Scalar;
  real = V4(static_cast<S>(qv.x()), static_cast<S>(qv.y()), static_cast<S>(qv.z()), static_cast<S>(qw));
  dual = V4(static_cast<S>(dv.x()), static_cast<S>(dv.y()), static_cast<S>(dv.z()), static_cast<S>(dw));
}

}  // namespace

DualQuatf DualQuatf::FromRotationTranslation(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation) {
  DualQuatf d;
  FillDualQuat(rotation, translation, d.real, d.dual);
  return d;
}

DualQuatd DualQuatd::FromRotationTranslation(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation) {
  DualQuatd d;
  FillDualQuat(rotation, translation, d.real, d.dual);
  return d;
}

void PolarDecompose(const Mat3& a, Mat3& rotation, Mat3& stretch) {
  const Eigen::JacobiSVD<Mat3> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 u = svd.matrixU();
  const Mat3& v = svd.matrixV();
  Eigen::Vector3d sigma = svd.singularValues();
  if ((u * v.transpose()).determinant() < 0) {  // reflection: flip the smallest singular direction
    u.col(2) = -u.col(2);
    sigma(2) = -sigma(2);
  }
  rotation = u * v.transpose();
  stretch = v * sigma.asDiagonal() * v.transpose();
}

bool BuildSkinningPalette(const SkinBinding& binding, const Eigen::Matrix4d& bind_from_mesh,
                          std::span<const Mat4> model_from_joint, const PaletteOptions& options,
                          SkinningPalette& palette) {
  const size_t n = binding.joints.size();
  palette.matrices.clear();
  palette.dual_quats.clear();
  palette.scale_shear.clear();
  if (binding.inverse_bind.size() != n) return false;
  for (int32_t j : binding.joints) {
    if (j < 0 || static_cast<size_t>(j) >= model_from_joint.size()) return false;
  }
  palette.matrices.resize(n);
  if (options.dual_quats) palette.dual_quats.resize(n);
  std::vector<Eigen::Matrix4f> stretches;
  bool rigid = true;
  for (size_t k = 0; k < n; ++k) {
    const Mat4 t = model_from_joint[static_cast<size_t>(binding.joints[k])] * binding.inverse_bind[k] * bind_from_mesh;
    palette.matrices[k] = t.cast<float>();
    palette.matrices[k].row(3) << 0.f, 0.f, 0.f, 1.f;
    if (!options.dual_quats) continue;
    Mat3 r, s;
    PolarDecompose(t.topLeftCorner<3, 3>(), r, s);
    const Eigen::Vector3d translation = t.topRightCorner<3, 1>();
    palette.dual_quats[k] = DualQuatf::FromRotationTranslation(Eigen::Quaterniond(r), translation);
    if ((s - Mat3::Identity()).cwiseAbs().maxCoeff() > options.rigid_tolerance) rigid = false;
    Eigen::Matrix4f s4 = Eigen::Matrix4f::Identity();
    s4.topLeftCorner<3, 3>() = s.cast<float>();
    stretches.push_back(s4);
  }
  if (options.dual_quats && !rigid) palette.scale_shear = std::move(stretches);
  return true;
}

}  // namespace mocap::skin
