// SPDX-License-Identifier: MIT
// Per-part Procrustes of a posed mesh and the skeleton pose it implies (scape_procrustes.h).
#include "mocap/body/scape_procrustes.h"

#include <Eigen/SVD>
#include <algorithm>

namespace mocap::body {
namespace {

Vec3 Position(std::span<const double> positions, uint32_t v) {
  return Vec3(positions[3 * size_t(v)], positions[3 * size_t(v) + 1], positions[3 * size_t(v) + 2]);
}

std::vector<uint32_t> Sorted(std::vector<uint32_t> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

// The vertices of each joint's parts: those that only its parts' triangles use (a vertex on the
// triangles of two joints' parts belongs to neither: the skin blends both there), or, where fewer
// than 3 are left, every corner of its triangles; empty for a joint that drives no part.
std::vector<std::vector<uint32_t>> JointVertices(const ScapeModel& m) {
  constexpr int32_t kNone = -1, kShared = -2;
  std::vector<int32_t> joint_of_vertex(m.vertex_count(), kNone);
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    int32_t& j = joint_of_vertex[m.triangles[i]];
    const int32_t d = m.parts[m.triangle_parts[i / 3]].driving_joint;
    j = j == kNone || j == d ? d : kShared;
  }
  std::vector<std::vector<uint32_t>> own(static_cast<size_t>(m.skeleton.joint_count())), all = own;
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    const uint32_t v = m.triangles[i];
    const size_t d = static_cast<size_t>(m.parts[m.triangle_parts[i / 3]].driving_joint);
    all[d].push_back(v);
    if (joint_of_vertex[v] >= 0) own[d].push_back(v);
  }
  for (size_t d = 0; d < own.size(); ++d) {
    own[d] = Sorted(std::move(own[d]));
    if (own[d].size() < 3) own[d] = Sorted(std::move(all[d]));
  }
  return own;
}

// The proper rotation R minimising sum |R (x_i - mean x) - (y_i - mean y)|^2 over `vertices`
// (x: template, y: posed); identity for no vertices.
Mat3 Kabsch(std::span<const double> rest, std::span<const double> posed, std::span<const uint32_t> vertices) {
  if (vertices.empty()) return Mat3::Identity();
  Vec3 rest_mean = Vec3::Zero(), posed_mean = Vec3::Zero();
  for (uint32_t v : vertices) {
    rest_mean += Position(rest, v);
    posed_mean += Position(posed, v);
  }
  rest_mean /= static_cast<double>(vertices.size());
  posed_mean /= static_cast<double>(vertices.size());
  Mat3 covariance = Mat3::Zero();  // sum x_c y_c^T = U S V^T; R = V diag(1, 1, det(V U^T)) U^T
  for (uint32_t v : vertices) {
    covariance += (Position(rest, v) - rest_mean) * (Position(posed, v) - posed_mean).transpose();
  }
  const Eigen::JacobiSVD<Mat3> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 flip = Mat3::Identity();
  flip(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixV() * flip * svd.matrixU().transpose();
}

}  // namespace

std::vector<Mat3> EstimatePartRotations(const ScapeModel& model, std::span<const double> positions) {
  if (positions.size() != model.template_positions.size()) return {};
  const std::vector<std::vector<uint32_t>> vertices = JointVertices(model);
  std::vector<Mat3> rotations;
  for (const ScapePart& part : model.parts) {
    rotations.push_back(Kabsch(model.template_positions, positions, vertices[static_cast<size_t>(part.driving_joint)]));
  }
  return rotations;
}

std::vector<Quat> LocalRotationsFromParts(const ScapeModel& model, std::span<const Mat3> part_rotations) {
  if (part_rotations.size() != model.parts.size()) return {};
  const Skeleton& sk = model.skeleton;
  const size_t joints = static_cast<size_t>(sk.joint_count());
  std::vector<const Mat3*> driven(joints, nullptr);  // R_part of the joint's parts
  for (size_t p = 0; p < model.parts.size(); ++p) {
    driven[static_cast<size_t>(model.parts[p].driving_joint)] = &part_rotations[p];
  }
  std::vector<Mat3> rest_world(joints), world(joints);
  std::vector<Quat> local(joints);
  for (size_t j = 0; j < joints; ++j) {
    const Quat& rest = sk.rest_local[j].rotation;
    const int32_t parent = sk.parents[j];
    const Mat3 parent_rest = parent < 0 ? Mat3::Identity() : rest_world[static_cast<size_t>(parent)];
    const Mat3 parent_world = parent < 0 ? Mat3::Identity() : world[static_cast<size_t>(parent)];
    rest_world[j] = parent_rest * rest.normalized().toRotationMatrix();
    if (!driven[j]) {
      local[j] = rest;
      world[j] = parent_world * rest.normalized().toRotationMatrix();
      continue;
    }
    world[j] = *driven[j] * rest_world[j];
    local[j] = Quat(Mat3(parent_world.transpose() * world[j])).normalized();
    if (local[j].dot(rest) < 0) local[j].coeffs() = -local[j].coeffs();  // the rest rotation's hemisphere
    world[j] = parent_world * local[j].toRotationMatrix();  // what forward kinematics of `local` gives
  }
  return local;
}

std::vector<Quat> EstimatePoseRotations(const ScapeModel& model, std::span<const double> positions) {
  const std::vector<Mat3> parts = EstimatePartRotations(model, positions);
  if (parts.empty() && !model.parts.empty()) return {};
  return LocalRotationsFromParts(model, parts);
}

}  // namespace mocap::body
