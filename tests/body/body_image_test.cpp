// SPDX-License-Identifier: MIT
// Silhouette PNGs (body_image.h): every bit depth and colour type reads as "nonzero = body",
// including 16-bit values that an 8-bit reduction would lose; refusals; the mask helpers.
// The PNGs of other depths are built here from the specification (zlib for IDAT, CRC-32 per
// chunk), independently of the stb writer the library uses.
#include <gtest/gtest.h>
#include <zlib.h>

#include <string>
#include <vector>

#include "mocap/body/body_image.h"

namespace mocap::body {
namespace {

void AppendU32(std::string& out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<char>((v >> s) & 0xff));
}

void AppendChunk(std::string& out, const char* type, const std::string& data) {
  AppendU32(out, static_cast<uint32_t>(data.size()));
  const std::string body = std::string(type, 4) + data;
  out += body;
  AppendU32(out, static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()))));
}

// A PNG of `rows` (each already packed at `depth` bits per sample, filter byte 0 prepended here).
std::string MakePng(int width, int height, int depth, int colour_type, const std::vector<std::string>& rows) {
  std::string out("\x89PNG\r\n\x1a\n", 8), ihdr, raw;
  AppendU32(ihdr, static_cast<uint32_t>(width));
  AppendU32(ihdr, static_cast<uint32_t>(height));
  ihdr += {static_cast<char>(depth), static_cast<char>(colour_type), 0, 0, 0};
  AppendChunk(out, "IHDR", ihdr);
  for (const std::string& r : rows) raw += '\0' + r;
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(size, '\0');
  compress(reinterpret_cast<Bytef*>(packed.data()), &size, reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size()));
  packed.resize(size);
  AppendChunk(out, "IDAT", packed);
  AppendChunk(out, "IEND", "");
  return out;
}

std::vector<uint8_t> Pixels(const ParseResult<BodyImage>& r) { return r.ok() ? r.value->pixels : std::vector<uint8_t>{}; }

TEST(BodyImage, SixteenBitValuesBelow256AreBody) {
  // 3 x 1 gray, 16 bits: 0, 1 (0 after a reduction to 8 bits), 65535.
  const std::string png = MakePng(3, 1, 16, 0, {std::string("\0\0\0\x01\xff\xff", 6)});
  const auto r = DecodeSilhouettePng(png, "s.png");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(Pixels(r), (std::vector<uint8_t>{0, 1, 1}));
}

TEST(BodyImage, OneBitAndColourImagesReadAsNonzeroIsBody) {
  // 1-bit gray, 10 pixels: 1011000001 packed MSB first.
  const auto one = DecodeSilhouettePng(MakePng(10, 1, 1, 0, {std::string("\xb0\x40", 2)}), "a.png");
  EXPECT_EQ(Pixels(one), (std::vector<uint8_t>{1, 0, 1, 1, 0, 0, 0, 0, 0, 1}));
  // RGBA 8-bit: colour zero with opaque alpha is background, a blue pixel is body.
  const auto rgba = DecodeSilhouettePng(MakePng(2, 1, 8, 6, {std::string("\0\0\0\xff\0\0\x01\0", 8)}), "b.png");
  EXPECT_EQ(Pixels(rgba), (std::vector<uint8_t>{0, 1}));
}

TEST(BodyImage, GrayPngRoundTrips) {
  BodyImage image = BlankImage(5, 3);
  for (size_t p = 0; p < image.pixels.size(); ++p) image.pixels[p] = static_cast<uint8_t>(p % 3 == 0);
  const std::string png = EncodeGrayPng(image, 255);
  ASSERT_FALSE(png.empty());
  const auto back = DecodeSilhouettePng(png, "r.png");
  ASSERT_TRUE(back.ok()) << back.diagnostics.FormatAll();
  EXPECT_EQ(back.value->width, 5);
  EXPECT_EQ(back.value->height, 3);
  EXPECT_EQ(back.value->pixels, image.pixels);
}

TEST(BodyImage, RefusesWhatIsNotADecodablePng) {
  const auto text = DecodeSilhouettePng("P5 1 1 255 x", "a.pgm");
  ASSERT_FALSE(text.ok());
  EXPECT_EQ(text.diagnostics.items()[0].code, DiagCode::kBodyImage);
  EXPECT_EQ(text.diagnostics.items()[0].message, "not a PNG file (it must begin with the PNG signature)");
  const std::string png = MakePng(4, 4, 8, 0, std::vector<std::string>(4, std::string(4, '\x01')));
  for (size_t cut = 8; cut < png.size(); cut += 7) {
    const auto r = DecodeSilhouettePng(png.substr(0, cut), "cut.png");
    EXPECT_FALSE(r.ok()) << cut;
    if (!r.ok()) {
      EXPECT_NE(r.diagnostics.items()[0].message.find("cannot decode the PNG (stb_image: "), std::string::npos);
    }
  }
}

TEST(BodyImage, DownsampleTakesTheMajorityOfEachBlock) {
  BodyImage m = BlankImage(5, 2);  // blocks of 2: [0,2) [2,4) [4,5)
  m.pixels = {1, 1, 1, 0, 1,  //
              1, 0, 0, 0, 0};
  const BodyImage d = DownsampleMask(m, 2);
  EXPECT_EQ(d.width, 3);
  EXPECT_EQ(d.height, 1);
  EXPECT_EQ(d.pixels, (std::vector<uint8_t>{1, 0, 1}));  // 3 of 4, 1 of 4, 1 of 2
}

TEST(BodyImage, IoUCountsOverlapOverUnion) {
  BodyImage a = BlankImage(4, 1), b = BlankImage(4, 1);
  a.pixels = {1, 1, 1, 0};
  b.pixels = {0, 1, 1, 1};
  EXPECT_DOUBLE_EQ(MaskIoU(a, b), 2.0 / 4.0);
  EXPECT_DOUBLE_EQ(MaskIoU(BlankImage(4, 1), BlankImage(4, 1)), 0.0);
}

}  // namespace
}  // namespace mocap::body
