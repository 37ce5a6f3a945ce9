// SPDX-License-Identifier: MIT
// BVH: parse, convert to the canonical model, and write back (every accepted input must
// survive the whole path without a crash, a leak or undefined behaviour). Each input is also
// parsed lazily (BvhParseOptions::text_loaded_end, its head a size taken from the input), the
// rest copied in as asked for and filler again once told read (text that reads as rows, so that
// a read not asked for shows): the result must be the whole text's.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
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
  {
    auto fill = [](char* out, size_t offset, size_t length) {
      for (size_t i = 0; i < length; ++i) out[i] = "7 \n"[(offset + i) % 3];
    };
    std::string memory(size, '\0');
    fill(memory.data(), 0, size);
    const size_t head = size == 0 ? 0 : (size_t{data[0]} * 131 + size_t{data[size - 1]}) % size;
    if (head > 0) std::memcpy(memory.data(), data, head);
    BvhParseOptions lazy = options;
    lazy.text_loaded_end = head;
    lazy.text_needed = [&](size_t begin, size_t end) {
      end = std::min(end, size);
      if (begin < end) std::memcpy(memory.data() + begin, data + begin, end - begin);
      return true;
    };
    lazy.text_read = [&](size_t begin, size_t end) { fill(memory.data() + begin, begin, std::min(end, size) - begin); };
    const auto again = ParseBvh(memory, "fuzz.bvh", lazy);
    if (again.ok() != doc.ok() || again.diagnostics.FormatAll() != doc.diagnostics.FormatAll()) __builtin_trap();
    if (doc.ok() && (again.value->motion.size() != doc.value->motion.size() ||
                     (!doc.value->motion.empty() &&
                      std::memcmp(again.value->motion.data(), doc.value->motion.data(), doc.value->motion.size() * sizeof(double)) != 0) ||
                     WriteBvh(*again.value) != WriteBvh(*doc.value))) {
      __builtin_trap();
    }
  }
  if (!doc.ok()) return 0;
  auto motion = ToCanonical(*doc.value, "fuzz.bvh");
  if (!motion.ok()) return 0;
  BvhFromCanonicalOptions back;
  back.layout = &*doc.value;
  Diagnostics diagnostics;
  (void)WriteBvh(FromCanonical(*motion.value, back, diagnostics));
  return 0;
}
