// SPDX-License-Identifier: MIT
// A .pc2 and an .mdd from a MakeHuman body, with the rest mesh `skin` writes beside them, read by
// Blender 3.4 (the optional oracle, scripts/blender_mesh_cache.py): its OBJ importer takes the
// rest mesh with the cache's vertex count, our triangles and our uvs per corner, and its Mesh
// Cache modifier then gives the cache's vertices frame by frame (issue 18).
#include <gtest/gtest.h>

#include <sstream>

#include "blender_oracle.h"
#include "cli_run.h"
#include "mocap/formats/vertex_cache.h"
#include "test_data.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

nlohmann::json MeshCacheInBlender(const fs::path& rest, const fs::path& cache, const std::vector<int>& frames) {
  const fs::path script = fs::path(MOCAP_SOURCE_DIR) / "scripts" / "blender_mesh_cache.py";
  std::string command = "blender -b --factory-startup --python-exit-code 3 --python " + ShellQuote(script) + " -- " +
                        ShellQuote(rest) + " " + ShellQuote(cache);
  for (int f : frames) command += " " + std::to_string(f);
  std::string out;
  EXPECT_EQ(RunCommand(command + " 2>&1", &out), 0) << out.substr(0, 4000);
  std::istringstream lines(out);
  const std::string marker = "MOCAP_BLENDER_MESH_CACHE ";
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind(marker, 0) == 0) return nlohmann::json::parse(line.substr(marker.size()), nullptr, false);
  }
  ADD_FAILURE() << "no reading: " << out.substr(0, 4000);
  return {};
}

TEST(BlenderMeshCache, MakeHumanCachesApplyToTheirRestMesh) {
  MOCAP_REQUIRE_SHARED();
  MOCAP_REQUIRE_BLENDER();
  TempDirGuard dir("blender_mesh_cache");
  // MakeHuman's walk (another rig's names) retargeted onto the body's skeleton.
  const std::string mesh = (SharedData() / "body_models" / "makehuman").string();
  const std::string motion = (dir.path / "walk.bvh").string();
  const CliRun retarget = RunMocap("retarget " + ShellQuote(SharedData() / "bvh" / "makehuman" / "walk1.bvh") + " --to " +
                                   ShellQuote(mesh + "/default.mhskel") + " -o " + ShellQuote(motion));
  ASSERT_EQ(retarget.code, 0) << retarget.err;
  for (const char* name : {"walk.pc2", "walk.mdd"}) {
    const fs::path cache = dir.path / name;
    const CliRun skin = RunMocap("skin " + ShellQuote(motion) + " --mesh " + ShellQuote(mesh) + " -o " + ShellQuote(cache) +
                                 " --times 0,0.25,0.5");
    ASSERT_EQ(skin.code, 0) << skin.err;
    const fs::path rest = dir.path / (cache.stem().string() + "_rest.obj");
    const auto ours = formats::ReadObj(rest.string());
    ASSERT_TRUE(ours.ok()) << ours.diagnostics.FormatAll();
    auto read = fs::path(name).extension() == ".pc2" ? formats::ReadPc2(cache.string(), {}) : formats::ReadMdd(cache.string(), {});
    ASSERT_TRUE(read.ok()) << read.diagnostics.FormatAll();
    const formats::VertexCache& c = *read.value;
    ASSERT_EQ(c.frame_count(), 3u);
    const nlohmann::json b = MeshCacheInBlender(rest, cache, {0, 1, 2});
    ASSERT_TRUE(b.is_object());
    const size_t nv = ours.value->mesh.vertex_count();
    EXPECT_EQ(b["vertices"].get<size_t>(), nv);
    EXPECT_EQ(c.vertex_count, nv);
    // Our triangles, and our uv at every corner.
    const std::vector<uint32_t>& triangles = ours.value->mesh.triangles;
    ASSERT_EQ(b["polygons"].size(), triangles.size() / 3);
    ASSERT_TRUE(b["uvs"].is_array());
    ASSERT_EQ(b["uvs"].size(), triangles.size());
    ASSERT_EQ(ours.value->corner_uvs.size(), 2 * triangles.size());
    size_t same_corners = 0;
    double worst_uv = 0;
    for (size_t k = 0; k < triangles.size(); ++k) {
      same_corners += b["polygons"][k / 3][k % 3].get<uint32_t>() == triangles[k];
      for (int a = 0; a < 2; ++a)
        worst_uv = std::max(worst_uv, std::abs(b["uvs"][k][a].get<double>() - ours.value->corner_uvs[2 * k + static_cast<size_t>(a)]));
    }
    EXPECT_EQ(same_corners, triangles.size());
    EXPECT_LT(worst_uv, 1e-6);
    // The modifier's vertices are the cache's, frame by frame (float32 both).
    for (int f = 0; f < 3; ++f) {
      const auto frame = c.Frame(static_cast<size_t>(f));
      const nlohmann::json& got = b["frames"][std::to_string(f)];
      ASSERT_EQ(got.size(), nv);
      double worst = 0, moved = 0;
      for (size_t v = 0; v < nv; ++v) {
        for (int a = 0; a < 3; ++a) {
          const double expected = frame[3 * v + static_cast<size_t>(a)];
          worst = std::max(worst, std::abs(got[v][a].get<double>() - expected));
          moved = std::max(moved, std::abs(expected - ours.value->mesh.positions[3 * v + static_cast<size_t>(a)]));
        }
      }
      std::printf("%s frame %d in Blender's Mesh Cache: worst %.3g, the body moved up to %.3g\n", name, f, worst, moved);
      EXPECT_LT(worst, 1e-5);
      EXPECT_GT(moved, 0.1);  // the walk moves the body: not the rest mesh read back
    }
  }
}

}  // namespace
}  // namespace mocap::test
