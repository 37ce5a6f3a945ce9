// SPDX-License-Identifier: MIT
// ASF/AMC: the input is an ASF, optionally followed by a NUL byte and an AMC for it. Parse
// both and convert to the canonical model. The AMC's parse for `info` (ClipFrames::kFirst: the
// first frame alone stored) must report what the whole parse reports and keep its first frame;
// a difference traps.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_limits.h"
#include "mocap/formats/asf_amc.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  using namespace mocap::formats;
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  const size_t split = all.find('\0');
  const std::string_view asf = all.substr(0, split);
  AsfAmcParseOptions options;
  options.limits = fuzz::FuzzLimits();
  auto skeleton = ParseAsf(asf, "fuzz.asf", options);
  if (!skeleton.ok()) return 0;
  if (split == std::string_view::npos) {
    (void)ToCanonical(*skeleton.value, nullptr, FrameRate::Rational(120, 1), "fuzz.asf");
    return 0;
  }
  auto amc = ParseAmc(all.substr(split + 1), "fuzz.amc", *skeleton.value, options);
  AsfAmcParseOptions first_only = options;
  first_only.frames = ClipFrames::kFirst;
  const auto first = ParseAmc(all.substr(split + 1), "fuzz.amc", *skeleton.value, first_only);
  if (first.diagnostics.FormatAll() != amc.diagnostics.FormatAll() || first.ok() != amc.ok()) __builtin_trap();
  if (amc.ok() && (first.value->frame_count() != amc.value->frame_count() ||
                   !std::equal(first.value->values.begin(), first.value->values.end(), amc.value->values.begin()))) {
    __builtin_trap();
  }
  if (!amc.ok()) return 0;
  (void)ToCanonical(*skeleton.value, &*amc.value, FrameRate::Rational(120, 1), "fuzz.amc");
  return 0;
}
