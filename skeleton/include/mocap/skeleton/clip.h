// SPDX-License-Identifier: MIT
// Clip: a uniformly sampled motion for one Skeleton.
//
// Layout is frame-major: value (frame f, joint j) lives at [f * joint_count + j].
//  - rotations: always frame_count * joint_count unit quaternions (local, parent_from_joint).
//  - translations: always frame_count * joint_count; for joints with translation_animated[j]
//    false every frame equals the skeleton's rest translation.
//  - scales: empty (all 1) or frame_count * joint_count.
// Frame f is at time start_time_s + f * frame_time_s.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mocap/skeleton/conventions.h"
#include "mocap/skeleton/frame_rate.h"
#include "mocap/skeleton/skeleton.h"
#include "mocap/skeleton/transform.h"

namespace mocap {

struct Clip {
  std::string name;
  int32_t joint_count = 0;
  int64_t frame_count = 0;
  double frame_time_s = 0.0;  // exactly as given by the source
  FrameRate rate;             // detected from frame_time_s (and its text when known)
  double start_time_s = 0.0;

  std::vector<Quat> rotations;
  std::vector<Vec3> translations;
  std::vector<Vec3> scales;
  std::vector<uint8_t> translation_animated;  // joint_count flags

  // Allocates all tracks at rest (rotations/translations from `skeleton.rest_local`).
  static Clip AtRest(const Skeleton& skeleton, int64_t frame_count, double frame_time_s);
  // The same tracks sized (in huge pages) and not written: for a reader that writes every
  // rotation and translation itself, once. translation_animated is all 0.
  static Clip Sized(const Skeleton& skeleton, int64_t frame_count, double frame_time_s);

  size_t index(int64_t frame, int32_t joint) const {
    return static_cast<size_t>(frame) * static_cast<size_t>(joint_count) + static_cast<size_t>(joint);
  }
  double duration_s() const { return frame_count > 0 ? static_cast<double>(frame_count - 1) * frame_time_s : 0.0; }
  bool has_scales() const { return !scales.empty(); }
  Transform Local(int64_t frame, int32_t joint) const;

  // Flips quaternions so that consecutive frames of each joint have dot >= 0.
  void MakeHemisphereContinuous();
  // Keeps frames [first, last) only.
  void KeepFrames(int64_t first, int64_t last);

  // Empty string when consistent with `skeleton`, else a message.
  std::string Validate(const Skeleton& skeleton) const;
};

// A skeleton with one clip: what a motion file holds after canonical conversion.
struct Motion {
  Skeleton skeleton;
  Clip clip;
};

}  // namespace mocap
