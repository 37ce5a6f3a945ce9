// SPDX-License-Identifier: MIT
// Silhouette PNGs for `mocap scape fit` (mocap::body, decoded by stb_image): the input is the file.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "mocap/body/body_image.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  // 2048 pixels a side: stb needs at most 32 MiB for any input.
  const auto image = mocap::body::DecodeSilhouettePng(bytes, "fuzz.png", 2048);
  if (image.value) {
    // What decoded is a whole mask: it encodes and decodes to the same pixels.
    const auto again = mocap::body::DecodeSilhouettePng(mocap::body::EncodeGrayPng(*image.value), "again.png");
    if (!again.value || again.value->pixels != image.value->pixels) __builtin_trap();
  }
  return 0;
}
