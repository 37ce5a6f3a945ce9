// SPDX-License-Identifier: MIT
// 8-bit gray images of body views: silhouette masks (0 = background, 1 = body) and shaded
// previews (0-255), with PNG input and output through stb_image / stb_image_write.
//
// Reading a silhouette PNG: any bit depth (1 to 16) and colour type; a pixel is body when any of
// its colour channels is nonzero (a 16-bit channel is compared before any reduction to 8 bits;
// alpha is ignored). Refused, with kBodyImage at the file (or at byte 0): a file that is not a
// PNG (its signature), one stb cannot decode (with stb's reason), images over
// kMaxCameraPixels a side.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/body/camera.h"

namespace mocap::body {

struct BodyImage {
  int32_t width = 0, height = 0;
  std::vector<uint8_t> pixels;  // width * height, row-major from the top row

  uint8_t at(int32_t x, int32_t y) const { return pixels[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)]; }
  size_t CountNonzero() const;
};

// A width x height image of zeros.
BodyImage BlankImage(int32_t width, int32_t height);

// A silhouette (above) whose sides are within 1 to `max_side` pixels (at most kMaxCameraPixels):
// a smaller bound caps the memory a small file can make stb ask for (up to 8 bytes a pixel).
ParseResult<BodyImage> DecodeSilhouettePng(std::string_view bytes, std::string_view file_name,
                                           int32_t max_side = kMaxCameraPixels);
// Reads `path` (kIo when it cannot be read) and decodes it.
ParseResult<BodyImage> LoadSilhouettePng(const std::string& path);

// PNG bytes of `image` as 8-bit gray, each pixel times `gain` (clamped to 255: 255 shows a mask);
// empty when the image is empty or stb fails.
std::string EncodeGrayPng(const BodyImage& image, int gain = 1);
// Writes EncodeGrayPng as one all-or-nothing output; false with a kIo diagnostic.
bool WriteGrayPng(const BodyImage& image, int gain, const std::string& path, Diagnostics& diagnostics);

// The mask reduced `factor` times (factor >= 1): pixel (i, j) of the result is body when at least
// half of the pixels of block [factor i, factor (i + 1)) x [factor j, factor (j + 1)) that lie in
// the image are; the size rounds up.
BodyImage DownsampleMask(const BodyImage& mask, int32_t factor);

// Intersection over union of the nonzero pixels of two images of one size (0 when both are empty).
double MaskIoU(const BodyImage& a, const BodyImage& b);

}  // namespace mocap::body
