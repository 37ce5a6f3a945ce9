// SPDX-License-Identifier: MIT
// The body commands' small files (body_files.h): what they hold when they parse, and every
// refusal with its code and location (JSON pointer, or line:col for .cons).
#include <gtest/gtest.h>

#include <string>

#include "mocap/body/body_files.h"

namespace mocap::body {
namespace {

template <class T>
std::string FirstError(const ParseResult<T>& r) {
  if (r.diagnostics.items().empty()) return "";
  const Diagnostic& d = r.diagnostics.items()[0];
  const std::string where = d.where.line ? std::to_string(d.where.line) + ":" + std::to_string(d.where.column)
                                         : d.where.json_pointer;
  return CodeTag(d.code) + " " + where + ": " + d.message;
}

TEST(BodyFiles, CoefficientsHoldShapePlacementAndPose) {
  const auto r = ParseScapeCoefficients(
      R"({"shape": [1.5, -2], "placement": {"rotation": [0, -1, 0, 1, 0, 0, 0, 0, 1], "translation": [1, 2, 3],
          "centre": [0, 0.5, 0]}, "pose": {"joints": ["root", "arm"], "rotations": [[1, 0, 0, 0], [0, 0, 0.6, 0.8]]}})",
      "c.json");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->shape, (std::vector<double>{1.5, -2}));
  ASSERT_TRUE(r.value->placement);
  EXPECT_EQ(r.value->placement->rotation(0, 1), -1);  // row-major
  EXPECT_EQ(r.value->placement->rotation(1, 0), 1);
  EXPECT_EQ(r.value->placement->translation, Vec3(1, 2, 3));
  EXPECT_EQ(r.value->placement->centre, Vec3(0, 0.5, 0));
  EXPECT_EQ(r.value->pose_joints, (std::vector<std::string>{"root", "arm"}));
  ASSERT_EQ(r.value->pose_rotations.size(), 2u);
  EXPECT_DOUBLE_EQ(r.value->pose_rotations[1].z(), 0.8);
  const auto bare = ParseScapeCoefficients(R"({"shape": []})", "c.json");
  ASSERT_TRUE(bare.ok());
  EXPECT_FALSE(bare.value->placement);
  EXPECT_TRUE(bare.value->pose_joints.empty());
}

TEST(BodyFiles, CoefficientRefusalsAreLocatedAtTheirMember) {
  const std::string place = R"("placement": {"rotation": [1, 0, 0, 0, 1, 0, 0, 0, 1], "translation": [0, 0, 0], )";
  const std::pair<std::string, std::string> cases[] = {
      {R"({"coefficients": [1]})", "BODY007 /shape: expected {\"shape\": [numbers]}"},
      {R"({"shape": [1, "2"]})", "BODY007 /shape/1: not a finite number"},
      {R"({"shape": [], "placement": [1]})", "BODY007 /placement: expected {\"rotation\", \"translation\", \"centre\"}"},
      {R"({"shape": [], )" + place.substr(0, place.size() - 2) + "}}", "BODY007 /placement/centre: missing member 'centre'"},
      {R"({"shape": [], )" + place + R"("centre": [0, 0]}})", "BODY007 /placement/centre: expected 3 numbers"},
      {R"({"shape": [], )" + place + R"("centre": [0, null, 0]}})", "BODY007 /placement/centre/1: not a finite number"},
      {R"({"shape": [], "placement": {"rotation": [2, 0, 0, 0, 1, 0, 0, 0, 1], "translation": [0, 0, 0], "centre": [0, 0, 0]}})",
       "BODY007 /placement/rotation: not a rotation matrix"},
      {R"({"shape": [], "placement": {"rotation": [-1, 0, 0, 0, 1, 0, 0, 0, 1], "translation": [0, 0, 0], "centre": [0, 0, 0]}})",
       "BODY007 /placement/rotation: not a rotation matrix"},  // a mirror
      {R"({"shape": [], "pose": {"rotations": []}})", "BODY007 /pose/joints: expected the joint names"},
      {R"({"shape": [], "pose": {"joints": ["a"], "rotations": []}})",
       "BODY007 /pose/rotations: expected one rotation [w, x, y, z] per joint (1)"},
      {R"({"shape": [], "pose": {"joints": [3], "rotations": [[1, 0, 0, 0]]}})", "BODY007 /pose/joints/0: expected a joint name"},
      {R"({"shape": [], "pose": {"joints": ["a", "b"], "rotations": [[1, 0, 0, 0], [1, 0, 0, 0.01]]}})",
       "BODY007 /pose/rotations/1: not a unit quaternion [w, x, y, z]"},
  };
  for (const auto& [text, expected] : cases) {
    const auto r = ParseScapeCoefficients(text, "c.json");
    EXPECT_FALSE(r.ok()) << text;
    EXPECT_FALSE(r.value) << text;
    EXPECT_EQ(FirstError(r), expected) << text;
  }
  // A syntax error (a number beyond a double) at its byte.
  const auto syntax = ParseScapeCoefficients(R"({"shape": [1e400]})", "c.json");
  ASSERT_FALSE(syntax.ok());
  EXPECT_TRUE(syntax.diagnostics.items()[0].where.has_byte_offset);
  EXPECT_EQ(syntax.diagnostics.items()[0].where.byte_offset, 11u);
}

TEST(BodyFiles, VertexPairsFromJsonAndCons) {
  const auto json = ParseVertexPairs(R"({"pairs": [[0, 7], [4294967295, 2]]})", "m.json");
  ASSERT_TRUE(json.ok()) << json.diagnostics.FormatAll();
  ASSERT_EQ(json.value->pairs.size(), 2u);
  EXPECT_EQ(json.value->pairs[1][0], 4294967295u);
  EXPECT_EQ(json.value->where[1].json_pointer, "/pairs/1");
  const auto cons = ParseVertexPairs("2\n0, 7\n\n  12\t3\n", "m.CONS");
  ASSERT_TRUE(cons.ok()) << cons.diagnostics.FormatAll();
  EXPECT_EQ(cons.value->pairs[1], (std::array<uint32_t, 2>{12, 3}));
  EXPECT_EQ(cons.value->where[1].line, 4u);
  EXPECT_EQ(cons.value->where[1].column, 3u);
  const std::pair<const char*, std::string> json_cases[] = {
      {R"({"pair": []})", "GEN005 : expected a member \"pairs\": [[a, b], ...]"},
      {R"({"pairs": [[1, 2, 3]]})", "GEN005 /pairs/0: expected a pair [a, b]"},
      {R"({"pairs": [[1, 2], [-1, 2]]})", "GEN005 /pairs/1/0: expected a vertex index (an integer >= 0)"},
      {R"({"pairs": [[1, 4294967296]]})", "GEN005 /pairs/0/1: expected a vertex index (an integer >= 0)"},
      {R"({"pairs": [[1, 2.5]]})", "GEN005 /pairs/0/1: expected a vertex index (an integer >= 0)"},
  };
  for (const auto& [text, expected] : json_cases) EXPECT_EQ(FirstError(ParseVertexPairs(text, "m.json")), expected) << text;
  const std::pair<const char*, std::string> cons_cases[] = {
      {"2\n0 1\n", "GEN005 2:1: the first line announces 2 pairs, the file has 1"},
      {"1\n0 x1\n", "GEN005 2:3: expected a vertex index, found 'x1'"},
      {"1\n0 1 2\n", "GEN005 2:5: unexpected '2'"},
      {"1\n0\n", "GEN005 2:2: expected 'source, target'"},
      {"1 1\n", "GEN005 1:3: unexpected '1'"},
      {"", "GEN005 1:1: the first line announces 0 pairs, the file has 0"},
  };
  for (const auto& [text, expected] : cons_cases) EXPECT_EQ(FirstError(ParseVertexPairs(text, "m.cons")), expected) << text;
}

TEST(BodyFiles, SynthManifestAndItsRefusals) {
  const auto m = ParseSynthManifest(
      R"({"makehuman": "../mh", "joints": ["root", "arm"], "poses": [{"file": "p0.obj", "rotations": [[1, 0, 0, 0],
          [0.70711, 0.70711, 0, 0]]}, {"file": "p1.obj"}]})",
      "manifest.json");
  ASSERT_TRUE(m.ok()) << m.diagnostics.FormatAll();
  EXPECT_EQ(*m.value->makehuman, "../mh");
  ASSERT_EQ(m.value->poses.size(), 2u);
  EXPECT_EQ(m.value->poses[0].rotations.size(), 2u);
  EXPECT_NEAR(m.value->poses[0].rotations[1].norm(), 1, 1e-15);  // normalized
  EXPECT_TRUE(m.value->poses[1].rotations.empty());
  EXPECT_EQ(m.value->poses[1].index, 1u);
  const std::pair<const char*, std::string> cases[] = {
      {R"({"joints": []})", "BODY008 : not a mocap scape synth manifest (JSON with /joints and /poses arrays)"},
      {R"({"makehuman": 1, "joints": [], "poses": []})", "BODY008 /makehuman: expected the MakeHuman folder's path"},
      {R"({"joints": ["a", 2], "poses": []})", "BODY008 /joints/1: expected a joint name"},
      {R"({"joints": ["a"], "poses": [{"rotations": []}]})", "BODY008 /poses/0/file: expected the pose's file name"},
      {R"({"joints": ["a"], "poses": [{"file": "p.obj", "rotations": []}]})",
       "BODY008 /poses/0/rotations: expected 1 rotations [w, x, y, z]"},
      {R"({"joints": ["a"], "poses": [{"file": "p.obj", "rotations": [[1, 0, 0]]}]})",
       "BODY008 /poses/0/rotations/0: not a unit quaternion [w, x, y, z]"},
      {R"({"joints": ["a"], "poses": [{"file": "p.obj", "rotations": [[0.99, 0, 0, 0]]}]})",
       "BODY008 /poses/0/rotations/0: not a unit quaternion [w, x, y, z]"},
  };
  for (const auto& [text, expected] : cases) {
    const auto r = ParseSynthManifest(text, "manifest.json");
    EXPECT_FALSE(r.value) << text;
    EXPECT_EQ(FirstError(r), expected) << text;
  }
}

}  // namespace
}  // namespace mocap::body
