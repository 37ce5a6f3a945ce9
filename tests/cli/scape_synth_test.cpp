// SPDX-License-Identifier: MIT
// mocap scape synth: the SCAPE training set from MakeHuman's assets.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <utility>
#include <vector>

#include "cli_run.h"
#include "mocap/body/training_set.h"
#include "mocap/formats/makehuman.h"
#include "mocap/formats/vertex_cache.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

fs::path MakeHumanDir() { return SharedData() / "body_models" / "makehuman"; }

CliRun Synth(const fs::path& out, const std::string& extra) {
  return RunMocap("scape synth --makehuman " + ShellQuote(MakeHumanDir()) + " --poses 4 --shapes 3 -o " + ShellQuote(out) +
                  " " + extra);
}

TEST(ScapeSynth, TheSameSeedWritesTheSameBytes) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("scape_synth_seed");
  const std::string motion = " --motion " + ShellQuote(SharedData() / "bvh" / "cmu_cgspeed" / "01_01.bvh");
  ASSERT_EQ(Synth(dir.path / "a", "--seed 5" + motion).code, 0);
  ASSERT_EQ(Synth(dir.path / "b", "--seed 5" + motion).code, 0);
  ASSERT_EQ(Synth(dir.path / "c", "--seed 6" + motion).code, 0);
  for (const char* f : {"manifest.json", "poses/pose_0000.obj", "poses/pose_0003.obj", "shapes/shape_0002.obj"}) {
    EXPECT_EQ(ReadText(dir.path / "a" / f), ReadText(dir.path / "b" / f)) << f;
  }
  EXPECT_NE(ReadText(dir.path / "a" / "poses/pose_0001.obj"), ReadText(dir.path / "c" / "poses/pose_0001.obj"));
  EXPECT_NE(ReadText(dir.path / "a" / "shapes/shape_0000.obj"), ReadText(dir.path / "c" / "shapes/shape_0000.obj"));
}

TEST(ScapeSynth, ShapesAreTheBasePlusTheirMixAndPosesFollowTheManifest) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("scape_synth_set");
  const CliRun run = Synth(dir.path, "--seed 11 --motion " + ShellQuote(SharedData() / "bvh" / "cmu_cgspeed" / "01_01.bvh"));
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json m = ParseJson(ReadText(dir.path / "manifest.json"));
  ASSERT_FALSE(m.is_discarded());
  EXPECT_EQ(m["template"]["vertices"], 13380);
  EXPECT_EQ(m["template"]["triangles"], 26756);
  EXPECT_EQ(m["template"]["vertex_k_is_base_obj_vertex_k"], true);
  ASSERT_EQ(m["poses"].size(), 4u);
  ASSERT_EQ(m["shapes"].size(), 3u);
  auto body = formats::LoadMakeHuman(formats::MakeHumanFolderPaths(MakeHumanDir().string()), {});
  ASSERT_TRUE(body.ok());
  const std::vector<float>& rest = body.value->skinned.mesh.positions;
  // Shapes: base.obj's body vertices plus the weighted targets the manifest names.
  for (const auto& s : m["shapes"]) {
    auto mesh = formats::ReadObj((dir.path / s["file"].get<std::string>()).string());
    ASSERT_TRUE(mesh.ok());
    ASSERT_EQ(mesh.value->mesh.triangles, body.value->skinned.mesh.triangles);
    std::vector<float> expect(3 * body.value->obj_vertex_count, 0.0f);
    std::copy(rest.begin(), rest.end(), expect.begin());  // the body vertices come first in base.obj
    for (size_t t = 0; t < s["targets"].size(); ++t) {
      auto target = formats::ReadMakeHumanTarget(
          (MakeHumanDir() / "targets" / (s["targets"][t].get<std::string>() + ".target")).string(), body.value->obj_vertex_count);
      ASSERT_TRUE(target.ok());
      formats::ApplyMakeHumanTarget(*target.value, s["weights"][t].get<double>(), expect);
    }
    double worst = 0;
    for (size_t i = 0; i < rest.size(); ++i) worst = std::max(worst, double(std::abs(expect[i] - mesh.value->mesh.positions[i])));
    EXPECT_LT(worst, 1e-6) << s["file"];
  }
  // Poses: motion frames and random poses alternate; random ones within the caps; DQS keeps
  // edge lengths of the posed body close to the rest body's.
  for (size_t i = 0; i < m["poses"].size(); ++i) {
    const auto& p = m["poses"][i];
    EXPECT_EQ(p["source"].is_object(), i % 2 == 0) << i;
    const auto& q = p["rotations"];
    ASSERT_EQ(q.size(), static_cast<size_t>(body.value->skeleton.joint_count()));
    if (!p["source"].is_object()) {
      for (size_t j = 0; j < q.size(); ++j) {
        const Quat r(q[j][0].get<double>(), q[j][1].get<double>(), q[j][2].get<double>(), q[j][3].get<double>());
        const double deg = r.angularDistance(body.value->skeleton.rest_local[j].rotation) * 180 / std::numbers::pi;
        EXPECT_LE(deg, body::PoseAngleLimitDeg(body.value->skeleton.names[j]) + 1e-6);
      }
    }
    auto mesh = formats::ReadObj((dir.path / p["file"].get<std::string>()).string());
    ASSERT_TRUE(mesh.ok());
    const auto& tri = mesh.value->mesh.triangles;
    const auto& pos = mesh.value->mesh.positions;
    size_t stretched = 0;
    double moved = 0;
    for (size_t t = 0; t < tri.size(); t += 3) {
      const auto edge = [&](const std::vector<float>& x) {
        return std::hypot(x[3 * tri[t]] - x[3 * tri[t + 1]], x[3 * tri[t] + 1] - x[3 * tri[t + 1] + 1],
                          x[3 * tri[t] + 2] - x[3 * tri[t + 1] + 2]);
      };
      if (std::abs(edge(pos) / edge(rest) - 1) > 0.25) ++stretched;
    }
    for (size_t k = 0; k < pos.size(); ++k) moved = std::max(moved, double(std::abs(pos[k] - rest[k])));
    // Measured with seed 11: 1.6% to 2.8% of the edges (one per triangle) change by over a quarter.
    std::printf("%s: %.2f%% of the edges change by over 25%%\n", p["file"].get<std::string>().c_str(),
                100.0 * double(stretched) / double(tri.size() / 3));
    EXPECT_LT(stretched, tri.size() / 3 / 10) << p["file"];  // under 10%
    EXPECT_GT(moved, 0.5) << p["file"];                       // decimetres: the body did move
  }
}

// --random-poses F: pose i is random when floor((i + 1) F) > floor(i F); the others are motion frames.
TEST(ScapeSynth, RandomPosesSetsTheShareOfRandomPoses) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("scape_synth_random");
  const std::string motion = " --motion " + ShellQuote(SharedData() / "bvh" / "cmu_cgspeed" / "01_01.bvh");
  for (const auto& [fraction, random] :
       {std::pair{"0", std::vector<size_t>{}}, std::pair{"0.25", std::vector<size_t>{3, 7}},
        std::pair{"1", std::vector<size_t>{0, 1, 2, 3, 4, 5, 6, 7}}}) {
    const fs::path out = dir.path / fraction;
    const CliRun run = RunMocap("scape synth --makehuman " + ShellQuote(MakeHumanDir()) + " --poses 8 --shapes 0 --seed 2 " +
                                "--random-poses " + fraction + motion + " -o " + ShellQuote(out));
    ASSERT_EQ(run.code, 0) << run.err;
    const nlohmann::json m = ParseJson(ReadText(out / "manifest.json"));
    ASSERT_EQ(m["poses"].size(), 8u) << fraction;
    std::vector<size_t> seen;
    for (size_t i = 0; i < 8; ++i) {
      const auto& source = m["poses"][i]["source"];
      if (source == "random") seen.push_back(i);
      else EXPECT_EQ(source["motion"], "01_01.bvh") << fraction << " " << i;
    }
    EXPECT_EQ(seen, random) << fraction;
  }
  const CliRun bad = RunMocap("scape synth --makehuman " + ShellQuote(MakeHumanDir()) + " --poses 2 --random-poses 1.5" +
                              motion + " -o " + ShellQuote(dir.path / "bad"));
  EXPECT_EQ(bad.code, 2) << bad.err;
  EXPECT_NE(bad.err.find("--random-poses"), std::string::npos) << bad.err;
}

TEST(ScapeSynth, MissingInputsAreRefused) {
  TempDirGuard dir("scape_synth_bad");
  EXPECT_EQ(RunMocap("scape synth --makehuman " + ShellQuote(dir.path / "none") + " -o " + ShellQuote(dir.path / "o")).code, 4);
  EXPECT_EQ(RunMocap("scape synth -o " + ShellQuote(dir.path / "o")).code, 2);
  EXPECT_EQ(RunMocap("scape").code, 2);
}

// train reads every .obj of a folder: a set written over an older one would mix the two.
TEST(ScapeSynth, AFolderWithMeshesIsRefused) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("scape_synth_twice");
  ASSERT_EQ(Synth(dir.path, "--seed 1").code, 0);
  const std::string before = ReadText(dir.path / "manifest.json");
  const CliRun again = Synth(dir.path, "--seed 2");
  EXPECT_EQ(again.code, 2);
  EXPECT_NE(again.err.find((dir.path / "poses").string() + " already holds .obj files"), std::string::npos) << again.err;
  EXPECT_EQ(ReadText(dir.path / "manifest.json"), before);  // the first set is left as it was
}

}  // namespace
}  // namespace mocap::test
