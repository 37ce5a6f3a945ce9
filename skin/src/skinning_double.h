// SPDX-License-Identifier: MIT
// The double-precision skinning entry point of the scalar kernels (private).
#pragma once

#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "mocap/skin/skinning_jobs.h"

namespace mocap::skin::internal {

// Double-precision LBS, or rigid skinning when `rigid_joints` (#V) is non-empty, single-threaded
// over the scalar kernel templates of skinning_jobs.cpp (what Skinner runs for
// double_precision). False when the streams or indices do not fit.
bool SkinLinearDouble(std::span<const Eigen::Matrix4d> palette, const SkinningInfluences& influences,
                      std::span<const uint16_t> rigid_joints, const SkinningStreams& streams);

}  // namespace mocap::skin::internal
