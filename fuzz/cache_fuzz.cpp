// SPDX-License-Identifier: MIT
// Vertex caches and OBJ: the first byte picks the reader (PC2, MDD, OBJ), the rest is the file.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "mocap/formats/vertex_cache.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  using namespace mocap::formats;
  if (size == 0) return 0;
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  CacheReadOptions options;
  options.max_bytes = 16ull << 20;
  options.max_frames = 100'000;
  options.max_vertices = 1'000'000;
  switch (data[0] % 3) {
    case 0: (void)ParsePc2(bytes, "fuzz.pc2", options); break;
    case 1: (void)ParseMdd(bytes, "fuzz.mdd", options); break;
    default: (void)ParseObj(bytes, "fuzz.obj"); break;
  }
  return 0;
}
