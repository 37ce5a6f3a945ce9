// SPDX-License-Identifier: MIT
// A SCAPE body model (conventions in scape_conventions.h): a template mesh split into rigid
// parts that follow joints of a skeleton, a pose model (per triangle, the regression of Q on the
// twists of two joints) and a shape model (a linear basis of the per-triangle S matrices).
//
// Invariants (FindScapeModelIssue / Validate):
//  - skeleton.Validate() passes; its rest pose (rest_local) is the template's pose.
//  - template_positions: #V x 3 finite doubles, V >= 3; every vertex lies in some triangle.
//  - triangles: #P x 3 indices < V, P >= 1, no index twice in one triangle.
//  - triangle_parts: P indices < parts.size().
//  - parts: non-empty unique names; driving_joint in [0, J); regression joints in [-1, J), the two
//    distinct unless -1.
//  - pose_regression: P x 9 x 7 finite doubles (63 per triangle, layout in scape_conventions.h).
//  - shape: mean 9P, components K x 9P, variances K (>= 0), all finite.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/skeleton/skeleton.h"
#include "mocap/skin/skinned_mesh.h"

namespace mocap::body {

struct ScapePart {
  std::string name;
  int32_t driving_joint = 0;                         // R_part follows this joint's world rotation
  std::array<int32_t, 2> regression_joints{-1, -1};  // twists feeding Q; -1 = none (twist 0)
};

struct ScapeShapeBasis {
  std::vector<double> mean;        // 9P: per triangle the 9 entries of S, row-major
  std::vector<double> components;  // K x 9P, component-major
  std::vector<double> variances;   // K: variance of each shape coefficient over the training bodies

  size_t component_count() const { return variances.size(); }
};

struct ScapeModel {
  Skeleton skeleton;                       // the joints the parts follow; rest pose = template pose
  std::vector<double> template_positions;  // #V x 3, the skeleton's units and axes
  std::vector<uint32_t> triangles;         // #P x 3 vertex indices
  std::vector<uint32_t> triangle_parts;    // #P part indices
  std::vector<ScapePart> parts;
  std::vector<double> pose_regression;  // #P x 9 x 7 (kScapeCoefficientsPerTriangle per triangle)
  ScapeShapeBasis shape;

  size_t vertex_count() const { return template_positions.size() / 3; }
  size_t triangle_count() const { return triangles.size() / 3; }
  // Empty when the invariants above hold, else the message of the first violation.
  std::string Validate() const;
};

// The twist reference of every joint of `model`'s skeleton (scape_conventions.h): its nearest
// proper ancestor that drives a part, or -1.
std::vector<int32_t> TwistReferences(const ScapeModel& model);

// Where a violation sits: the member and the element (value index) in it, so that a reader can
// locate it in its file.
enum class ScapeField : uint8_t {
  kSkeleton,
  kParts,              // element = part index
  kTemplatePositions,  // element = value index (3 v + axis)
  kTriangles,          // element = value index (3 k + corner)
  kTriangleParts,
  kPoseRegression,
  kShapeMean,
  kShapeComponents,
  kShapeVariances,
};

struct ScapeModelIssue {
  ScapeField field = ScapeField::kSkeleton;
  size_t element = 0;
  std::string message;  // lower case, names the element
};

// The first violation of the invariants, in the order they are listed above; nullopt when valid.
std::optional<ScapeModelIssue> FindScapeModelIssue(const ScapeModel& model);

// Pose regression with Q = I for every triangle (the constant coefficient of each diagonal entry
// is 1, everything else 0) and a shape basis with S = I and no components: the model of rigid
// parts only.
std::vector<double> IdentityPoseRegression(size_t triangle_count);
ScapeShapeBasis IdentityShapeBasis(size_t triangle_count);

// A model of rigid parts (Q = I, S = I) from a mesh skinned to `skeleton` in its rest pose (the
// bind pose must be the rest pose: binding.inverse_bind[k] = rest model transform^-1 within
// 1e-6 of its scale). Each triangle belongs to the part of its dominant joint (the largest sum of
// the three corners' weights; ties: the lower joint index); one part per joint that dominates a
// triangle, in joint order, named after it; regression joints: the driving joint and its first
// child (-1 for a leaf). Errors (kBodyModelData) name what is missing or inconsistent.
ParseResult<ScapeModel> RigidScapeModel(const Skeleton& skeleton, const skin::SkinnedMesh& skinned);

}  // namespace mocap::body
