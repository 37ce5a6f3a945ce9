// SPDX-License-Identifier: MIT
// OBJ meshes and sequences: round trips and hostile input.
#include <gtest/gtest.h>

#include <filesystem>

#include "mesh_test_util.h"
#include "mocap/formats/vertex_cache.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

using test_util::RandomCache;

// A small closed mesh (tetrahedron).
skin::Mesh Tetra() {
  skin::Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  m.triangles = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  return m;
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
  EXPECT_EQ(r.value->triangle_line, (std::vector<uint32_t>{6, 6, 8}));  // the lines of the faces
}

TEST(ObjReader, UvSeamsArePerCornerAndWriteBack) {
  // Two triangles sharing the edge 1-2; vertex 1 has uv 2 in one and uv 4 in the other (a seam).
  const std::string text =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 0.5 0\nvt 0 1\nvt 0.75 0.25\nvt 1 1\n"
      "f 1/1 2/2 3/3\nf 2/4 4/5 3/3\n";
  const auto r = ParseObj(text, "seam.obj");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_TRUE(r.value->mesh.uvs.empty());  // no uv per vertex
  EXPECT_EQ(r.value->corner_uvs, (std::vector<float>{0, 0, 0.5f, 0, 0, 1, 0.75f, 0.25f, 1, 1, 0, 1}));
  const auto dir = test::TempDir("obj_seam");
  Diagnostics d;
  ASSERT_TRUE(WriteObj((dir / "back.obj").string(), r.value->mesh, r.value->corner_uvs, d)) << d.FormatAll();
  const std::string written = test::ReadText(dir / "back.obj");
  size_t vt_lines = 0;
  for (size_t at = written.find("\nvt "); at != std::string::npos; at = written.find("\nvt ", at + 1)) ++vt_lines;
  EXPECT_EQ(vt_lines, 5u);  // once per distinct uv
  const auto back = ReadObj((dir / "back.obj").string());
  ASSERT_TRUE(back.ok()) << back.diagnostics.FormatAll();
  EXPECT_EQ(back.value->corner_uvs, r.value->corner_uvs);
  EXPECT_EQ(back.value->mesh.triangles, r.value->mesh.triangles);
  // Corner uvs that do not match the triangles are refused.
  const std::vector<float> short_uvs(4, 0.f);
  EXPECT_FALSE(WriteObj((dir / "bad.obj").string(), r.value->mesh, short_uvs, d));
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.obj"));
  // Uvs that agree at every vertex stay per vertex; a corner without one leaves both empty.
  const auto agree = ParseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n", "a.obj");
  ASSERT_TRUE(agree.ok());
  EXPECT_EQ(agree.value->mesh.uvs.size(), 6u);
  EXPECT_TRUE(agree.value->corner_uvs.empty());
  const auto partial = ParseObj(text + "v 2 2 0\nf 2 4 5\n", "p.obj");
  ASSERT_TRUE(partial.ok());
  EXPECT_TRUE(partial.value->corner_uvs.empty());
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

}  // namespace
}  // namespace mocap::formats
