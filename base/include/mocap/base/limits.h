// SPDX-License-Identifier: MIT
// Resource limits shared by every reader; each breach is DiagCode::kLimitExceeded.
#pragma once

#include <cstdint>

namespace mocap {

struct Limits {
  uint32_t max_joints = 10'000;
  uint32_t max_depth = 256;
  uint64_t max_frames = 10'000'000;
  uint64_t max_values = 1ull << 28;  // frames x channels
  uint64_t max_bytes = 2ull << 30;
  uint32_t max_token_bytes = 64 * 1024;
};

}  // namespace mocap
