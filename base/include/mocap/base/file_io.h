// SPDX-License-Identifier: MIT
// Whole-file reads and writes that report failures as diagnostics (kIo, kLimitExceeded).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "mocap/base/diagnostics.h"

namespace mocap {

// Reads a whole file into memory; a diagnostic (kIo/kLimitExceeded) on failure.
std::optional<std::string> ReadFileBytes(const std::string& path, uint64_t max_bytes, Diagnostics& diagnostics);
// Writes `bytes` to `path` as one output of the current OutputTransaction (atomic_output.h), or
// atomically on its own when none is current; a kIo diagnostic on failure.
bool WriteFileBytes(const std::string& path, std::string_view bytes, Diagnostics& diagnostics);

}  // namespace mocap
