// SPDX-License-Identifier: MIT
#include "mocap/formats/makehuman.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "mocap/skeleton/local_to_model_job.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

std::string Folder() { return (test::SharedData() / "body_models" / "makehuman").string(); }

TEST(MakeHumanImport, LoadsDefaultSkeletonAndWeights) {
  MOCAP_REQUIRE_SHARED();
  auto r = LoadMakeHuman(MakeHumanFolderPaths(Folder()), MakeHumanOptions{});
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  const MakeHumanBody& body = *r.value;
  EXPECT_EQ(body.skeleton.joint_count(), 163);
  EXPECT_EQ(body.skeleton.Validate(), "");
  EXPECT_EQ(body.skeleton.names[0], "root");
  EXPECT_DOUBLE_EQ(body.skeleton.coords.meters_per_unit, 0.1);
  EXPECT_EQ(body.skeleton.coords.unit_origin, Origin::kDeclared);
  EXPECT_EQ(body.obj_vertex_count, 19158u);
  // The body group alone: fewer vertices than the OBJ, all of them weighted.
  EXPECT_LT(body.skinned.mesh.vertex_count(), body.obj_vertex_count);
  EXPECT_GT(body.skinned.mesh.vertex_count(), 13000u);
  EXPECT_EQ(body.skinned.mesh.Validate(), "");
  EXPECT_EQ(body.skinned.mesh.normals.size(), body.skinned.mesh.positions.size());
  EXPECT_EQ(body.weight_report.vertices_without_weights, 0u) << body.weight_report.Summary();
  EXPECT_EQ(body.weight_report.non_finite_or_negative, 0u);
  std::printf("makehuman: %zu of %zu vertices kept, max %u influences, weights: %s, %zu bones without weights\n",
              body.skinned.mesh.vertex_count(), body.obj_vertex_count, body.max_influences,
              body.weight_report.Summary().c_str(), body.bones_without_weights.size());
  // Weight sums as stored: the .mhw rounds weights to 3 decimals and drops tiny ones, so sums
  // are near 1 but not exact (ToFixed renormalizes them and counts it).
  const auto& inf = body.skinned.binding.influences;
  double worst = 0;
  for (size_t v = 0; v + 1 < inf.offsets.size(); ++v) {
    double s = 0;
    for (uint32_t i = inf.offsets[v]; i < inf.offsets[v + 1]; ++i) s += inf.weights[i];
    worst = std::max(worst, std::abs(s - 1));
  }
  std::printf("makehuman: largest |weight sum - 1| as stored = %.3g\n", worst);
  EXPECT_LT(worst, 0.1);
  EXPECT_GT(body.weight_report.vertices_renormalized, 0u);
  // Bind = rest: inverse bind times rest model is the identity.
  const auto rest = RestModelTransforms(body.skeleton);
  for (size_t j = 0; j < rest.size(); ++j) {
    EXPECT_LT((body.skinned.binding.inverse_bind[j] * rest[j] - Mat4::Identity()).norm(), 1e-12);
  }
  // Head is above the root, the left wrist is at +x.
  const auto head = body.skeleton.FindJoint("head");
  const auto wrist = body.skeleton.FindJoint("wrist.L");
  ASSERT_TRUE(head && wrist);
  EXPECT_GT(rest[static_cast<size_t>(*head)](1, 3), rest[0](1, 3) + 5.0);
  EXPECT_GT(rest[static_cast<size_t>(*wrist)](0, 3), 3.0);
}

TEST(MakeHumanImport, IncludeHelpersKeepsEveryVertex) {
  MOCAP_REQUIRE_SHARED();
  MakeHumanOptions o;
  o.include_helpers = true;
  auto r = LoadMakeHuman(MakeHumanFolderPaths(Folder()), o);
  ASSERT_TRUE(r.value.has_value()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->skinned.mesh.vertex_count(), 19158u);
  EXPECT_EQ(r.value->source_vertex.back(), 19157u);
  // The default weights also cover the helper geometry.
  EXPECT_EQ(r.value->weight_report.vertices_without_weights, 0u);
  EXPECT_GT(r.value->skinned.mesh.triangle_count(), 2 * 13378u);
}

TEST(MakeHumanImport, ReportsBadJointVertexWithJsonPointer) {
  MOCAP_REQUIRE_SHARED();
  const auto dir = test::TempDir("mh_bad");
  {
    std::ofstream(dir / "base.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\ng body\nf 1 2 3\n";
    std::ofstream(dir / "default.mhskel")
        << R"({"bones": {"root": {"head": "a", "tail": "b", "parent": null}}, "joints": {"a": [0], "b": [7]}})";
    std::ofstream(dir / "default_weights.mhw") << R"({"weights": {"root": [[0, 1.0], [1, 1.0], [2, 1.0]]}})";
  }
  auto r = LoadMakeHuman(MakeHumanFolderPaths(dir.string()), MakeHumanOptions{});
  ASSERT_FALSE(r.ok());
  ASSERT_FALSE(r.diagnostics.items().empty());
  EXPECT_EQ(r.diagnostics.items()[0].where.json_pointer, "/joints/b/0");
}

TEST(MakeHumanImport, ReportsVerticesWithoutWeights) {
  const auto dir = test::TempDir("mh_gap");
  {
    std::ofstream(dir / "base.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\ng body\nf 1 2 3\nf 1 3 4\n";
    std::ofstream(dir / "default.mhskel") << R"({"bones": {"root": {"head": "a", "tail": "b", "parent": null},
        "child": {"head": "b", "tail": "c", "parent": "root"}}, "joints": {"a": [0], "b": [1], "c": [2, 3]}})";
    std::ofstream(dir / "default_weights.mhw") << R"({"weights": {"root": [[0, 0.5], [1, 1.0]], "child": [[0, 0.25], [2, 1.0]]}})";
  }
  auto r = LoadMakeHuman(MakeHumanFolderPaths(dir.string()), MakeHumanOptions{});
  ASSERT_TRUE(r.value.has_value()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->skeleton.joint_count(), 2);
  EXPECT_EQ(r.value->skeleton.parents[1], 0);
  EXPECT_EQ(r.value->weight_report.vertices_without_weights, 1u);  // vertex 3
  EXPECT_EQ(r.value->weight_report.vertices_renormalized, 1u);     // vertex 0 sums to 0.75
  EXPECT_GT(r.diagnostics.warning_count(), 0u);
  ASSERT_EQ(r.value->skeleton.end_sites.size(), 1u);
  EXPECT_NEAR(r.value->skeleton.end_sites[0].offset.y(), 0.5, 1e-12);  // tail (mean of v2, v3) - head
}

}  // namespace
}  // namespace mocap::formats

namespace mocap::formats {
namespace {

TEST(MakeHumanTarget, EveryTargetOfTheSharedAssetsReadsAndMovesTheBody) {
  MOCAP_REQUIRE_SHARED();
  const auto dir = test::SharedData() / "body_models" / "makehuman";
  auto base = LoadMakeHuman(MakeHumanFolderPaths(dir.string()), MakeHumanOptions{});
  ASSERT_TRUE(base.ok()) << base.diagnostics.FormatAll();
  const size_t nv = base.value->obj_vertex_count;
  size_t files = 0;
  for (const auto& path : test::FilesWithExtension(dir / "targets", ".target")) {
    auto t = ReadMakeHumanTarget(path.string(), nv);
    ASSERT_TRUE(t.ok()) << path << ": " << t.diagnostics.FormatAll();
    ASSERT_FALSE(t.value->vertices.empty()) << path;
    ASSERT_EQ(t.value->offsets.size(), 3 * t.value->vertices.size());
    ++files;
  }
  EXPECT_EQ(files, 30u);
  // Applying a target at weight 1 then -1 gives the base back (float rounding aside).
  auto t = ReadMakeHumanTarget((dir / "targets" / "torso-vshape-incr.target").string(), nv);
  ASSERT_TRUE(t.ok());
  std::vector<float> positions(3 * nv, 1.0f);
  ApplyMakeHumanTarget(*t.value, 1.0, positions);
  double moved = 0;
  for (float p : positions) moved = std::max(moved, std::abs(p - 1.0));
  EXPECT_GT(moved, 0.01);
  ApplyMakeHumanTarget(*t.value, -1.0, positions);
  for (float p : positions) ASSERT_NEAR(p, 1.0f, 1e-6f);
}

TEST(MakeHumanTarget, BadLinesAreRefusedAtLineAndColumn) {
  const struct {
    const char* text;
    uint32_t line, column;
  } cases[] = {
      {"# c\n0 0 0 0\n1 0.5 x 0\n", 3, 7},      // a bad number
      {"0 0 0 0\n5 0 0 0\n", 2, 1},             // index past the 5 vertices
      {"0 0 0 0\n\n 0 1 1 1\n", 3, 2},          // listed twice
      {"0 0 0\n", 1, 1},                        // three fields
      {"0 0 0 0 0\n", 1, 9},                    // five fields: at the fifth
      {"-1 0 0 0\n", 1, 1},                     // a negative index
      {"1 1e39 0 0\n", 1, 3},                   // beyond float32
      {"1 nan 0 0\n", 1, 3},
  };
  for (const auto& c : cases) {
    auto r = ParseMakeHumanTarget(c.text, "t.target", 5);
    EXPECT_FALSE(r.ok()) << c.text;
    ASSERT_TRUE(r.diagnostics.HasErrors()) << c.text;
    const Diagnostic& e = r.diagnostics.items()[0];
    EXPECT_EQ(CodeTag(e.code), "MH002") << c.text;
    EXPECT_EQ(e.where.line, c.line) << c.text;
    EXPECT_EQ(e.where.column, c.column) << c.text;
  }
  auto ok = ParseMakeHumanTarget("# only\r\n\r\n3 -.002 0 1e-3\r\n", "t.target", 5);
  ASSERT_TRUE(ok.ok()) << ok.diagnostics.FormatAll();
  EXPECT_EQ(ok.value->vertices, std::vector<uint32_t>{3});
  EXPECT_FLOAT_EQ(ok.value->offsets[0], -0.002f);
}

}  // namespace
}  // namespace mocap::formats
