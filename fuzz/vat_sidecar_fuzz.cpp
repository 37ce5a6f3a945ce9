// SPDX-License-Identifier: MIT
// VAT sidecar JSON (the layout, content, pixel type, times and bounds of an EXR vertex cache).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "mocap/formats/vat.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  using namespace mocap::formats;
  CacheReadOptions options;
  options.max_bytes = 16ull << 20;
  VatInfo info;
  Diagnostics diagnostics;
  (void)ParseVatSidecar(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.json", options, info,
                        diagnostics);
  return 0;
}
