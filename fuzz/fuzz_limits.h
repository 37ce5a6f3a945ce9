// SPDX-License-Identifier: MIT
// Limits for the fuzz targets: small enough that no input can make a target allocate more
// than a few hundred MB (libFuzzer's default RSS limit is 2 GB), large enough for the seeds.
#pragma once

#include "mocap/base/limits.h"

namespace mocap::fuzz {

inline mocap::Limits FuzzLimits() {
  mocap::Limits l;
  l.max_joints = 512;
  l.max_depth = 128;
  l.max_frames = 100'000;
  l.max_values = 1ull << 22;
  l.max_bytes = 16ull << 20;
  l.max_token_bytes = 4096;
  return l;
}

}  // namespace mocap::fuzz
