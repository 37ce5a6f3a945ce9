// SPDX-License-Identifier: MIT
// Numeric comparison of two motions (what `mocap diff` reports).
//
// Joints are matched by name, or through `joint_map` (name in A -> name in B), which takes
// precedence.
// Times: both motions are compared at the UNION of their frame times inside the overlap of the
// two time ranges (frame k of a clip at start_time_s + k * frame_time_s). Two frame times closer
// than kDiffSameTimeFraction x the smaller frame time (below) are one time (float32-rounded key
// times, a frame time written as 0.0083333 instead of 1/120): there each side uses its own
// frame exactly. At a time where a side has no frame, that side is interpolated between its two
// neighbouring frames with SampleLocalPose (slerp, linear; never filtered). The set of compared
// pairs therefore does not depend on which motion is A: DiffMotions(a, b) and DiffMotions(b, a)
// give the same errors; only the names (A's joint first), the extent and default shell (A's)
// and the frame named as worst (A's nearest frame) follow the reference.
// Per matched joint:
//  - position error: |p_A - p_B| of the joint origin in world space (A's units);
//  - rotation errors: geodesic angle between world rotations, and between local rotations, where
//    "local" is the rotation relative to the nearest matched ancestor on both sides (the
//    parent's when the hierarchies agree; the world rotation for a joint without one), so a
//    side with extra joints in between (an ASF's root above a BVH root's bone) still compares;
//  - virtual-vertex error (after ACL): three points at `shell_distance` along the joint's
//    local x, y and z axes, transformed by both world transforms; the largest distance.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "mocap/skeleton/clip.h"

namespace mocap {

// Fraction of the smaller frame time within which a frame time of A and one of B are one time.
// Float32 key times (glTF, Collada) and a frame time estimated from them stay within about 1e-6
// frames of the source's over thousands of frames, far inside it. Two files that state
// different frame times are not merged: a BVH's "Frame Time: 0.0083333" and 1/120 part by
// 3.3e-8 s a frame, 1.1e-2 frames after 2751 frames, and diff then interpolates (give an AMC,
// which has no timing, the source's exact rate with --fps).
inline constexpr double kDiffSameTimeFraction = 1e-3;

struct DiffOptions {
  std::vector<std::pair<std::string, std::string>> joint_map;  // A name -> B name
  double shell_distance = 0;  // <= 0: 2% of A's rest-pose bounding-box diagonal
};

struct JointDiff {
  std::string name_a, name_b;
  double max_position = 0, mean_position = 0;
  double max_world_rotation_deg = 0, max_local_rotation_deg = 0;
  double max_virtual_vertex = 0;
  // The compared time with the largest position + world rotation error, and A's frame
  // nearest to it (the frame itself when A has a frame there).
  double worst_time_s = 0;
  int64_t worst_frame = 0;
};

struct DiffReport {
  int64_t frames_compared = 0;                 // compared times (the union inside the overlap)
  int64_t interpolated_a = 0, interpolated_b = 0;  // of those, times where A (B) has no frame
  bool resampled = false;                      // some side was interpolated
  double overlap_start_s = 0, overlap_end_s = 0;
  double shell_distance = 0;
  double extent = 0;                           // A's rest bounding-box diagonal
  std::vector<JointDiff> joints;               // matched joints, in A's order
  std::vector<std::string> unmatched_a, unmatched_b;
  double max_position = 0, max_world_rotation_deg = 0, max_local_rotation_deg = 0, max_virtual_vertex = 0;
  std::string worst_joint;                     // largest local rotation error (else position)
};

DiffReport DiffMotions(const Motion& a, const Motion& b, const DiffOptions& options = {});

}  // namespace mocap
