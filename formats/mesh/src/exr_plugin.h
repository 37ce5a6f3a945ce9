// SPDX-License-Identifier: MIT
// The table of the loadable module mocap_exr.so (mocap/base/plugin.h): RGB images in OpenEXR,
// the only part of the vertex-animation textures that needs the library. Private to
// formats/mesh: cache_vat.cpp loads the module on the first texture it writes or reads, so
// that commands without textures do not load OpenEXR (2.4 ms of every start on a 2-core VM).
// Texels are RGB triples, row-major, scanline 0 at the top. OpenEXR's exceptions are caught in
// the module: each call returns "" or what went wrong.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mocap/base/plugin.h"

namespace mocap::formats {

inline constexpr uint32_t kExrPluginAbi = 1;

struct ExrPluginTable {
  PluginHeader header;
  // ZIP-compressed, in half or float pixels (the float texels rounded to half as Imath's half does).
  std::string (*write_rgb)(const std::string& path, const std::vector<float>& texels, uint32_t width, uint32_t height,
                           bool half_pixels);
  // The R, G and B channels as float; an image of another size than width x height is refused.
  std::string (*read_rgb)(const std::string& path, uint32_t width, uint32_t height, std::vector<float>& texels);
};

}  // namespace mocap::formats
