// SPDX-License-Identifier: MIT
// Silhouette PNGs (body_image.h): every bit depth and colour type reads as "nonzero = body",
// including 16-bit values that an 8-bit reduction would lose; refusals; the mask helpers.
// The PNGs of other depths are built here from the specification (zlib for IDAT, CRC-32 per
// chunk), independently of the stb writer the library uses.
#include <gtest/gtest.h>
#include <zlib.h>

#include <filesystem>
#include <fstream>
#include <iterator>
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

// A PNG whose IDAT is `raw` (filter bytes included) compressed with zlib.
std::string MakePngRaw(int width, int height, int depth, int colour_type, bool interlaced, const std::string& raw) {
  std::string out("\x89PNG\r\n\x1a\n", 8), ihdr;
  AppendU32(ihdr, static_cast<uint32_t>(width));
  AppendU32(ihdr, static_cast<uint32_t>(height));
  ihdr += {static_cast<char>(depth), static_cast<char>(colour_type), 0, 0, static_cast<char>(interlaced ? 1 : 0)};
  AppendChunk(out, "IHDR", ihdr);
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(size, '\0');
  compress(reinterpret_cast<Bytef*>(packed.data()), &size, reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size()));
  packed.resize(size);
  AppendChunk(out, "IDAT", packed);
  AppendChunk(out, "IEND", "");
  return out;
}

// A PNG of `rows` (each already packed at `depth` bits per sample, filter byte 0 prepended here).
std::string MakePng(int width, int height, int depth, int colour_type, const std::vector<std::string>& rows) {
  std::string raw;
  for (const std::string& r : rows) raw += '\0' + r;
  return MakePngRaw(width, height, depth, colour_type, false, raw);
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
    if (!r.ok()) EXPECT_EQ(r.diagnostics.items()[0].message.rfind("cannot decode the PNG", 0), 0u);
  }
}

// The compressed data is checked with zlib before stb_image decodes it: it must be one stream
// that ends and inflates to exactly the bytes the header implies, inside chunks that fit the file.
TEST(BodyImage, CompressedDataMustInflateToWhatTheHeaderSays) {
  const auto first_error = [](const ParseResult<BodyImage>& r) { return r.ok() ? Diagnostic{} : r.diagnostics.items()[0]; };
  // Found by the fuzzer: an IDAT chunk that declares 2 GB in a 75-byte file (stb inflated on).
  const std::string hostile = [] {
    std::ifstream in(std::filesystem::path(MOCAP_TEST_DATA_DIR) / "hostile" / "png_idat_past_end.png", std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  ASSERT_EQ(hostile.size(), 75u);
  const Diagnostic runaway = first_error(DecodeSilhouettePng(hostile, "png_idat_past_end.png"));
  EXPECT_EQ(runaway.code, DiagCode::kBodyImage);
  EXPECT_TRUE(runaway.where.has_byte_offset);
  EXPECT_EQ(runaway.where.byte_offset, 33u);  // signature 8 + IHDR 25
  EXPECT_NE(runaway.message.find("runs past the end of the file"), std::string::npos) << runaway.message;

  // A zlib bomb: 16 MiB of zeros for a 4 x 4 image, refused after the first 16 KiB or so.
  const Diagnostic bomb = first_error(DecodeSilhouettePng(MakePngRaw(4, 4, 8, 0, false, std::string(16 << 20, '\0')), "b.png"));
  EXPECT_EQ(bomb.where.byte_offset, 33u);
  EXPECT_NE(bomb.message.find("inflates to more than the 20 bytes its header implies"), std::string::npos) << bomb.message;
  // Three rows of four: short.
  const Diagnostic short_data = first_error(DecodeSilhouettePng(MakePngRaw(4, 4, 8, 0, false, std::string(15, '\0')), "s.png"));
  EXPECT_NE(short_data.message.find("inflates to 15 bytes; its header implies 20"), std::string::npos) << short_data.message;
  // Not zlib at all.
  std::string garbage = MakePng(4, 4, 8, 0, std::vector<std::string>(4, std::string(4, '\x01')));
  garbage[33 + 8] = 0x12;  // the zlib header's first byte
  EXPECT_NE(first_error(DecodeSilhouettePng(garbage, "g.png")).message.find("corrupt compressed image data"), std::string::npos);
  // A bit depth PNG does not have.
  EXPECT_EQ(first_error(DecodeSilhouettePng(MakePng(4, 1, 3, 0, {std::string(2, '\0')}), "d.png")).message.rfind("cannot decode the PNG", 0), 0u);
}

// Interlaced (Adam7) images are sized pass by pass: a 3 x 3 gray image takes 15 bytes over passes
// 1, 4, 5, 6 and 7 (passes 2 and 3 hold no pixel of it). Every pixel is 1 but the centre, the
// second pixel of pass 7's only row (y = 1).
TEST(BodyImage, InterlacedImagesAreSizedPassByPass) {
  // pass 1: (0,0) | pass 4: (2,0) | pass 5: (0,2) (2,2) | pass 6: (1,0), (1,2) | pass 7: (0,1) (1,1) (2,1)
  const std::string raw("\0\x01" "\0\x01" "\0\x01\x01" "\0\x01\0\x01" "\0\x01\0\x01", 15);
  ASSERT_EQ(raw.size(), 15u);
  const auto r = DecodeSilhouettePng(MakePngRaw(3, 3, 8, 0, true, raw), "i.png");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->pixels, (std::vector<uint8_t>{1, 1, 1, 1, 0, 1, 1, 1, 1}));
  EXPECT_FALSE(DecodeSilhouettePng(MakePngRaw(3, 3, 8, 0, true, raw + std::string(1, '\0')), "j.png").ok());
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
