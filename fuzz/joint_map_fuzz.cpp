// SPDX-License-Identifier: MIT
// Joint map files: the retarget --map JSON (ParseUserMap) and the diff --map pairs.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "mocap/retarget/joint_map.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Diagnostics diagnostics;
  (void)retarget::ParseUserMap(text, "fuzz.json", diagnostics);
  (void)retarget::ParseNamePairs(text, "fuzz.json", diagnostics);
  return 0;
}
