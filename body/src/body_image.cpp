// SPDX-License-Identifier: MIT
#include "mocap/body/body_image.h"

#include <stb_image.h>
#include <stb_image_write.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <optional>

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

uint32_t BigEndian32(const unsigned char* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

// The bytes the image data of a PNG must inflate to: per row a filter byte and the row's bits
// rounded up to bytes, over the 7 passes of Adam7 when interlaced. nullopt for a colour type and
// bit depth PNG does not define.
std::optional<uint64_t> RawImageBytes(uint32_t width, uint32_t height, int depth, int colour, bool interlaced) {
  const int channels = colour == 0 ? 1 : colour == 2 ? 3 : colour == 3 ? 1 : colour == 4 ? 2 : colour == 6 ? 4 : 0;
  const bool depth_ok = colour == 0 ? (depth == 1 || depth == 2 || depth == 4 || depth == 8 || depth == 16)
                        : colour == 3 ? (depth == 1 || depth == 2 || depth == 4 || depth == 8)
                                      : (depth == 8 || depth == 16);
  if (channels == 0 || !depth_ok) return std::nullopt;
  const uint64_t bits = static_cast<uint64_t>(channels) * static_cast<uint64_t>(depth);
  const auto pass = [&](uint64_t w, uint64_t h) { return w == 0 || h == 0 ? 0 : h * (1 + (w * bits + 7) / 8); };
  if (!interlaced) return pass(width, height);
  // Adam7: pass p starts at (x0, y0) and steps (dx, dy).
  static constexpr int kPass[7][4] = {{0, 0, 8, 8}, {4, 0, 8, 8}, {0, 4, 4, 8}, {2, 0, 4, 4},
                                      {0, 2, 2, 4}, {1, 0, 2, 2}, {0, 1, 1, 2}};
  uint64_t total = 0;
  for (const auto& [x0, y0, dx, dy] : kPass) {
    total += pass((width + static_cast<uint64_t>(dx - x0 - 1)) / static_cast<uint64_t>(dx),
                  (height + static_cast<uint64_t>(dy - y0 - 1)) / static_cast<uint64_t>(dy));
  }
  return total;
}

// Checks what stb_image trusts: the chunk layout (IHDR first, every chunk inside the file, IEND
// at the end) and that the IDAT data is one zlib stream that ends and inflates to exactly the
// bytes the header implies. stb's inflater (Debian's 2022 snapshot) reads zeros past the end of
// a corrupt stream and can then grow its output without bound; zlib, given a counted output,
// cannot. An empty string when the data is sound, else the error and its byte offset in `at`.
std::string CheckPngData(std::string_view bytes, uint64_t& at) {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const uint64_t size = bytes.size();
  uint64_t offset = sizeof kPngSignature;
  std::optional<uint64_t> expected;
  uint64_t first_idat = 0, produced = 0;
  bool ended = false, seen_iend = false, seen_idat = false;
  z_stream z{};
  if (inflateInit(&z) != Z_OK) return "cannot start zlib";
  std::unique_ptr<z_stream, int (*)(z_stream*)> guard(&z, inflateEnd);
  unsigned char scratch[1 << 14];
  while (!seen_iend) {
    at = offset;
    if (size - offset < 12) return "the file ends inside a chunk header (no IEND chunk)";
    const uint64_t length = BigEndian32(p + offset);
    const std::string_view type(bytes.data() + offset + 4, 4);
    if (length > size - offset - 12) return "chunk '" + std::string(type) + "' of " + std::to_string(length) + " bytes runs past the end of the file";
    const unsigned char* data = p + offset + 8;
    if (offset == sizeof kPngSignature) {
      if (type != "IHDR" || length != 13) return "the first chunk is not a 13-byte IHDR";
      expected = RawImageBytes(BigEndian32(data), BigEndian32(data + 4), data[8], data[9], data[12] == 1);
      if (!expected || data[10] != 0 || data[11] != 0 || data[12] > 1) return "IHDR: unknown bit depth, colour type, compression, filter or interlace method";
    } else if (type == "IDAT") {
      if (!seen_idat) first_idat = offset;
      seen_idat = true;
      if (ended && length > 0) return "IDAT data after the end of the compressed image data";
      z.next_in = const_cast<unsigned char*>(data);
      z.avail_in = static_cast<uInt>(length);
      while (z.avail_in > 0 && !ended) {
        z.next_out = scratch;
        z.avail_out = sizeof scratch;
        const int rc = inflate(&z, Z_NO_FLUSH);
        produced += sizeof scratch - z.avail_out;
        if (produced > *expected) {
          at = first_idat;
          return "the image data inflates to more than the " + std::to_string(*expected) + " bytes its header implies";
        }
        if (rc == Z_STREAM_END) ended = true;
        else if (rc != Z_OK && rc != Z_BUF_ERROR) return std::string("corrupt compressed image data (zlib: ") + (z.msg ? z.msg : "error") + ")";
        else if (rc == Z_BUF_ERROR && z.avail_in > 0) return "corrupt compressed image data (zlib made no progress)";
      }
    } else if (type == "IEND") {
      seen_iend = true;
    }
    offset += 12 + length;
  }
  if (!ended || produced != *expected) {
    at = seen_idat ? first_idat : at;
    return "the compressed image data " + std::string(ended ? "inflates to " + std::to_string(produced) : "is truncated after " + std::to_string(produced)) +
           " bytes; its header implies " + std::to_string(*expected);
  }
  return {};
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
  uint64_t at = 0;
  if (const std::string error = CheckPngData(bytes, at); !error.empty()) {
    result.diagnostics.Error(DiagCode::kBodyImage, SourceLocation::Byte(file_name, at), "cannot decode the PNG: " + error);
    return result;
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
