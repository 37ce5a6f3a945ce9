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

namespace mocap::formats {
namespace {

std::string WriteRgb(const std::string& path, const std::vector<float>& texels, uint32_t width, uint32_t height,
                     bool half_pixels) try {
  if (texels.size() != static_cast<size_t>(width) * height * 3) return "texel count does not match the size";
  Imf::Header header(static_cast<int>(width), static_cast<int>(height));
  header.compression() = Imf::ZIP_COMPRESSION;
  const Imf::PixelType type = half_pixels ? Imf::HALF : Imf::FLOAT;
  const char* const names[3] = {"R", "G", "B"};
  for (const char* c : names) header.channels().insert(c, Imf::Channel(type));
  std::vector<half> halves;
  const char* base = reinterpret_cast<const char*>(texels.data());
  size_t elem = sizeof(float);
  if (half_pixels) {
    halves.assign(texels.begin(), texels.end());
    base = reinterpret_cast<const char*>(halves.data());
    elem = sizeof(half);
  }
  Imf::FrameBuffer fb;
  for (size_t c = 0; c < 3; ++c) {
    fb.insert(names[c], Imf::Slice(type, const_cast<char*>(base) + c * elem, 3 * elem, 3 * elem * width));
  }
  Imf::OutputFile file(path.c_str(), header);
  file.setFrameBuffer(fb);
  file.writePixels(static_cast<int>(height));
  return {};
} catch (const std::exception& e) {
  return std::string("OpenEXR: ") + e.what();
}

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

constexpr ExrPluginTable kTable{{kExrPluginAbi, MOCAP_PLUGIN_VERSION}, &WriteRgb, &ReadRgb};

}  // namespace
}  // namespace mocap::formats

MOCAP_PLUGIN_ENTRY(exr) { return &mocap::formats::kTable; }
