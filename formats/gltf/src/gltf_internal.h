// SPDX-License-Identifier: MIT
// Private helpers shared by the glTF reader, sampler and writer.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/base/diagnostics.h"

namespace mocap::formats::gltf_internal {

// A byte offset in `file` (GLB framing), with the JSON pointer of the element when known.
inline SourceLocation AtByte(const std::string& file, uint64_t offset, std::string pointer = {}) {
  SourceLocation where = SourceLocation::Byte(file, offset);
  where.json_pointer = std::move(pointer);
  return where;
}

// Decodes %XX escapes. `plus_is_space` mirrors tinygltf's decoder. nullopt on a bad escape.
std::optional<std::string> PercentDecode(std::string_view uri, bool plus_is_space);

// Empty when `relative` (already decoded) is a safe path below the asset folder, else why not.
std::string RelativePathProblem(std::string_view relative);

// Empty when the URI (as written) may be resolved, else why not. data: URIs are fine.
std::string UriProblem(std::string_view uri);

// Reads `relative` below `root` without following symlinks or leaving `root`.
bool ReadFileBeneath(const std::string& root, const std::string& relative, uint64_t max_bytes,
                     std::vector<unsigned char>& out, std::string& error);

}  // namespace mocap::formats::gltf_internal
