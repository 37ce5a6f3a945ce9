// SPDX-License-Identifier: MIT
// The OpenEXR module (exr_plugin.h).
#include "exr_plugin.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <half.h>

#include <exception>
#include <span>
#include <vector>

namespace mocap::formats {
namespace {

// An image being written: the file and the rows already given.
struct RgbImage {
  RgbImage(const std::string& path, const Imf::Header& header) : file(path.c_str(), header) {}
  Imf::OutputFile file;
  Imf::PixelType type = Imf::FLOAT;
  uint32_t width = 0, height = 0, rows_written = 0;
  std::vector<half> halves;  // the rows of one call, when the pixels are half
};

std::string OpenRgb(const std::string& path, uint32_t width, uint32_t height, bool half_pixels, void** image) try {
  *image = nullptr;
  Imf::Header header(static_cast<int>(width), static_cast<int>(height));
  header.compression() = Imf::ZIP_COMPRESSION;
  const Imf::PixelType type = half_pixels ? Imf::HALF : Imf::FLOAT;
  for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(type));
  auto* rgb = new RgbImage(path, header);
  rgb->type = type;
  rgb->width = width;
  rgb->height = height;
  *image = rgb;
  return {};
} catch (const std::exception& e) {
  return std::string("OpenEXR: ") + e.what();
}

std::string WriteRows(void* image, std::span<const float> texels, uint32_t rows) try {
  auto& rgb = *static_cast<RgbImage*>(image);
  if (texels.size() != static_cast<size_t>(rgb.width) * rows * 3 || rows > rgb.height - rgb.rows_written) {
    return "texel count does not match the rows left";
  }
  const char* base = reinterpret_cast<const char*>(texels.data());
  size_t elem = sizeof(float);
  if (rgb.type == Imf::HALF) {
    rgb.halves.assign(texels.begin(), texels.end());
    base = reinterpret_cast<const char*>(rgb.halves.data());
    elem = sizeof(half);
  }
  // Slices address the whole image: these rows start at row rows_written.
  const size_t row_bytes = 3 * elem * rgb.width;
  const char* origin = base - static_cast<ptrdiff_t>(rgb.rows_written * row_bytes);
  const char* const names[3] = {"R", "G", "B"};
  Imf::FrameBuffer fb;
  for (size_t c = 0; c < 3; ++c) {
    fb.insert(names[c], Imf::Slice(rgb.type, const_cast<char*>(origin) + c * elem, 3 * elem, row_bytes));
  }
  rgb.file.setFrameBuffer(fb);
  rgb.file.writePixels(static_cast<int>(rows));
  rgb.rows_written += rows;
  return {};
} catch (const std::exception& e) {
  return std::string("OpenEXR: ") + e.what();
}

void CloseRgb(void* image) { delete static_cast<RgbImage*>(image); }

std::string ReadRgb(const std::string& path, uint32_t width, uint32_t height, std::vector<float>& texels) try {
  Imf::InputFile file(path.c_str());
  const Imath::Box2i dw = file.header().dataWindow();
  const int64_t w = static_cast<int64_t>(dw.max.x) - dw.min.x + 1;
  const int64_t h = static_cast<int64_t>(dw.max.y) - dw.min.y + 1;
  if (w != width || h != height) {
    return "texture is " + std::to_string(w) + "x" + std::to_string(h) + ", sidecar says " + std::to_string(width) +
           "x" + std::to_string(height);
  }
  const char* const names[3] = {"R", "G", "B"};
  for (const char* c : names) {
    if (!file.header().channels().findChannel(c)) return std::string("texture has no channel ") + c;
  }
  texels.assign(static_cast<size_t>(w) * static_cast<size_t>(h) * 3, 0.f);
  Imf::FrameBuffer fb;
  // Slice base is relative to the data window origin.
  char* origin = reinterpret_cast<char*>(texels.data()) -
                 (static_cast<ptrdiff_t>(dw.min.y) * w + dw.min.x) * static_cast<ptrdiff_t>(3 * sizeof(float));
  for (size_t c = 0; c < 3; ++c) {
    fb.insert(names[c], Imf::Slice(Imf::FLOAT, origin + c * sizeof(float), 3 * sizeof(float),
                                   3 * sizeof(float) * static_cast<size_t>(w)));
  }
  file.setFrameBuffer(fb);
  file.readPixels(dw.min.y, dw.max.y);
  return {};
} catch (const std::exception& e) {
  return std::string("OpenEXR: ") + e.what();
}

constexpr ExrPluginTable kTable{{kExrPluginAbi, MOCAP_PLUGIN_VERSION}, &OpenRgb, &WriteRows, &CloseRgb, &ReadRgb};

}  // namespace
}  // namespace mocap::formats

MOCAP_PLUGIN_ENTRY(exr) { return &mocap::formats::kTable; }
