// SPDX-License-Identifier: MIT
// OBJ sequences and OpenEXR vertex animation textures: round trips and hostile input.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <random>

#include "mocap/formats/vertex_cache.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

// A small closed mesh (tetrahedron) and a random animation of it.
skin::Mesh Tetra() {
  skin::Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  m.triangles = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  return m;
}

VertexCache RandomCache(uint32_t vertices, size_t frames, bool normals, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-2.f, 2.f);
  VertexCache c;
  c.vertex_count = vertices;
  for (size_t f = 0; f < frames; ++f) {
    c.times_s.push_back(static_cast<double>(f) / 30.0);
    for (uint32_t i = 0; i < 3 * vertices; ++i) {
      c.positions.push_back(u(rng) * 1.2345678f);
      if (normals) c.normals.push_back(u(rng));
    }
  }
  return c;
}

TEST(ObjSequence, FramePathPattern) {
  EXPECT_EQ(ObjSequenceFramePath("out/walk_####.obj", 7), "out/walk_0007.obj");
  EXPECT_EQ(ObjSequenceFramePath("walk.obj", 12), "walk_0012.obj");
  EXPECT_EQ(ObjSequenceFramePath("w##.obj", 123), "w123.obj");
  EXPECT_EQ(ObjSequenceFramePath("w##.obj", -3), "w-03.obj");
}

TEST(ObjSequence, StreamsFramesAndReadsThemBackExactly) {
  const auto dir = test::TempDir("objseq");
  const skin::Mesh mesh = Tetra();
  const VertexCache c = RandomCache(4, 6, true, 1);
  const std::string pattern = (dir / "frame_###.obj").string();
  Diagnostics d;
  ObjSequenceWriter w;
  ASSERT_TRUE(w.Open(pattern, mesh, ObjSequenceOptions{}, d));
  for (size_t f = 0; f < c.frame_count(); ++f) {
    ASSERT_TRUE(w.WriteFrame(c.Frame(f), std::span<const float>(c.normals).subspan(f * 12, 12), d)) << d.FormatAll();
  }
  auto r = ReadObjSequence(pattern, 0, 30.0, {});
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->positions, c.positions);  // shortest round-trip decimal: bit exact
  EXPECT_EQ(r.value->normals, c.normals);
  EXPECT_EQ(r.value->frame_count(), 6u);
  auto first = ReadObj(ObjSequenceFramePath(pattern, 0));
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first.value->mesh.triangles, mesh.triangles);
}

TEST(ObjReader, TriangulatesPolygonsAndTracksGroups) {
  auto r = ParseObj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\ng body\nf 1/1 2/2 3/3 4/4\ng helper\nf -4 -2 -1\n"
                    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n", "q.obj");
  ASSERT_FALSE(r.ok());  // vt referenced before it is defined: out of range
  r = ParseObj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\ng body\nf 1 2 3 4\ng helper\nf -4 -2 -1\n", "q.obj");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->mesh.triangles, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 2, 3}));
  EXPECT_EQ(r.value->polygon_count, 2u);
  ASSERT_EQ(r.value->triangle_group.size(), 3u);
  EXPECT_EQ(r.value->groups[r.value->triangle_group[0]], "body");
  EXPECT_EQ(r.value->groups[r.value->triangle_group[2]], "helper");
}

TEST(ObjReader, ReportsLineAndColumn) {
  auto r = ParseObj("v 0 0 0\nv 1 x 0\n", "bad.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.diagnostics.items()[0].where.line, 2u);
  EXPECT_EQ(r.diagnostics.items()[0].where.column, 5u);
  r = ParseObj("v 0 0 0\nf 1 2 3\n", "bad.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.diagnostics.items()[0].where.line, 2u);
}

TEST(ObjReader, SurvivesEveryTruncatedPrefix) {
  const std::string text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n";
  for (size_t n = 0; n <= text.size(); ++n) {
    auto r = ParseObj(std::string_view(text).substr(0, n), "t.obj");
    if (r.ok()) {
      EXPECT_EQ(r.value->mesh.Validate(), "");
    }
  }
}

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

}  // namespace
}  // namespace mocap::formats
