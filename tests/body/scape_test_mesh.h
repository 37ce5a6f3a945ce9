// SPDX-License-Identifier: MIT
// Synthetic SCAPE models for the body tests: a two-segment limb (an open cylinder along +y whose
// lower half follows the root joint and upper half a child joint at mid-height), built here so
// that every figure of the tests can be derived by hand.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "mocap/body/scape_model.h"

namespace mocap::body::test {

struct LimbOptions {
  int rings = 13;     // along y, from 0 to length
  int segments = 12;  // around y
  double radius = 0.1;
  double length = 1.0;
  // Rest rotations of the two joints (the mesh is given in world space, so these only change the
  // joint frames the twists and part rotations are measured in).
  Quat root_rest = Quat(Eigen::AngleAxisd(0.3, Vec3(1, 0, 0)));
  Quat child_rest = Quat(Eigen::AngleAxisd(-0.7, Vec3(0, 1, 1).normalized()));
  Vec3 root_position = Vec3(0.5, 1.0, -0.25);
};

// Joint 0 "upper" (root at root_position), joint 1 "lower" at root_position + (0, length / 2, 0).
// Part 0 "upper" (driving joint 0, regression joints 0 and 1) holds the triangles below mid-height,
// part 1 "lower" (driving joint 1, regression joint 1) the rest. Q = I, S = I.
inline ScapeModel MakeLimbModel(const LimbOptions& o = {}) {
  ScapeModel m;
  Transform root;
  root.rotation = o.root_rest;
  root.translation = o.root_position;
  Transform child;
  child.rotation = o.root_rest.conjugate() * o.child_rest;  // world rest rotation = child_rest
  child.translation = o.root_rest.conjugate() * Vec3(0, o.length / 2, 0);
  m.skeleton.AddJoint("upper", -1, root);
  m.skeleton.AddJoint("lower", 0, child);
  for (int r = 0; r < o.rings; ++r) {
    for (int s = 0; s < o.segments; ++s) {
      const double a = 2 * kPi * s / o.segments;
      const Vec3 p =
          o.root_position + Vec3(o.radius * std::cos(a), o.length * r / (o.rings - 1), o.radius * std::sin(a));
      m.template_positions.insert(m.template_positions.end(), {p.x(), p.y(), p.z()});
    }
  }
  auto vertex = [&](int r, int s) { return static_cast<uint32_t>(r * o.segments + (s % o.segments)); };
  for (int r = 0; r + 1 < o.rings; ++r) {
    const uint32_t part = (r + 0.5) < (o.rings - 1) / 2.0 ? 0u : 1u;
    for (int s = 0; s < o.segments; ++s) {
      m.triangles.insert(m.triangles.end(), {vertex(r, s), vertex(r + 1, s), vertex(r + 1, s + 1)});
      m.triangles.insert(m.triangles.end(), {vertex(r, s), vertex(r + 1, s + 1), vertex(r, s + 1)});
      m.triangle_parts.insert(m.triangle_parts.end(), {part, part});
    }
  }
  m.parts = {{"upper", 0, {0, 1}}, {"lower", 1, {1, -1}}};
  m.pose_regression = IdentityPoseRegression(m.triangle_count());
  m.shape = IdentityShapeBasis(m.triangle_count());
  return m;
}

// The rest rotations of a skeleton: the pose in which a model reproduces its template.
inline std::vector<Quat> RestRotations(const Skeleton& skeleton) {
  std::vector<Quat> out;
  for (const Transform& t : skeleton.rest_local) out.push_back(t.rotation);
  return out;
}

// Largest distance of a template vertex from the template's centroid: the scale of tolerances.
inline double TemplateExtent(const ScapeModel& m) {
  Vec3 centroid = Vec3::Zero();
  for (size_t v = 0; v < m.vertex_count(); ++v) centroid += Eigen::Map<const Vec3>(&m.template_positions[3 * v]);
  centroid /= static_cast<double>(m.vertex_count());
  double extent = 0;
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    extent = std::max(extent, (Eigen::Map<const Vec3>(&m.template_positions[3 * v]) - centroid).norm());
  }
  return extent;
}

}  // namespace mocap::body::test
