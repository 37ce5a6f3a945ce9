// SPDX-License-Identifier: MIT
// Drives a skeleton ("target", e.g. a skinned mesh's) with a motion on a skeleton with the same
// joint NAMES ("source"), at arbitrary times. Two modes:
//  - kDirect: the source's local transforms are copied joint by joint (used when both rest
//    poses agree: the same skeleton, e.g. a glTF's own animation).
//  - kWorldDelta: for differing rest frames or axes (e.g. MakeHuman's BVH export is Z-up and
//    world-aligned while the mesh is Y-up), each matched joint gets the source's world
//    rotation change from its rest pose, carried through an axis change C:
//      R_target_world(t) = C * R_source_world(t) * R_source_rest^T * C^T * R_target_rest;
//    bone lengths stay the target's; a root's position moves by s * C * (source root motion).
//    C (a proper rotation) and s (length ratio) are fitted to the matched rest joint positions
//    (least squares, Umeyama); C snaps to the nearest axis permutation within 20 degrees.
// Unmatched target joints keep their rest local transform. The source is sampled with the
// skeleton library's SampleLocalPoseOrRest (slerp rotations, linear translations; times outside
// the clip clamp to it).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/conventions.h"
#include "mocap/skeleton/skeleton.h"

namespace mocap::retarget {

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

class MotionDriver {
 public:
  // False, with an error in `diagnostics` (no location: the caller knows the files), when the
  // motion is invalid (kInvalidModel) or no joint name matches (kRetargetMapping).
  bool Init(const Skeleton& target, const Motion& source, const DriveOptions& options, DriveReport& report,
            Diagnostics& diagnostics);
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

  void FitRestAxes(DriveReport& report);
  void EvaluateWorldDelta(std::vector<Mat4>& model_from_joint) const;
};

}  // namespace mocap::retarget
