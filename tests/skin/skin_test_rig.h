// SPDX-License-Identifier: MIT
// Test rigs for skinning: a closed two-bone cylinder (algorithms.md 2.6), closed-mesh volume,
// and a scalar double-precision reference implementation of every skinning method.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "mocap/skeleton/conventions.h"
#include "mocap/skin/mesh.h"
#include "mocap/skin/skin_weights.h"

namespace mocap::test {

// Cylinder along +x, radius r, length 4, `rings` rings x `segments` segments plus two cap
// centres, outward-facing triangles. Bone 0 at the origin, bone 1 at x = 2 (the joint);
// w1 = smoothstep over x in [1.5, 2.5]. Weights sorted by decreasing weight, k = 2.
struct Cylinder {
  skin::Mesh mesh;
  skin::FixedInfluences weights;
  int rings = 81, segments = 64;
  double radius = 1.0;
  int joint_ring() const { return rings / 2; }
};

inline Cylinder MakeCylinder(int rings = 81, int segments = 64, double radius = 1.0) {
  Cylinder c;
  c.rings = rings;
  c.segments = segments;
  c.radius = radius;
  auto& p = c.mesh.positions;
  auto& n = c.mesh.normals;
  auto& w = c.weights;
  w.influences_per_vertex = 2;
  const auto add = [&](double x, double y, double z, double nx, double ny, double nz) {
    p.insert(p.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
    n.insert(n.end(), {static_cast<float>(nx), static_cast<float>(ny), static_cast<float>(nz)});
    const double t = std::clamp((x - 1.5) / 1.0, 0.0, 1.0);
    const double w1 = t * t * (3 - 2 * t);
    if (w1 > 0.5) {
      w.joints.insert(w.joints.end(), {1, 0});
      w.weights.insert(w.weights.end(), {static_cast<float>(w1), static_cast<float>(1 - w1)});
    } else {
      w.joints.insert(w.joints.end(), {0, 1});
      w.weights.insert(w.weights.end(), {static_cast<float>(1 - w1), static_cast<float>(w1)});
    }
  };
  for (int i = 0; i < rings; ++i) {
    const double x = 4.0 * i / (rings - 1);
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * kPi * s / segments;
      add(x, radius * std::cos(a), radius * std::sin(a), 0, std::cos(a), std::sin(a));
    }
  }
  const uint32_t cap0 = static_cast<uint32_t>(p.size() / 3);
  add(0, 0, 0, -1, 0, 0);
  const uint32_t cap1 = cap0 + 1;
  add(4, 0, 0, 1, 0, 0);
  auto& t = c.mesh.triangles;
  const auto id = [segments](int ring, int s) { return static_cast<uint32_t>(ring * segments + (s % segments)); };
  for (int i = 0; i + 1 < rings; ++i) {
    for (int s = 0; s < segments; ++s) {
      // Counter-clockwise seen from outside (checked by the positive rest volume test).
      t.insert(t.end(), {id(i, s), id(i, s + 1), id(i + 1, s)});
      t.insert(t.end(), {id(i, s + 1), id(i + 1, s + 1), id(i + 1, s)});
    }
  }
  for (int s = 0; s < segments; ++s) {
    t.insert(t.end(), {cap0, id(0, s + 1), id(0, s)});
    t.insert(t.end(), {cap1, id(rings - 1, s), id(rings - 1, s + 1)});
  }
  return c;
}

// Enclosed volume of a closed triangle mesh (divergence theorem).
inline double MeshVolume(const std::vector<float>& pos, const std::vector<uint32_t>& tri) {
  double v = 0;
  for (size_t f = 0; f + 2 < tri.size(); f += 3) {
    const Vec3 a(pos[3 * tri[f]], pos[3 * tri[f] + 1], pos[3 * tri[f] + 2]);
    const Vec3 b(pos[3 * tri[f + 1]], pos[3 * tri[f + 1] + 1], pos[3 * tri[f + 1] + 2]);
    const Vec3 c(pos[3 * tri[f + 2]], pos[3 * tri[f + 2] + 1], pos[3 * tri[f + 2] + 2]);
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

// ---- scalar double reference (independent of the float kernels' formulas) -----------------
struct RefVertex {
  Vec3 p, n;
};

inline RefVertex RefLinear(const std::vector<Mat4>& t, const uint16_t* ji, const float* jw, int k, const Vec3& p,
                           const Vec3& n) {
  Mat4 m = Mat4::Zero();
  for (int i = 0; i < k; ++i) m += static_cast<double>(jw[i]) * t[ji[i]];
  const Mat3 a = m.topLeftCorner<3, 3>();
  // Normal: cofactor matrix det(a) a^-T, so that the normal follows the transformed triangles
  // (a x b -> (Aa) x (Ab) = cof(A) (a x b)) even when a blend inverts (det < 0).
  return {a * p + m.topRightCorner<3, 1>(), (a.determinant() * a.inverse().transpose() * n).normalized()};
}

// DQS through quaternion algebra: blended (real, dual) -> rotation q and t = 2 dual q*.
inline RefVertex RefDualQuat(const std::vector<Mat4>& t, const uint16_t* ji, const float* jw, int k, const Vec3& p,
                             const Vec3& n) {
  std::vector<Quat> rot(static_cast<size_t>(k));
  std::vector<Mat3> stretch(static_cast<size_t>(k));
  std::vector<Vec3> trans(static_cast<size_t>(k));
  int pivot = 0;
  for (int i = 0; i < k; ++i) {
    const Mat3 a = t[ji[i]].topLeftCorner<3, 3>();
    const Eigen::JacobiSVD<Mat3> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Mat3 r = svd.matrixU() * svd.matrixV().transpose();
    rot[static_cast<size_t>(i)] = Quat(r);
    stretch[static_cast<size_t>(i)] = r.transpose() * a;
    trans[static_cast<size_t>(i)] = t[ji[i]].topRightCorner<3, 1>();
    if (jw[i] > jw[pivot]) pivot = i;
  }
  Eigen::Vector4d b0 = Eigen::Vector4d::Zero(), be = Eigen::Vector4d::Zero();
  Mat3 s = Mat3::Zero();
  for (int i = 0; i < k; ++i) {
    const Quat& q = rot[static_cast<size_t>(i)];
    double w = jw[i];
    s += w * stretch[static_cast<size_t>(i)];
    if (q.coeffs().dot(rot[static_cast<size_t>(pivot)].coeffs()) < 0) w = -w;
    Quat tq = QuatFromXYZW(trans[static_cast<size_t>(i)].x(), trans[static_cast<size_t>(i)].y(),
                           trans[static_cast<size_t>(i)].z(), 0);
    const Quat d = tq * q;  // 2 * dual
    b0 += w * q.coeffs();
    be += 0.5 * w * d.coeffs();
  }
  const double len = b0.norm();
  const Quat r = QuatFromXYZW(b0.x() / len, b0.y() / len, b0.z() / len, b0.w() / len);
  const Quat e = QuatFromXYZW(be.x() / len, be.y() / len, be.z() / len, be.w() / len);
  const Quat tt = e * r.conjugate();
  const Vec3 translation = 2.0 * tt.vec();
  // The real part's dual-orthogonality is not enforced by DLB; the kernel formula keeps the
  // term (a0 de - ae d0 + d0 x de), which equals (e r*).vec for the unit-normalized pair.
  const Vec3 p1 = s * p;
  const Vec3 n1 = (s.inverse().transpose() * n).normalized();
  return {r * p1 + translation, (r * n1).normalized()};
}

}  // namespace mocap::test
