// SPDX-License-Identifier: MIT
// Numeric comparison of two motions (what `mocap diff` reports).
//
// Joints are matched by name, or through `joint_map` (name in A -> name in B), which takes
// precedence. Times: frame k of A at A's time start + k * frame_time; when B has the same
// frame time its frame k is compared directly, otherwise B is sampled at A's times (slerp,
// linear; no filtering) inside the overlap of both time ranges.
// Per matched joint:
//  - position error: |p_A - p_B| of the joint origin in world space (A's units);
//  - rotation errors: geodesic angle between world rotations, and between local rotations;
//  - virtual-vertex error (after ACL): three points at `shell_distance` along the joint's
//    local x, y and z axes, transformed by both world transforms; the largest distance.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "mocap/skeleton/clip.h"

namespace mocap {

struct DiffOptions {
  std::vector<std::pair<std::string, std::string>> joint_map;  // A name -> B name
  double shell_distance = 0;  // <= 0: 2% of A's rest-pose bounding-box diagonal
};

struct JointDiff {
  std::string name_a, name_b;
  double max_position = 0, mean_position = 0;
  double max_world_rotation_deg = 0, max_local_rotation_deg = 0;
  double max_virtual_vertex = 0;
  int64_t worst_frame = 0;  // frame of A with the largest position or rotation error
};

struct DiffReport {
  int64_t frames_compared = 0;
  bool resampled = false;                      // B sampled at A's times
  double shell_distance = 0;
  double extent = 0;                           // A's rest bounding-box diagonal
  std::vector<JointDiff> joints;               // matched joints, in A's order
  std::vector<std::string> unmatched_a, unmatched_b;
  double max_position = 0, max_world_rotation_deg = 0, max_local_rotation_deg = 0, max_virtual_vertex = 0;
  std::string worst_joint;                     // largest local rotation error (else position)
};

DiffReport DiffMotions(const Motion& a, const Motion& b, const DiffOptions& options = {});

}  // namespace mocap
