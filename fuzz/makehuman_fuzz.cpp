// SPDX-License-Identifier: MIT
// MakeHuman: the input is base.obj, NUL, the .mhskel, NUL, the .mhw (missing parts are empty).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "mocap/formats/makehuman.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap::formats;
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  std::string_view parts[3];
  for (auto& part : parts) {
    const size_t split = rest.find('\0');
    part = rest.substr(0, split);
    rest = split == std::string_view::npos ? std::string_view() : rest.substr(split + 1);
  }
  MakeHumanTexts texts;
  texts.obj = parts[0];
  texts.skeleton = parts[1];
  texts.weights = parts[2];
  MakeHumanOptions options;
  options.include_helpers = (size & 1) != 0;
  (void)ParseMakeHuman(texts, options);
  return 0;
}
