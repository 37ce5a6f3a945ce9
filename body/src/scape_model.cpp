// SPDX-License-Identifier: MIT
#include "mocap/body/scape_model.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <span>
#include <utility>

#include "mocap/body/scape_conventions.h"
#include "mocap/skeleton/local_to_model_job.h"

namespace mocap::body {
namespace {

using Issue = std::optional<ScapeModelIssue>;

Issue At(ScapeField field, size_t element, std::string message) {
  return ScapeModelIssue{field, element, std::move(message)};
}

// The first non-finite value of `values`, reported as `what`.
Issue FirstNonFinite(std::span<const double> values, ScapeField field, const char* what) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]))
      return At(field, i, std::string("non-finite ") + what + " value " + std::to_string(i));
  }
  return std::nullopt;
}

Issue SizeIssue(size_t size, size_t expected, ScapeField field, const char* what) {
  if (size == expected) return std::nullopt;
  return At(field, 0,
            std::string(what) + " has " + std::to_string(size) + " values, expected " + std::to_string(expected));
}

Issue MeshIssue(const ScapeModel& m) {
  if (m.template_positions.size() % 3 != 0 || m.template_positions.size() < 9) {
    return At(ScapeField::kTemplatePositions, 0,
              "template has " + std::to_string(m.template_positions.size()) +
                  " coordinates, expected 3 per vertex and at least 3 vertices");
  }
  if (Issue i = FirstNonFinite(m.template_positions, ScapeField::kTemplatePositions, "template position")) return i;
  if (m.triangles.size() % 3 != 0 || m.triangles.empty()) {
    return At(
        ScapeField::kTriangles, 0,
        "triangles hold " + std::to_string(m.triangles.size()) + " indices, expected 3 per triangle and at least one");
  }
  const size_t vertices = m.vertex_count();
  std::vector<uint8_t> used(vertices, 0);
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    const uint32_t v = m.triangles[i];
    const size_t k = i / 3;
    if (v >= vertices) {
      return At(
          ScapeField::kTriangles, i,
          "triangle " + std::to_string(k) + " uses vertex " + std::to_string(v) + " of " + std::to_string(vertices));
    }
    for (size_t c = 3 * k; c < i; ++c) {
      if (m.triangles[c] == v)
        return At(ScapeField::kTriangles, i,
                  "triangle " + std::to_string(k) + " uses vertex " + std::to_string(v) + " twice");
    }
    used[v] = 1;
  }
  for (size_t v = 0; v < vertices; ++v) {
    if (!used[v])
      return At(ScapeField::kTemplatePositions, 3 * v, "vertex " + std::to_string(v) + " lies in no triangle");
  }
  return std::nullopt;
}

Issue PartsIssue(const ScapeModel& m) {
  const int32_t joints = m.skeleton.joint_count();
  std::set<std::string> names;
  for (size_t p = 0; p < m.parts.size(); ++p) {
    const ScapePart& part = m.parts[p];
    const std::string which = "part " + std::to_string(p) + " '" + part.name + "'";
    if (part.name.empty()) return At(ScapeField::kParts, p, "part " + std::to_string(p) + " has no name");
    if (!names.insert(part.name).second) return At(ScapeField::kParts, p, which + " is named twice");
    if (part.driving_joint < 0 || part.driving_joint >= joints) {
      return At(ScapeField::kParts, p,
                which + ": driving joint " + std::to_string(part.driving_joint) + " of " + std::to_string(joints));
    }
    for (int32_t j : part.regression_joints) {
      if (j < -1 || j >= joints)
        return At(ScapeField::kParts, p,
                  which + ": regression joint " + std::to_string(j) + " of " + std::to_string(joints));
    }
    if (part.regression_joints[0] >= 0 && part.regression_joints[0] == part.regression_joints[1]) {
      return At(ScapeField::kParts, p,
                which + ": regression joint " + std::to_string(part.regression_joints[0]) + " twice");
    }
  }
  if (m.parts.empty()) return At(ScapeField::kParts, 0, "the model has no parts");
  for (size_t k = 0; k < m.triangle_parts.size(); ++k) {
    if (m.triangle_parts[k] >= m.parts.size()) {
      return At(ScapeField::kTriangleParts, k,
                "triangle " + std::to_string(k) + " belongs to part " + std::to_string(m.triangle_parts[k]) + " of " +
                    std::to_string(m.parts.size()));
    }
  }
  return std::nullopt;
}

Issue DeformationIssue(const ScapeModel& m) {
  const size_t p = m.triangle_count();
  const ScapeShapeBasis& s = m.shape;
  if (Issue i = SizeIssue(m.pose_regression.size(), kScapeCoefficientsPerTriangle * p, ScapeField::kPoseRegression,
                          "the pose regression"))
    return i;
  if (Issue i = FirstNonFinite(m.pose_regression, ScapeField::kPoseRegression, "pose regression")) return i;
  if (Issue i = SizeIssue(s.mean.size(), kScapeMatrixEntries * p, ScapeField::kShapeMean, "the shape mean")) return i;
  if (Issue i = FirstNonFinite(s.mean, ScapeField::kShapeMean, "shape mean")) return i;
  if (Issue i = SizeIssue(s.components.size(), s.component_count() * kScapeMatrixEntries * p,
                          ScapeField::kShapeComponents, "the shape components"))
    return i;
  if (Issue i = FirstNonFinite(s.components, ScapeField::kShapeComponents, "shape component")) return i;
  if (Issue i = FirstNonFinite(s.variances, ScapeField::kShapeVariances, "shape variance")) return i;
  for (size_t k = 0; k < s.variances.size(); ++k) {
    if (s.variances[k] < 0)
      return At(ScapeField::kShapeVariances, k, "shape variance " + std::to_string(k) + " is negative");
  }
  return std::nullopt;
}

}  // namespace

std::optional<ScapeModelIssue> FindScapeModelIssue(const ScapeModel& model) {
  if (std::string e = model.skeleton.Validate(); !e.empty()) return At(ScapeField::kSkeleton, 0, "skeleton: " + e);
  if (Issue i = MeshIssue(model)) return i;
  if (Issue i = SizeIssue(model.triangle_parts.size(), model.triangle_count(), ScapeField::kTriangleParts,
                          "the triangle parts"))
    return i;
  if (Issue i = PartsIssue(model)) return i;
  return DeformationIssue(model);
}

std::string ScapeModel::Validate() const {
  const Issue issue = FindScapeModelIssue(*this);
  return issue ? issue->message : std::string();
}

std::vector<double> IdentityPoseRegression(size_t triangle_count) {
  std::vector<double> a(kScapeCoefficientsPerTriangle * triangle_count, 0.0);
  for (size_t k = 0; k < triangle_count; ++k) {
    for (int diagonal : {0, 4, 8}) a[kScapeCoefficientsPerTriangle * k + kScapeTwistInputs * diagonal + 6] = 1.0;
  }
  return a;
}

ScapeShapeBasis IdentityShapeBasis(size_t triangle_count) {
  ScapeShapeBasis basis;
  basis.mean.assign(kScapeMatrixEntries * triangle_count, 0.0);
  for (size_t k = 0; k < triangle_count; ++k) {
    for (int diagonal : {0, 4, 8}) basis.mean[kScapeMatrixEntries * k + diagonal] = 1.0;
  }
  return basis;
}

namespace {

// Dominant skeleton joint of each triangle: the largest sum of its corners' weights (-1: none).
std::vector<int32_t> DominantJoints(const skin::FixedInfluences& w, std::span<const int32_t> skin_joints,
                                    std::span<const uint32_t> triangles) {
  const size_t per_vertex = static_cast<size_t>(w.influences_per_vertex);
  std::vector<int32_t> dominant(triangles.size() / 3, -1);
  std::vector<std::pair<int32_t, double>> sums;
  for (size_t k = 0; k < dominant.size(); ++k) {
    sums.clear();
    for (size_t i = 0; i < 3 * per_vertex; ++i) {
      const size_t slot = triangles[3 * k + i / per_vertex] * per_vertex + i % per_vertex;
      const int32_t joint = skin_joints[w.joints[slot]];
      auto it = std::find_if(sums.begin(), sums.end(), [&](const auto& s) { return s.first == joint; });
      if (it == sums.end())
        sums.emplace_back(joint, w.weights[slot]);
      else
        it->second += w.weights[slot];
    }
    double best = 0;
    for (const auto& [joint, sum] : sums) {
      if (sum > best || (sum == best && sum > 0 && joint < dominant[k])) {
        dominant[k] = joint;
        best = sum;
      }
    }
  }
  return dominant;
}

// Empty when the binding's rest pose is the skeleton's and its joints are in range, else why not.
std::string BindPoseIssue(const Skeleton& skeleton, const skin::SkinBinding& binding) {
  if (binding.inverse_bind.size() != binding.joints.size())
    return "the binding has " + std::to_string(binding.inverse_bind.size()) + " inverse bind matrices for " +
           std::to_string(binding.joints.size()) + " joints";
  const std::vector<Mat4> rest = RestModelTransforms(skeleton);
  double reach = 1;
  for (const Mat4& m : rest) reach = std::max(reach, 1 + m.topRightCorner<3, 1>().norm());
  for (size_t k = 0; k < binding.joints.size(); ++k) {
    const int32_t j = binding.joints[k];
    if (j < 0 || j >= skeleton.joint_count())
      return "skin joint " + std::to_string(k) + " is skeleton joint " + std::to_string(j) + " of " +
             std::to_string(skeleton.joint_count());
    if (!(binding.inverse_bind[k] * rest[static_cast<size_t>(j)]).isIdentity(1e-6 * reach)) {
      return "the bind pose of joint '" + skeleton.names[static_cast<size_t>(j)] +
             "' is not the skeleton's rest pose; skin the mesh to the rest pose first";
    }
  }
  return {};
}

}  // namespace

ParseResult<ScapeModel> RigidScapeModel(const Skeleton& skeleton, const skin::SkinnedMesh& skinned) {
  ParseResult<ScapeModel> result;
  auto fail = [&](const std::string& message) {
    result.diagnostics.Error(DiagCode::kBodyModelData, SourceLocation::File(skinned.mesh.name), message);
    return std::move(result);
  };
  if (std::string e = skeleton.Validate(); !e.empty()) return fail("skeleton: " + e);
  if (std::string e = skinned.mesh.Validate(); !e.empty()) return fail("mesh: " + e);
  if (std::string e = BindPoseIssue(skeleton, skinned.binding); !e.empty()) return fail(e);
  if (skinned.binding.influences.vertex_count() != skinned.mesh.vertex_count())
    return fail("the weights cover " + std::to_string(skinned.binding.influences.vertex_count()) + " vertices of " +
                std::to_string(skinned.mesh.vertex_count()));
  skin::WeightReport report;
  const skin::FixedInfluences weights =
      skin::ToFixed(skinned.binding.influences, 8, skinned.binding.joints.size(), report);
  if (report.size_mismatch || report.joint_out_of_range > 0)
    return fail("inconsistent skin weights: " + report.Summary());
  const std::vector<int32_t> dominant = DominantJoints(weights, skinned.binding.joints, skinned.mesh.triangles);
  ScapeModel model;
  model.skeleton = skeleton;
  model.triangles = skinned.mesh.triangles;
  std::vector<int32_t> part_of_joint(static_cast<size_t>(skeleton.joint_count()), -1);
  for (size_t k = 0; k < dominant.size(); ++k) {
    if (dominant[k] < 0) return fail("triangle " + std::to_string(k) + " has no skin weight");
    part_of_joint[static_cast<size_t>(dominant[k])] = 0;
  }
  for (int32_t j = 0; j < skeleton.joint_count(); ++j) {
    if (part_of_joint[static_cast<size_t>(j)] < 0) continue;
    part_of_joint[static_cast<size_t>(j)] = static_cast<int32_t>(model.parts.size());
    const std::vector<int32_t> children = skeleton.Children(j);
    model.parts.push_back({skeleton.names[static_cast<size_t>(j)], j, {j, children.empty() ? -1 : children[0]}});
  }
  for (int32_t joint : dominant)
    model.triangle_parts.push_back(static_cast<uint32_t>(part_of_joint[static_cast<size_t>(joint)]));
  for (size_t v = 0; v < skinned.mesh.vertex_count(); ++v) {
    const Eigen::Vector4d p(skinned.mesh.positions[3 * v], skinned.mesh.positions[3 * v + 1],
                            skinned.mesh.positions[3 * v + 2], 1.0);
    const Eigen::Vector4d bind = skinned.bind_from_mesh * p;
    model.template_positions.insert(model.template_positions.end(), {bind[0], bind[1], bind[2]});
  }
  model.pose_regression = IdentityPoseRegression(model.triangle_count());
  model.shape = IdentityShapeBasis(model.triangle_count());
  if (std::string e = model.Validate(); !e.empty()) return fail(e);
  result.value = std::move(model);
  return result;
}

std::vector<int32_t> TwistReferences(const ScapeModel& model) {
  std::vector<uint8_t> driving(static_cast<size_t>(model.skeleton.joint_count()), 0);
  for (const ScapePart& p : model.parts) driving[static_cast<size_t>(p.driving_joint)] = 1;
  return TwistReferences(model.skeleton.parents, driving);
}

}  // namespace mocap::body
