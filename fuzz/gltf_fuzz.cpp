// SPDX-License-Identifier: MIT
// glTF / GLB from memory, no external files (data: URIs and the GLB chunk only): parse, then
// map every animation and skin into the canonical model.
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_limits.h"
#include "mocap/formats/gltf.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  using namespace mocap::formats;
  GltfReadOptions options;
  options.limits = mocap::fuzz::FuzzLimits();
  options.allow_external_files = false;
  auto asset = ParseGltf(std::span<const uint8_t>(data, size), "fuzz.glb", "", options);
  if (!asset.ok()) return 0;
  GltfCanonicalOptions canonical;
  canonical.sample_rate = mocap::FrameRate::Rational(30, 1);
  (void)ToCanonical(*asset.value, canonical);
  return 0;
}
