// SPDX-License-Identifier: MIT
// OpenEXR vertex animation textures: round trips and hostile input (built with OpenEXR only).
#include <gtest/gtest.h>

#ifdef MOCAP_HAVE_OPENEXR

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <span>

#include "mesh_test_util.h"
#include "mocap/formats/vat.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

using test_util::RandomCache;

TEST(VatCache, FloatAbsoluteRoundTripIsExactAndWrapsRows) {
  const auto dir = test::TempDir("vat");
  const std::string path = (dir / "anim.exr").string();
  const VertexCache c = RandomCache(10, 3, true, 2);
  VatOptions o;
  o.max_width = 4;  // 10 vertices -> 3 rows per frame
  o.write_normals = true;
  const Diagnostics d = WriteVat(path, c, {}, o);
  ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
  VatInfo info;
  auto r = ReadVat(path, {}, &info);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(info.width, 4u);
  EXPECT_EQ(info.rows_per_frame, 3u);
  EXPECT_EQ(info.height, 9u);
  EXPECT_EQ(r.value->positions, c.positions);
  EXPECT_EQ(r.value->normals, c.normals);
  EXPECT_EQ(r.value->times_s, c.times_s);
  // Sidecar bounds enclose the data.
  ASSERT_EQ(info.bounds_min.size(), 3u);
  for (size_t i = 0; i < c.positions.size(); ++i) {
    EXPECT_LE(info.bounds_min[i % 3], c.positions[i]);
    EXPECT_GE(info.bounds_max[i % 3], c.positions[i]);
  }
}

TEST(VatCache, HalfOffsetsFromRestRoundTripWithinHalfPrecision) {
  const auto dir = test::TempDir("vath");
  const std::string path = (dir / "anim.exr").string();
  VertexCache c = RandomCache(50, 4, false, 3);
  std::vector<float> rest(c.positions.begin(), c.positions.begin() + 150);
  for (size_t i = 0; i < c.positions.size(); ++i) c.positions[i] = rest[i % 150] + 0.01f * static_cast<float>(i % 7);
  VatOptions o;
  o.half = true;
  o.offsets_from_rest = true;
  ASSERT_FALSE(WriteVat(path, c, rest, o).HasErrors());
  EXPECT_TRUE(ReadVat(path, {}).diagnostics.HasErrors());  // offsets need the rest positions
  auto r = ReadVat(path, rest);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  for (size_t i = 0; i < c.positions.size(); ++i) {
    // Offsets below 0.07: half keeps 11 bits -> error < 0.07 * 2^-11 plus the float add.
    ASSERT_NEAR(r.value->positions[i], c.positions[i], 5e-5) << i;
  }
}

TEST(VatCache, RejectsInconsistentSidecar) {
  const auto dir = test::TempDir("vatbad");
  const std::string path = (dir / "anim.exr").string();
  ASSERT_FALSE(WriteVat(path, RandomCache(5, 2, false, 4), {}, VatOptions{}).HasErrors());
  const std::string sidecar = VatSidecarPath(path);
  auto j = nlohmann::json::parse(test::ReadText(sidecar));
  j["height"] = 7;
  std::ofstream(sidecar) << j.dump();
  auto r = ReadVat(path, {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.diagnostics.items()[0].where.json_pointer, "/width");
  j["height"] = 2;
  j["vertex_count"] = 4;  // texture says 5 wide
  j["width"] = 4;
  std::ofstream(sidecar) << j.dump();
  EXPECT_FALSE(ReadVat(path, {}).ok());
  std::ofstream(path, std::ios::binary) << "not an exr";
  j["vertex_count"] = 5;
  j["width"] = 5;
  std::ofstream(sidecar) << j.dump();
  r = ReadVat(path, {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.diagnostics.items()[0].code, DiagCode::kCacheFormat);
}

// Members of the wrong type were read with nlohmann's value(), which throws: every member is now
// type-checked and refused at its pointer; times and bounds that are not finite numbers too.
TEST(VatCache, SidecarMembersOfTheWrongTypeAreRefusedAtTheirPointer) {
  const std::string good = R"({"format": "mocapkit-vat", "vertex_count": 3, "frame_count": 2, "width": 3, "height": 2,
      "rows_per_frame": 1, "content": "absolute", "pixel_type": "half", "fps": 24, "times_s": [0, 0.5],
      "bounds_min": [0, 0, 0], "bounds_max": [1, 2, 3], "normals_texture": null})";
  VatInfo info;
  Diagnostics ok;
  ASSERT_TRUE(ParseVatSidecar(good, "a.json", CacheReadOptions{}, info, ok)) << ok.FormatAll();
  EXPECT_TRUE(info.half);
  EXPECT_EQ(info.times_s, (std::vector<double>{0, 0.5}));
  EXPECT_EQ(info.bounds_max, (std::vector<double>{1, 2, 3}));
  const struct {
    const char* from;
    const char* to;
    const char* pointer;
  } cases[] = {
      {R"("content": "absolute")", R"("content": 3)", "/content"},
      {R"("pixel_type": "half")", R"("pixel_type": ["half"])", "/pixel_type"},
      {R"("pixel_type": "half")", R"("pixel_type": "double")", "/pixel_type"},
      {R"("fps": 24)", R"("fps": "24")", "/fps"},
      {R"("fps": 24)", R"("fps": -1)", "/fps"},
      {R"("times_s": [0, 0.5])", R"("times_s": [0, "x"])", "/times_s/1"},
      {R"("times_s": [0, 0.5])", R"("times_s": [0, 0.5, 1])", "/times_s"},
      {R"("bounds_max": [1, 2, 3])", R"("bounds_max": {"x": 1})", "/bounds_max"},
      {R"("normals_texture": null)", R"("normals_texture": "../n.exr")", "/normals_texture"},
      {R"("normals_texture": null)", R"("normals_texture": 7)", "/normals_texture"},
  };
  for (const auto& c : cases) {
    std::string text = good;
    text.replace(text.find(c.from), std::string(c.from).size(), c.to);
    Diagnostics d;
    VatInfo bad;
    EXPECT_FALSE(ParseVatSidecar(text, "a.json", CacheReadOptions{}, bad, d)) << c.to;
    ASSERT_TRUE(d.HasErrors()) << c.to;
    EXPECT_EQ(d.items()[0].where.json_pointer, c.pointer) << c.to << ": " << d.FormatAll();
  }
  Diagnostics syntax;
  EXPECT_FALSE(ParseVatSidecar("{\"format\": ", "a.json", CacheReadOptions{}, info, syntax));
  ASSERT_TRUE(syntax.HasErrors());
  EXPECT_TRUE(syntax.items()[0].where.has_byte_offset);
}

// The streaming writer: nothing reaches the final names before Close, Close refuses a short
// texture, and a writer given up leaves the previous files as they were.
TEST(VatCache, WriterCommitsOnlyACompleteTextureOnClose) {
  const auto dir = test::TempDir("vatstream");
  const std::string path = (dir / "anim.exr").string();
  const VertexCache c = RandomCache(10, 3, true, 5);
  VatOptions o;
  o.max_width = 4;
  o.write_normals = true;
  const auto frame = [&](const std::vector<float>& values, size_t f) {
    return std::span<const float>(values).subspan(f * 30, 30);
  };
  {
    VatWriter writer;
    Diagnostics d;
    ASSERT_TRUE(writer.Open(path, 10, 3, c.times_s, {}, o, d)) << d.FormatAll();
    for (size_t f = 0; f < 3; ++f) {
      ASSERT_TRUE(writer.WriteFrame(frame(c.positions, f), frame(c.normals, f), d)) << d.FormatAll();
      EXPECT_FALSE(std::filesystem::exists(path)) << "frame " << f;
      EXPECT_FALSE(std::filesystem::exists(VatSidecarPath(path)));
    }
    EXPECT_FALSE(writer.WriteFrame(frame(c.positions, 0), frame(c.normals, 0), d));  // a fourth frame
    ASSERT_TRUE(writer.Close(d)) << d.FormatAll();
  }
  auto r = ReadVat(path, {});
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->positions, c.positions);
  EXPECT_EQ(r.value->normals, c.normals);
  const VertexCache other = RandomCache(10, 3, true, 6);
  {
    VatWriter writer;
    Diagnostics d;
    ASSERT_TRUE(writer.Open(path, 10, 3, other.times_s, {}, o, d));
    ASSERT_TRUE(writer.WriteFrame(frame(other.positions, 0), frame(other.normals, 0), d));
    EXPECT_FALSE(writer.Close(d));  // 1 of 3 frames
    EXPECT_TRUE(d.HasErrors());
  }
  {
    VatWriter writer;
    Diagnostics d;
    ASSERT_TRUE(writer.Open(path, 10, 3, other.times_s, {}, o, d));
    ASSERT_TRUE(writer.WriteFrame(frame(other.positions, 0), frame(other.normals, 0), d));
  }  // given up
  r = ReadVat(path, {});
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->positions, c.positions);
  EXPECT_EQ(r.value->normals, c.normals);
  size_t entries = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 3u) << "temporaries left";  // anim.exr, anim.json, anim_normals.exr
}

}  // namespace
}  // namespace mocap::formats

#endif  // MOCAP_HAVE_OPENEXR
