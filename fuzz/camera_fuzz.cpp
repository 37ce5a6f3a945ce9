// SPDX-License-Identifier: MIT
// Camera JSON for `mocap scape fit|render` (mocap::body): the input is the file.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "mocap/body/camera.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto parsed = mocap::body::ParseCamera(text, "fuzz.json");
  if (parsed.value) {
    // A camera that parsed is usable: its text parses again, and projecting does not trap.
    const auto again = mocap::body::ParseCamera(mocap::body::CameraJsonText(*parsed.value), "again.json");
    if (!again.value) __builtin_trap();
    (void)parsed.value->Depth(mocap::Vec3(0.5, -1.0, 2.0));
    (void)parsed.value->Scaled(0.25);
  }
  return 0;
}
