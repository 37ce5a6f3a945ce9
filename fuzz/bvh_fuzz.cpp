// SPDX-License-Identifier: MIT
// BVH: parse, convert to the canonical model, and write back (every accepted input must
// survive the whole path without a crash, a leak or undefined behaviour).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_limits.h"
#include "mocap/formats/bvh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  using namespace mocap::formats;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  BvhParseOptions options;
  options.limits = mocap::fuzz::FuzzLimits();
  auto doc = ParseBvh(text, "fuzz.bvh", options);
  if (!doc.ok()) return 0;
  auto motion = ToCanonical(*doc.value, "fuzz.bvh");
  if (!motion.ok()) return 0;
  BvhFromCanonicalOptions back;
  back.layout = &*doc.value;
  Diagnostics diagnostics;
  (void)WriteBvh(FromCanonical(*motion.value, back, diagnostics));
  return 0;
}
