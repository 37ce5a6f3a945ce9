// SPDX-License-Identifier: MIT
// Foot contact detection, foot skating measure and analytic two-bone IK.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "mocap/skeleton/clip.h"

namespace mocap::retarget {

// A foot joint is in contact on frame f when its height above the lowest height it reaches in
// the clip is below height_ratio * leg_length and its horizontal speed (central difference) is
// below speed_ratio * leg_length per second. Runs shorter than min_frames are dropped and
// gaps shorter than fill_frames are closed.
struct ContactOptions {
  double height_ratio = 0.1;
  double speed_ratio = 0.12;
  int min_frames = 3;
  int fill_frames = 2;
};

// Model-space positions of one joint for every frame (uses the skeleton's FK).
std::vector<Vec3> JointTrajectory(const Skeleton& skeleton, const Clip& clip, int32_t joint);

// Contact flags per frame for a trajectory.
std::vector<uint8_t> DetectContacts(std::span<const Vec3> positions, double frame_time_s, double leg_length,
                                    const ContactOptions& options);

// Mean horizontal speed of `positions` over consecutive frame pairs that are both in contact,
// divided by leg_length: leg lengths per second. 0 when no such pair exists.
double FootSkating(std::span<const Vec3> positions, std::span<const uint8_t> contacts, double frame_time_s,
                   double leg_length);

// Analytic two-bone IK. a, b, c: positions of the root (thigh), middle (shin) and end (foot)
// joints; goal: where c should go; pole: a direction the middle joint should bend towards
// when the chain is (nearly) straight. Returns model-space rotations to pre-multiply: the
// root's world rotation becomes root_delta * W_a, the middle's mid_delta * W_b. Goals out of
// reach are clamped to the reachable range (`reached` false).
struct TwoBoneIkResult {
  Quat root_delta = QuatIdentity();
  Quat mid_delta = QuatIdentity();
  bool reached = true;
};
TwoBoneIkResult SolveTwoBoneIk(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& goal, const Vec3& pole);

}  // namespace mocap::retarget
