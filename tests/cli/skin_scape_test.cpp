// SPDX-License-Identifier: MIT
// mocap skin MOTION --scape MODEL: CMU 01_01, retargeted onto the MakeHuman skeleton, drives two
// SCAPE bodies (two shape vectors fitted to two training bodies) to glTF mesh sequences that
// glTF-Validator and three.js accept, and to .pc2 caches whose frames are those meshes bit for
// bit. The model is the small one of scape_fixture.h; the README has a larger one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "cli_run.h"
#include "mocap/formats/vertex_cache.h"
#include "readback_util.h"
#include "scape_fixture.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

// The model of scape_fixture.h and two shape vectors fitted (in this process) to two of its
// training bodies.
struct ScapeFixture {
  fs::path model;
  fs::path shapes[2];
  const ScapeData* data = nullptr;
  std::string error;  // of the step that failed, else empty
};

const ScapeFixture& Fixture() {
  static ScapeFixture f;
  static const bool done = [] {
    const ScapeData& t = Model();
    f.data = &t;
    if (t.train.code != 0) return (f.error = "train: " + t.train.err), false;
    f.model = t.model;
    for (int i = 0; i < 2; ++i) {
      f.shapes[i] = t.dir.path / ("shape" + std::to_string(i) + ".json");
      const fs::path body = t.sets / "a" / "shapes" / (i == 0 ? "shape_0001.obj" : "shape_0004.obj");
      const CliRun r = RunMocap("scape fit " + ShellQuote(f.model) + " --mesh " + ShellQuote(body) + " -o " +
                                ShellQuote(f.shapes[i]));
      if (r.code != 0) return (f.error = "fit: " + r.err), false;
    }
    return true;
  }();
  (void)done;
  return f;
}

// Frame k of a cache as floats.
std::vector<float> CacheFrame(const formats::VertexCache& c, size_t k) {
  const auto n = static_cast<std::ptrdiff_t>(c.vertex_count) * 3;
  return {c.positions.begin() + static_cast<std::ptrdiff_t>(k) * n, c.positions.begin() + static_cast<std::ptrdiff_t>(k + 1) * n};
}

TEST(SkinScape, TwoBodiesToCleanGlbAndPc2OfTheSameFrames) {
  MOCAP_REQUIRE_SHARED();
  const ScapeFixture& f = Fixture();
  ASSERT_TRUE(f.error.empty()) << f.error;
  std::vector<std::vector<float>> first_frames;
  for (int i = 0; i < 2; ++i) {
    SCOPED_TRACE(i);
    const fs::path glb = f.data->dir.path / ("body" + std::to_string(i) + ".glb");
    const fs::path pc2 = f.data->dir.path / ("body" + std::to_string(i) + ".pc2");
    const std::string common = "skin " + Cmu0101() + " --scape " + ShellQuote(f.model) + " --shape " +
                               ShellQuote(f.shapes[i]) + " --fps 5";
    const CliRun g = RunMocap(common + " -o " + ShellQuote(glb));
    ASSERT_EQ(g.code, 0) << g.err;
    EXPECT_NE(g.err.find("SCAPE body, 13380 vertices"), std::string::npos) << g.err;
    // The glTF is metres, +y up; MakeHuman (and so the model) is decimetres with glTF's axes.
    const CliRun p = RunMocap(common + " --out-units m -o " + ShellQuote(pc2));
    ASSERT_EQ(p.code, 0) << p.err;
    auto cache = formats::ReadPc2(pc2.string(), {});
    ASSERT_TRUE(cache.ok()) << cache.diagnostics.FormatAll();
    ASSERT_EQ(cache.value->vertex_count, 13380u);
    const size_t frames = cache.value->frame_count();
    EXPECT_EQ(frames, 115u);  // 01_01: 2752 frames at 120 fps = 22.9 s, at 5 fps
    EXPECT_TRUE(fs::exists(f.data->dir.path / ("body" + std::to_string(i) + "_rest.obj")));
    const std::vector<size_t> picked = {0, 57, frames - 1};
    std::vector<double> times;
    for (size_t k : picked) times.push_back(static_cast<double>(k) / 5.0);
    const auto readings = ReadGltfIndependently(f.data->dir.path, {{glb, times}});
    ASSERT_EQ(readings.size(), 1u);
    ExpectCleanReading(readings[0]);
    const auto& shown = readings[0]["visible_meshes"];
    ASSERT_EQ(shown.size(), times.size());
    for (size_t t = 0; t < picked.size(); ++t) {
      ASSERT_EQ(shown[t].size(), 1u) << "one frame shows at " << times[t];
      const std::vector<float> expected = CacheFrame(*cache.value, picked[t]);
      const auto& got = shown[t][0]["positions"];
      ASSERT_EQ(got.size(), expected.size());
      size_t differing = 0;
      for (size_t v = 0; v < expected.size(); ++v) differing += static_cast<float>(got[v].get<double>()) != expected[v];
      EXPECT_EQ(differing, 0u) << "frame " << picked[t];
    }
    first_frames.push_back(CacheFrame(*cache.value, 0));
  }
  // Two shapes: two different bodies (measured: the largest vertex distance is cm-sized).
  double largest = 0;
  for (size_t v = 0; v < first_frames[0].size(); v += 3) {
    const std::vector<float>&a = first_frames[0], &b = first_frames[1];
    largest = std::max<double>(largest, std::hypot(a[v] - b[v], a[v + 1] - b[v + 1], a[v + 2] - b[v + 2]));
  }
  std::printf("largest vertex distance between the two bodies: %.4g m\n", largest);
  EXPECT_GT(largest, 0.01);
}

// The body follows the retargeted root: its centroid moves as the centroid of the MakeHuman body
// skinned (LBS) with the same motion retargeted by `mocap retarget` (the same defaults).
TEST(SkinScape, BodyFollowsTheRetargetedRoot) {
  MOCAP_REQUIRE_SHARED();
  const ScapeFixture& f = Fixture();
  ASSERT_TRUE(f.error.empty()) << f.error;
  const fs::path retargeted = f.data->dir.path / "walk_mh.bvh", lbs = f.data->dir.path / "lbs.pc2", scape = f.data->dir.path / "scape.pc2";
  ASSERT_EQ(RunMocap("retarget " + Cmu0101() + " --to " + ShellQuote(MakeHumanDir() / "default.mhskel") + " -o " +
                     ShellQuote(retargeted)).code, 0);
  const CliRun a = RunMocap("skin " + ShellQuote(retargeted) + " --mesh " + ShellQuote(MakeHumanDir()) +
                            " --fps 5 --no-rest-mesh -o " + ShellQuote(lbs));
  ASSERT_EQ(a.code, 0) << a.err;
  const CliRun b = RunMocap("skin " + Cmu0101() + " --scape " + ShellQuote(f.model) + " --fps 5 --no-rest-mesh -o " +
                            ShellQuote(scape));
  ASSERT_EQ(b.code, 0) << b.err;
  auto x = formats::ReadPc2(lbs.string(), {});
  auto y = formats::ReadPc2(scape.string(), {});
  ASSERT_TRUE(x.ok() && y.ok());
  ASSERT_EQ(x.value->vertex_count, y.value->vertex_count);
  ASSERT_EQ(x.value->frame_count(), y.value->frame_count());
  const auto centroid = [](const formats::VertexCache& c, size_t k) {
    Vec3 sum = Vec3::Zero();
    for (size_t v = 0; v < c.vertex_count; ++v) {
      const size_t i = (k * c.vertex_count + v) * 3;
      sum += Vec3(c.positions[i], c.positions[i + 1], c.positions[i + 2]);
    }
    return Vec3(sum / static_cast<double>(c.vertex_count));
  };
  // The bodies differ in shape (the mean body is not the base body) and SCAPE is not LBS, so the
  // centroids are apart by a few centimetres; over a 3 m walk they must stay that close.
  double nearest = 1e300, farthest = 0;
  for (size_t k = 0; k < x.value->frame_count(); ++k) {
    const double d = (centroid(*y.value, k) - centroid(*x.value, k)).norm();
    nearest = std::min(nearest, d);
    farthest = std::max(farthest, d);
  }
  const double travel = (centroid(*y.value, y.value->frame_count() - 1) - centroid(*y.value, 0)).norm();
  std::printf("centroid travel %.4g dm; centroid distance to the LBS body %.4g..%.4g dm\n", travel, nearest, farthest);
  EXPECT_GT(travel, 10.0);            // the walk covers metres (decimetres here)
  EXPECT_LT(farthest, 1.0);           // measured 0.08 .. 0.54 dm
}

TEST(SkinScape, RefusesWhatItCannotDo) {
  MOCAP_REQUIRE_SHARED();
  const ScapeFixture& f = Fixture();
  ASSERT_TRUE(f.error.empty()) << f.error;
  const std::string base = "skin " + Cmu0101() + " --scape " + ShellQuote(f.model);
  const CliRun fbx = RunMocap(base + " -o " + ShellQuote(f.data->dir.path / "x.fbx"));
  EXPECT_EQ(fbx.code, 2);
  EXPECT_NE(fbx.err.find("no vertex caches"), std::string::npos) << fbx.err;
  EXPECT_EQ(RunMocap(base + " --mesh " + ShellQuote(MakeHumanDir()) + " -o " + ShellQuote(f.data->dir.path / "x.pc2")).code, 2);
  EXPECT_EQ(RunMocap("skin " + Cmu0101() + " --shape " + ShellQuote(f.shapes[0]) + " --mesh " + ShellQuote(MakeHumanDir()) +
                     " -o " + ShellQuote(f.data->dir.path / "y.pc2")).code, 2);
  EXPECT_FALSE(fs::exists(f.data->dir.path / "x.fbx"));
  EXPECT_FALSE(fs::exists(f.data->dir.path / "x.pc2"));
}

}  // namespace
}  // namespace mocap::test
