// SPDX-License-Identifier: MIT
// .scape body models (mocap::body): the input is the file.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_limits.h"
#include "mocap/body/scape_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  (void)mocap::body::ParseScapeModel(bytes, "fuzz.scape", mocap::fuzz::FuzzLimits());
  return 0;
}
