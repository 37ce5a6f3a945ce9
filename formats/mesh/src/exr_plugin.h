// SPDX-License-Identifier: MIT
// The table of the loadable module mocap_exr.so (mocap/base/plugin.h): RGB images in OpenEXR,
// the only part of the vertex-animation textures that needs the library. Private to
// formats/mesh: cache_vat.cpp loads the module on the first texture it writes or reads, so
// that commands without textures do not load OpenEXR (2.4 ms of every start on a 2-core VM).
// Texels are RGB triples, row-major, scanline 0 at the top. OpenEXR's exceptions are caught in
// the module: each call returns "" or what went wrong.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mocap/base/plugin.h"

namespace mocap::formats {

inline constexpr uint32_t kExrPluginAbi = 2;

struct ExrPluginTable {
  PluginHeader header;
  // Starts a ZIP-compressed image of width x height in half or float pixels, written by rows
  // from the top (increasing y): *image is the open file, or null with the error returned.
  // OpenEXR keeps one compressed line buffer (16 rows for ZIP) and the chunk offsets, so the
  // memory does not grow with the height.
  std::string (*open_rgb)(const std::string& path, uint32_t width, uint32_t height, bool half_pixels, void** image);
  // The next `rows` rows: rows x width texels (the float texels rounded to half as Imath's
  // half does).
  std::string (*write_rows)(void* image, std::span<const float> texels, uint32_t rows);
  // Closes the file (OpenEXR writes its chunk offsets then) and frees `image`; null is ignored.
  void (*close_rgb)(void* image);
  // The R, G and B channels as float; an image of another size than width x height is refused.
  std::string (*read_rgb)(const std::string& path, uint32_t width, uint32_t height, std::vector<float>& texels);
};

}  // namespace mocap::formats
