// SPDX-License-Identifier: MIT
// MakeHuman .target morphs ("vertex dx dy dz" lines), against base.obj's 19,158 vertices.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "mocap/formats/makehuman.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap::formats;
  constexpr size_t kBaseObjVertices = 19158;
  auto target = ParseMakeHumanTarget(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.target",
                                     kBaseObjVertices);
  if (!target.ok()) return 0;
  std::vector<float> positions(3 * kBaseObjVertices, 0.0f);
  ApplyMakeHumanTarget(*target.value, 0.5, positions);
  return 0;
}
