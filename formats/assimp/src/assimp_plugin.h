// SPDX-License-Identifier: MIT
// The table of the loadable module mocap_assimp.so (mocap/base/plugin.h): the two calls that
// need Assimp. Private to formats/assimp: the program links the host side (assimp_host.cpp),
// which loads the module on the first import or export, so that commands that never touch
// Assimp do not load it (libassimp and draco cost 3.6 ms of every start on a 2-core VM).
#pragma once

#include <span>
#include <string>

#include "mocap/base/plugin.h"
#include "mocap/formats/assimp_io.h"

namespace mocap::formats {

inline constexpr uint32_t kAssimpPluginAbi = 1;

// ExportWithAssimp without the output transaction: `temporary` is the staged file Assimp
// writes (by name); `path` is the output named in diagnostics. The host commits it.
using ExportToStagedPathFn = Diagnostics (*)(const std::string& path, const std::string& temporary,
                                             const std::string& format_id, const Skeleton& skeleton,
                                             std::span<const Clip> clips,
                                             std::span<const skin::SkinnedMesh> skinned_meshes);

struct AssimpPluginTable {
  PluginHeader header;
  ParseResult<AssimpScene> (*import)(const std::string& path, const AssimpImportOptions& options);
  ExportToStagedPathFn export_to_staged_path;
};

}  // namespace mocap::formats
