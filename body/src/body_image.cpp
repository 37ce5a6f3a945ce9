// SPDX-License-Identifier: MIT
#include "mocap/body/body_image.h"

#include <stb_image.h>
#include <stb_image_write.h>

#include <algorithm>
#include <cstring>
#include <memory>

#include "mocap/base/file_io.h"
#include "mocap/body/camera.h"

namespace mocap::body {
namespace {

constexpr unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

// A pixel is body when any colour channel (alpha excluded) is nonzero.
template <class T>
void MaskFrom(const T* data, int channels, BodyImage& image) {
  const int colour = channels >= 3 ? 3 : 1;
  for (size_t p = 0; p < image.pixels.size(); ++p) {
    bool body = false;
    for (int c = 0; c < colour; ++c) body = body || data[p * static_cast<size_t>(channels) + static_cast<size_t>(c)] != 0;
    image.pixels[p] = body ? 1 : 0;
  }
}

void AppendBytes(void* context, void* data, int size) {
  static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<size_t>(size));
}

}  // namespace

size_t BodyImage::CountNonzero() const {
  return static_cast<size_t>(std::count_if(pixels.begin(), pixels.end(), [](uint8_t p) { return p != 0; }));
}

BodyImage BlankImage(int32_t width, int32_t height) {
  BodyImage image;
  image.width = width;
  image.height = height;
  image.pixels.assign(static_cast<size_t>(width) * static_cast<size_t>(height), 0);
  return image;
}

ParseResult<BodyImage> DecodeSilhouettePng(std::string_view bytes, std::string_view file_name, int32_t max_side) {
  ParseResult<BodyImage> result;
  auto fail = [&](std::string message) {
    result.diagnostics.Error(DiagCode::kBodyImage, SourceLocation::Byte(file_name, 0), std::move(message));
    return std::move(result);
  };
  if (bytes.size() < sizeof kPngSignature || std::memcmp(bytes.data(), kPngSignature, sizeof kPngSignature) != 0)
    return fail("not a PNG file (it must begin with the PNG signature)");
  if (bytes.size() > static_cast<size_t>(INT32_MAX)) return fail("the file is larger than 2 GiB");
  const auto* data = reinterpret_cast<const stbi_uc*>(bytes.data());
  const int length = static_cast<int>(bytes.size());
  int width = 0, height = 0, channels = 0;
  if (!stbi_info_from_memory(data, length, &width, &height, &channels))
    return fail(std::string("cannot decode the PNG (stb_image: ") + stbi_failure_reason() + ")");
  max_side = std::min(max_side, static_cast<int32_t>(kMaxCameraPixels));
  if (width < 1 || height < 1 || width > max_side || height > max_side) {
    return fail("image size " + std::to_string(width) + " x " + std::to_string(height) + " is not within 1 to " +
                std::to_string(max_side) + " pixels a side");
  }
  BodyImage image = BlankImage(width, height);
  if (stbi_is_16_bit_from_memory(data, length)) {
    std::unique_ptr<stbi_us, void (*)(void*)> pixels(stbi_load_16_from_memory(data, length, &width, &height, &channels, 0),
                                                     stbi_image_free);
    if (!pixels) return fail(std::string("cannot decode the PNG (stb_image: ") + stbi_failure_reason() + ")");
    MaskFrom(pixels.get(), channels, image);
  } else {
    std::unique_ptr<stbi_uc, void (*)(void*)> pixels(stbi_load_from_memory(data, length, &width, &height, &channels, 0),
                                                     stbi_image_free);
    if (!pixels) return fail(std::string("cannot decode the PNG (stb_image: ") + stbi_failure_reason() + ")");
    MaskFrom(pixels.get(), channels, image);
  }
  result.value = std::move(image);
  return result;
}

ParseResult<BodyImage> LoadSilhouettePng(const std::string& path) {
  ParseResult<BodyImage> result;
  // A PNG of 16384^2 pixels in 4 16-bit channels stays below 2 GiB (stb reads at most that).
  const std::optional<std::string> bytes = ReadFileBytes(path, 1ull << 31, result.diagnostics);
  if (!bytes) return result;
  return DecodeSilhouettePng(*bytes, path);
}

std::string EncodeGrayPng(const BodyImage& image, int gain) {
  std::string out;
  if (image.pixels.empty()) return out;
  std::vector<uint8_t> gray(image.pixels.size());
  for (size_t p = 0; p < gray.size(); ++p) gray[p] = static_cast<uint8_t>(std::min(255, image.pixels[p] * gain));
  if (!stbi_write_png_to_func(AppendBytes, &out, image.width, image.height, 1, gray.data(), image.width)) out.clear();
  return out;
}

bool WriteGrayPng(const BodyImage& image, int gain, const std::string& path, Diagnostics& diagnostics) {
  const std::string bytes = EncodeGrayPng(image, gain);
  if (bytes.empty()) {
    diagnostics.Error(DiagCode::kIo, SourceLocation::File(path), "cannot encode the image as PNG");
    return false;
  }
  return WriteFileBytes(path, bytes, diagnostics);
}

BodyImage DownsampleMask(const BodyImage& mask, int32_t factor) {
  BodyImage out = BlankImage((mask.width + factor - 1) / factor, (mask.height + factor - 1) / factor);
  for (int32_t j = 0; j < out.height; ++j) {
    for (int32_t i = 0; i < out.width; ++i) {
      int inside = 0, total = 0;
      for (int32_t y = j * factor; y < std::min(mask.height, (j + 1) * factor); ++y) {
        for (int32_t x = i * factor; x < std::min(mask.width, (i + 1) * factor); ++x) {
          inside += mask.at(x, y) != 0;
          ++total;
        }
      }
      out.pixels[static_cast<size_t>(j) * static_cast<size_t>(out.width) + static_cast<size_t>(i)] = 2 * inside >= total;
    }
  }
  return out;
}

double MaskIoU(const BodyImage& a, const BodyImage& b) {
  size_t both = 0, either = 0;
  for (size_t p = 0; p < a.pixels.size() && p < b.pixels.size(); ++p) {
    both += a.pixels[p] && b.pixels[p];
    either += a.pixels[p] || b.pixels[p];
  }
  return either ? static_cast<double>(both) / static_cast<double>(either) : 0.0;
}

}  // namespace mocap::body
