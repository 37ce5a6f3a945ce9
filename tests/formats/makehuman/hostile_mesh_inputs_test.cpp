// SPDX-License-Identifier: MIT
// The hostile mesh-side inputs of tests/data/hostile (written by make_hostile.py there): each
// is refused, or accepted with a warning, with its stable code at its exact location.
#include <gtest/gtest.h>

#include <string>

#include "mocap/base/file_io.h"
#include "mocap/formats/makehuman.h"
#include "mocap/formats/ply.h"
#include "mocap/formats/vertex_cache.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

std::filesystem::path Hostile(const std::string& name) { return test::OwnData() / "hostile" / name; }

struct Expected {
  std::string tag;            // CodeTag of the first error (or, when accepted, of the first warning)
  std::string file;           // the file it is located in (name only)
  uint32_t line = 0, column = 0;
  int64_t byte_offset = -1;   // -1: not a byte location
  std::string json_pointer;   // "" with neither line nor byte: the JSON root
};

void ExpectLocated(const Diagnostics& d, const Expected& e, const std::string& what) {
  ASSERT_FALSE(d.empty()) << what;
  const Diagnostic& first = d.items().front();
  EXPECT_EQ(CodeTag(first.code), e.tag) << what << ": " << d.FormatAll();
  EXPECT_EQ(std::filesystem::path(first.where.file).filename().string(), e.file) << what;
  EXPECT_EQ(first.where.line, e.line) << what << ": " << first.Format();
  EXPECT_EQ(first.where.column, e.column) << what << ": " << first.Format();
  EXPECT_EQ(first.where.has_byte_offset, e.byte_offset >= 0) << what << ": " << first.Format();
  if (e.byte_offset >= 0) {
    EXPECT_EQ(first.where.byte_offset, static_cast<uint64_t>(e.byte_offset)) << what;
  }
  EXPECT_EQ(first.where.json_pointer, e.json_pointer) << what;
}

TEST(HostileMeshInputs, ObjFilesAreRefusedAtLineAndColumn) {
  auto out_of_range = ReadObj(Hostile("obj_index_out_of_range.obj").string());
  EXPECT_FALSE(out_of_range.ok());
  ExpectLocated(out_of_range.diagnostics, {"CACHE001", "obj_index_out_of_range.obj", 4, 7, -1, ""}, "index out of range");
  // "f" at column 1, corner k at column 1 + 2k: the first corner past the limit is refused.
  auto corners = ReadObj(Hostile("obj_million_corners.obj").string());
  EXPECT_FALSE(corners.ok());
  ExpectLocated(corners.diagnostics,
                {"GEN002", "obj_million_corners.obj", 4, static_cast<uint32_t>(1 + 2 * (kMaxObjFaceCorners + 1)), -1, ""},
                "10^6 corners");
}

TEST(HostileMeshInputs, CacheHeadersDeclaringBillionsOfPointsAreRefusedAtTheCount) {
  auto pc2 = ReadPc2(Hostile("pc2_billion_points.pc2").string(), CacheReadOptions{});
  EXPECT_FALSE(pc2.ok());
  ExpectLocated(pc2.diagnostics, {"GEN002", "pc2_billion_points.pc2", 0, 0, 16, ""}, "pc2");
  auto mdd = ReadMdd(Hostile("mdd_billion_points.mdd").string(), CacheReadOptions{});
  EXPECT_FALSE(mdd.ok());
  ExpectLocated(mdd.diagnostics, {"GEN002", "mdd_billion_points.mdd", 0, 0, 4, ""}, "mdd");
}

// Header errors at line:column (the counts: "element vertex N", N at column 16 of line 3), data
// errors at the byte offset of the value (binary) or line:column (ascii). The binary files have a
// 169-byte header with faces (168 with a uint count type) and 36 bytes of vertices.
TEST(HostileMeshInputs, PlyFilesAreRefusedAtTheCountOrTheValue) {
  const struct {
    const char* file;
    Expected expected;
  } cases[] = {
      {"ply_billion_vertices.ply", {"GEN002", "ply_billion_vertices.ply", 3, 16, -1, ""}},
      {"ply_vertices_beyond_data.ply", {"CACHE001", "ply_vertices_beyond_data.ply", 3, 16, -1, ""}},
      {"ply_face_index_out_of_range.ply", {"CACHE001", "ply_face_index_out_of_range.ply", 0, 0, 169 + 36 + 1 + 8, ""}},
      {"ply_million_corners.ply", {"GEN002", "ply_million_corners.ply", 0, 0, 168 + 36, ""}},
      {"ply_coordinate_beyond_float.ply", {"CACHE001", "ply_coordinate_beyond_float.ply", 10, 3, -1, ""}},
  };
  for (const auto& c : cases) {
    auto r = ReadPly(Hostile(c.file).string());
    EXPECT_FALSE(r.ok()) << c.file;
    ExpectLocated(r.diagnostics, c.expected, c.file);
  }
}

TEST(HostileMeshInputs, MakeHumanFilesAreRefusedAtTheirJsonPointer) {
  const struct {
    const char* folder;
    Expected expected;
  } cases[] = {
      {"mh_joint_vertex_out_of_range", {"MH001", "default.mhskel", 0, 0, -1, "/joints/c/1"}},
      {"mh_bone_cycle", {"MH001", "default.mhskel", 0, 0, -1, "/bones/x/parent"}},
      {"mh_bone_own_parent", {"MH001", "default.mhskel", 0, 0, -1, "/bones/child/parent"}},
      {"mh_unknown_parent", {"MH001", "default.mhskel", 0, 0, -1, "/bones/child/parent"}},
      {"mh_unknown_head_joint", {"MH001", "default.mhskel", 0, 0, -1, "/bones/child/head"}},
      // The string that follows "a" without a comma: {"bones": {"root": {"head": "a" "tail"...,
      // located at its last byte (where the parser stopped), line 1 column 38.
      {"mh_skeleton_syntax", {"MH001", "default.mhskel", 1, 38, 37, ""}},
      {"mh_weight_vertex_out_of_range", {"SKIN001", "default_weights.mhw", 0, 0, -1, "/weights/root/1/0"}},
      // 1e999 overflows a double: nlohmann-json refuses it while parsing, at its first byte.
      {"mh_weight_not_finite", {"SKIN001", "default_weights.mhw", 1, 37, 36, ""}},
      // 1e39 is a double but no float (weights are stored as float32): refused at the value.
      {"mh_weight_beyond_float", {"SKIN001", "default_weights.mhw", 0, 0, -1, "/weights/root/1/1"}},
      {"mh_weight_nan_literal", {"SKIN001", "default_weights.mhw", 1, 37, 36, ""}},
      {"mh_weight_negative", {"SKIN001", "default_weights.mhw", 0, 0, -1, "/weights/root/1/1"}},
      {"mh_weights_sum_to_zero", {"SKIN001", "default_weights.mhw", 0, 0, -1, "/weights/root/2"}},
  };
  for (const auto& c : cases) {
    auto r = LoadMakeHuman(MakeHumanFolderPaths(Hostile(c.folder).string()), MakeHumanOptions{});
    EXPECT_FALSE(r.ok()) << c.folder;
    EXPECT_FALSE(r.value.has_value()) << c.folder;
    ExpectLocated(r.diagnostics, c.expected, c.folder);
  }
}

TEST(HostileMeshInputs, WeightsOfABoneTheSkeletonLacksAreDroppedWithALocatedWarning) {
  auto r = LoadMakeHuman(MakeHumanFolderPaths(Hostile("mh_weights_unknown_bone").string()), MakeHumanOptions{});
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.diagnostics.warning_count(), 1u) << r.diagnostics.FormatAll();
  ExpectLocated(r.diagnostics, {"SKIN001", "default_weights.mhw", 0, 0, -1, "/weights/ghost"}, "unknown bone");
  // Vertex 0 keeps only the root's weight.
  const auto& inf = r.value->skinned.binding.influences;
  EXPECT_EQ(inf.offsets[1] - inf.offsets[0], 1u);
}

TEST(HostileMeshInputs, ParseMakeHumanLocatesErrorsInTheNamesGiven) {
  MakeHumanTexts texts;
  texts.obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\ng body\nf 1 2 3\n";
  texts.skeleton = R"({"bones": {"root": {"head": "a", "tail": "b", "parent": null}}, "joints": {"a": [0], "b": [3]}})";
  texts.weights = R"({"weights": {"root": [[0, 1], [1, 1], [2, 1]]}})";
  texts.skeleton_name = "memory.mhskel";
  auto r = ParseMakeHuman(texts, MakeHumanOptions{});
  EXPECT_FALSE(r.ok());
  ExpectLocated(r.diagnostics, {"MH001", "memory.mhskel", 0, 0, -1, "/joints/b/0"}, "in memory");
  texts.skeleton = R"({"bones": {"root": {"head": "a", "tail": "b", "parent": null}}, "joints": {"a": [0], "b": [1, 2]}})";
  auto ok = ParseMakeHuman(texts, MakeHumanOptions{});
  ASSERT_TRUE(ok.ok()) << ok.diagnostics.FormatAll();
  EXPECT_EQ(ok.value->skeleton.joint_count(), 1);
  EXPECT_NEAR(ok.value->skeleton.end_sites[0].offset.x(), 0.5, 1e-12);
}

}  // namespace
}  // namespace mocap::formats
