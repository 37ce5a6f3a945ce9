// SPDX-License-Identifier: MIT
// Forward kinematics as jobs over spans (ozz style): they own nothing, Validate() checks sizes.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/skeleton.h"

namespace mocap {

// model_from_joint[j] = model_from_joint[parent(j)] * local[j]  (roots: local[j]).
struct LocalToModelJob {
  std::span<const int32_t> parents;       // joint_count, parents[j] < j
  std::span<const Transform> local;       // joint_count local transforms
  std::span<Mat4> model;                  // joint_count outputs

  bool Validate() const;
  bool Run() const;  // false (and nothing written) if !Validate()
};

// Rest pose model transforms A_j for every joint.
std::vector<Mat4> RestModelTransforms(const Skeleton& skeleton);

// The points a pose's extent is measured over: every joint origin and every end-site tip, in
// model space, for the joints `model` places (one matrix per joint). With `joints` non-empty
// (one flag per joint), only the flagged joints and the end sites of flagged joints.
std::vector<Vec3> PosePoints(const Skeleton& skeleton, std::span<const Mat4> model, std::span<const uint8_t> joints = {});

// Animated model transforms F_j for frames [first, last) of `clip`, frame-major
// (out[(f - first) * J + j]).
std::vector<Mat4> AnimatedModelTransforms(const Skeleton& skeleton, const Clip& clip, int64_t first, int64_t last);

// World positions of joints (origins) and end sites for one frame.
void FramePositions(const Skeleton& skeleton, const Clip& clip, int64_t frame, std::vector<Vec3>& joints,
                    std::vector<Vec3>& end_sites);

// Largest absolute coordinate and bounding-box diagonal over joints and end sites at the
// given frames (all frames when `frames` is empty): the "skeleton extent" used by tolerances.
struct Extent {
  double largest_abs_coordinate = 0;
  double diagonal = 0;
};
Extent MotionExtent(const Skeleton& skeleton, const Clip& clip, std::span<const int64_t> frames = {});

}  // namespace mocap
