// SPDX-License-Identifier: MIT
// Private helpers shared by the BVH library's sources.
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/formats/bvh.h"

namespace mocap::formats::internal {

// `where`, filed under `file` when it names no file of its own.
inline SourceLocation WithFile(SourceLocation where, std::string_view file) {
  if (where.file.empty()) where.file = std::string(file);
  return where;
}

// Notes, per channel, the first value beyond kBvhHugeValue (its frame and value; a frame of -1:
// none yet) in motion row `frame`: what the extreme-rotation warnings are made from. The
// parser notes each row as it reads it when it keeps the first row only; the canonical mapping
// notes the stored rows otherwise.
inline void NoteHugeValues(std::span<const double> row, int64_t frame, std::vector<int64_t>& first_frame,
                           std::vector<double>& first_value) {
  for (size_t k = 0; k < row.size(); ++k) {
    if (std::abs(row[k]) > kBvhHugeValue && first_frame[k] < 0) {
      first_frame[k] = frame;
      first_value[k] = row[k];
    }
  }
}

}  // namespace mocap::formats::internal
