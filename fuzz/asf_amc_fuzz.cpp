// SPDX-License-Identifier: MIT
// ASF/AMC: the input is an ASF, optionally followed by a NUL byte and an AMC for it. Parse
// both and convert to the canonical model.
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
  if (!amc.ok()) return 0;
  (void)ToCanonical(*skeleton.value, &*amc.value, FrameRate::Rational(120, 1), "fuzz.amc");
  return 0;
}
