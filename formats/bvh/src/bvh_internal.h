// SPDX-License-Identifier: MIT
// Private helpers shared by the BVH library's sources.
#pragma once

#include <string>
#include <string_view>

#include "mocap/base/diagnostics.h"

namespace mocap::formats::internal {

// `where`, filed under `file` when it names no file of its own.
inline SourceLocation WithFile(SourceLocation where, std::string_view file) {
  if (where.file.empty()) where.file = std::string(file);
  return where;
}

}  // namespace mocap::formats::internal
