// SPDX-License-Identifier: MIT
// Per-format entry points behind LoadMotion/SaveMotion. Each is defined in its format's
// source file (bvh_io.cpp, asf_amc_io.cpp, gltf_io.cpp, assimp_io.cpp).
#pragma once

#include <string>

#include "mocap/formats/motion_io.h"

namespace mocap::formats::internal {

ParseResult<LoadedMotion> LoadBvhFile(const std::string& path, const LoadOptions& options);
Diagnostics SaveBvhFile(const std::string& path, const Motion& motion, const SaveOptions& options);

ParseResult<LoadedMotion> LoadAsfAmcFile(const std::string& path, const LoadOptions& options);
Diagnostics SaveAsfAmcFile(const std::string& path, const Motion& motion, const SaveOptions& options);

ParseResult<LoadedMotion> LoadGltfFile(const std::string& path, const LoadOptions& options);
Diagnostics SaveGltfFile(const std::string& path, const Motion& motion, const SaveOptions& options);

ParseResult<LoadedMotion> LoadAssimpFile(const std::string& path, const LoadOptions& options);
Diagnostics SaveAssimpFile(const std::string& path, const Motion& motion, const SaveOptions& options);

}  // namespace mocap::formats::internal
