// SPDX-License-Identifier: MIT
// Format-independent loading and saving of motions, dispatched on the file extension over the
// format libraries built in. This is what the `mocap` CLI uses; each format also has its own
// document-level API (bvh.h, asf_amc.h, gltf.h, ...).
#pragma once

#include <string>

#include "mocap/formats/motion_file.h"

namespace mocap::formats {

ParseResult<LoadedMotion> LoadMotion(const std::string& path, const LoadOptions& options);

// Writes `motion`; warnings of kind kLossy say what could not be carried over.
Diagnostics SaveMotion(const std::string& path, const Motion& motion, const SaveOptions& options);
// The same, for a caller done with `motion`'s values: a writer of fixed coordinates (glTF)
// converts it in place instead of into a copy, so that only one clip is held. Afterwards the
// motion may be in the output's coordinates; its skeleton's joints and its clip's timing stay.
Diagnostics SaveMotionInPlace(const std::string& path, Motion& motion, const SaveOptions& options);

}  // namespace mocap::formats
