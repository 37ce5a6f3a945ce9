// SPDX-License-Identifier: MIT
// Automatic skin weights for a mesh without weights, from distances to bone segments of a
// skeleton in its bind pose.
//  - Bone segments: joint j owns one segment from its origin to each child's origin and to
//    each of its end sites; a joint with neither owns the point at its origin.
//  - Rigid: each vertex gets the joint of the nearest segment (k = 1).
//  - Smooth: the k nearest JOINTS (distance = nearest of the joint's segments), weights
//    w_i proportional to 1 / max(d_i, eps)^power, normalized (convex).
// The result refers to skeleton joints directly; `BindToSkeleton` makes the matching binding
// (skin joint k = skeleton joint k, inverse bind = inverse of the bind model transforms).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "mocap/skeleton/conventions.h"
#include "mocap/skeleton/skeleton.h"
#include "mocap/skin/mesh.h"
#include "mocap/skin/skin_weights.h"
#include "mocap/skin/skinned_mesh.h"

namespace mocap::skin {

struct BoneSegment {
  int32_t joint = -1;
  Vec3 a = Vec3::Zero();  // segment start (joint origin), bind space
  Vec3 b = Vec3::Zero();  // segment end (== a for a point)
};

// Segments of every joint at the given model transforms (usually the rest/bind pose).
std::vector<BoneSegment> BoneSegments(const Skeleton& skeleton, std::span<const Mat4> model_from_joint);

// Distance from p to segment [a, b].
double DistanceToSegment(const Vec3& p, const Vec3& a, const Vec3& b);

struct AutoWeightOptions {
  int influences = 4;        // k for smooth weights, 1..8
  double power = 2.0;        // inverse-distance exponent
  double epsilon = 1e-6;     // distance floor (file units)
  int thread_count = 1;      // as the skinning jobs
};

FixedInfluences AutoRigidWeights(const Mesh& mesh, std::span<const BoneSegment> segments);
FixedInfluences AutoSmoothWeights(const Mesh& mesh, std::span<const BoneSegment> segments,
                                  const AutoWeightOptions& options);

// Binding for weights that index skeleton joints directly, with the bind pose given by
// `bind_model_from_joint` (one per joint; usually RestModelTransforms(skeleton)).
SkinBinding BindToSkeleton(const Skeleton& skeleton, std::span<const Mat4> bind_model_from_joint,
                           const FixedInfluences& weights);

}  // namespace mocap::skin
