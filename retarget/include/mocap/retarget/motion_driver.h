// SPDX-License-Identifier: MIT
// Drives a mesh's skeleton ("target") with a motion on a skeleton with the same joint NAMES
// ("source"), at arbitrary times. Two modes:
//  - kDirect: the source's local transforms are copied joint by joint (used when both rest
//    poses agree: the same skeleton, e.g. a glTF's own animation).
//  - kWorldDelta: for differing rest frames or axes (e.g. MakeHuman's BVH export is Z-up and
//    world-aligned while the mesh is Y-up), each matched joint gets the source's world
//    rotation change from its rest pose, carried through an axis change C:
//      R_target_world(t) = C * R_source_world(t) * R_source_rest^T * C^T * R_target_rest;
//    bone lengths stay the target's; a root's position moves by s * C * (source root motion).
//    C (a proper rotation) and s (length ratio) are fitted to the matched rest joint positions
//    (least squares, Umeyama); C snaps to the nearest axis permutation within 20 degrees.
// Unmatched target joints keep their rest local transform. Times outside the clip clamp to it;
// between frames translations interpolate linearly and rotations by slerp.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/conventions.h"
#include "mocap/skeleton/skeleton.h"

namespace mocap::skin {

enum class DriveMode : uint8_t { kAuto, kDirect, kWorldDelta };

struct DriveOptions {
  DriveMode mode = DriveMode::kAuto;  // auto: direct when the rest poses agree, else world delta
  bool fit_axes = true;               // world delta: fit C and s (else identity and 1)
  double rest_tolerance = 1e-6;       // relative, for "rest poses agree"
};

struct DriveReport {
  DriveMode mode = DriveMode::kAuto;  // the mode chosen
  int32_t matched = 0;
  std::vector<std::string> unmatched_target;  // target joints not in the source (kept at rest)
  std::vector<std::string> unmatched_source;  // source joints not in the target (ignored)
  Mat3 axes = Mat3::Identity();               // C
  double scale = 1.0;                         // s
  double axis_fit_residual = 0.0;             // RMS of the rest position fit, target units
  std::string Summary() const;
};

// Samples a clip's local transforms at a time (seconds).
void SampleLocal(const Skeleton& skeleton, const Clip& clip, double time_s, std::vector<Transform>& local);

class MotionDriver {
 public:
  // False (with `error` set) when no joint name matches or the inputs are invalid.
  bool Init(const Skeleton& target, const Motion& source, const DriveOptions& options, DriveReport& report,
            std::string& error);
  // model_from_joint of the target skeleton at `time_s`.
  void Evaluate(double time_s, std::vector<Mat4>& model_from_joint) const;

 private:
  const Skeleton* target_ = nullptr;
  const Motion* source_ = nullptr;
  DriveMode mode_ = DriveMode::kDirect;
  std::vector<int32_t> source_of_target_;  // -1 when unmatched
  std::vector<Mat4> target_rest_model_;
  std::vector<Mat4> source_rest_model_;
  Mat3 axes_ = Mat3::Identity();
  double scale_ = 1.0;
  mutable std::vector<Transform> source_local_;
  mutable std::vector<Transform> target_local_;
  mutable std::vector<Mat4> source_model_;
};

}  // namespace mocap::skin
