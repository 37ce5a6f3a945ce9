// SPDX-License-Identifier: MIT
// mocap scape train / eval / fit on a small MakeHuman training set (a few poses and shapes, so
// the test takes seconds; the figures of a larger set are in the README).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>

#include "cli_run.h"
#include "mocap/formats/vertex_cache.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

fs::path MakeHumanDir() { return SharedData() / "body_models" / "makehuman"; }
void WriteText(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }
std::string Cmu0101() { return ShellQuote(SharedData() / "bvh" / "cmu_cgspeed" / "01_01.bvh"); }

// Two training sets (seed 3 for training, seed 4 held out) and a model trained on the first, once.
struct Trained {
  TempDirGuard dir{"scape_train"};
  CliRun train;
  fs::path model;
};

const Trained& Model() {
  static Trained t;
  static const bool done = [] {
    for (auto [name, seed, poses, shapes] : {std::tuple{"a", 3, 24, 6}, std::tuple{"b", 4, 4, 2}}) {
      const CliRun r = RunMocap("scape synth --makehuman " + ShellQuote(MakeHumanDir()) + " --poses " +
                                std::to_string(poses) + " --shapes " + std::to_string(shapes) + " --seed " +
                                std::to_string(seed) + " --motion " + Cmu0101() + " -o " + ShellQuote(t.dir.path / name));
      EXPECT_EQ(r.code, 0) << r.err;
    }
    // Held out: the motion frames of set b (its even poses; the odd ones are random poses, which
    // turn joints inside a part that no regression joint sees).
    for (const char* odd : {"pose_0001.obj", "pose_0003.obj"}) fs::remove(t.dir.path / "b" / "poses" / odd);
    t.model = t.dir.path / "m.scape";
    const fs::path a = t.dir.path / "a", b = t.dir.path / "b";
    t.train = RunMocap("scape train --makehuman " + ShellQuote(MakeHumanDir()) + " --poses " + ShellQuote(a / "poses") +
                       " --shapes " + ShellQuote(a / "shapes") + " --test-poses " + ShellQuote(b / "poses") +
                       " --test-shapes " + ShellQuote(b / "shapes") + " --components 4 -o " + ShellQuote(t.model));
    std::printf("%s", t.train.out.c_str());
    return true;
  }();
  (void)done;
  return t;
}

TEST(ScapeTrain, LearnedPosesBeatRigidPartsOnHeldOutPoses) {
  MOCAP_REQUIRE_SHARED();
  const Trained& t = Model();
  ASSERT_EQ(t.train.code, 0) << t.train.err;
  EXPECT_NE(t.train.out.find("20 parts"), std::string::npos) << t.train.out;
  EXPECT_NE(t.train.out.find("explained variance: 1:"), std::string::npos) << t.train.out;
  std::smatch m;
  const std::regex held(R"(held-out poses \(2\): rigid parts mean ([0-9.e+-]+) max [0-9.e+-]+, learned mean ([0-9.e+-]+))");
  ASSERT_TRUE(std::regex_search(t.train.out, m, held)) << t.train.out;
  const double rigid = std::stod(m[1]), learned = std::stod(m[2]);
  EXPECT_GT(rigid, 0.0);
  // Measured: rigid mean 0.710 dm, learned 0.514 (24 training poses; with 40, held-out motion frames
  // go from 0.735 to 0.362, the README's figures).
  EXPECT_LT(learned, 0.75 * rigid);
  ASSERT_TRUE(fs::exists(t.model));
}

TEST(ScapeTrain, FitRecoversATrainingBodyAndEvalWritesIt) {
  MOCAP_REQUIRE_SHARED();
  const Trained& t = Model();
  ASSERT_EQ(t.train.code, 0) << t.train.err;
  const fs::path body = t.dir.path / "a" / "shapes" / "shape_0002.obj", coeffs = t.dir.path / "c.json";
  const CliRun fit =
      RunMocap("scape fit " + ShellQuote(t.model) + " --mesh " + ShellQuote(body) + " --json -o " + ShellQuote(coeffs));
  ASSERT_EQ(fit.code, 0) << fit.err;
  const nlohmann::json j = ParseJson(fit.out);
  ASSERT_TRUE(j.is_object()) << fit.out;
  ASSERT_EQ(j["shape"].size(), 4u);
  std::printf("fit of a training body: mean %g max %g dm\n", j["mean_error"].get<double>(), j["max_error"].get<double>());
  // A body of the training set (measured 0.00105 dm): under 0.1% of the 16.8 dm body.
  EXPECT_LT(j["mean_error"].get<double>(), 0.017);
  const CliRun eval = RunMocap("scape eval " + ShellQuote(t.model) + " --shape " + ShellQuote(coeffs) + " -o " +
                               ShellQuote(t.dir.path / "rest.obj"));
  ASSERT_EQ(eval.code, 0) << eval.err;
  auto fitted = formats::ReadObj((t.dir.path / "rest.obj").string());
  auto target = formats::ReadObj(body.string());
  ASSERT_TRUE(fitted.ok() && target.ok());
  ASSERT_EQ(fitted.value->mesh.vertex_count(), 13380u);
  ASSERT_EQ(fitted.value->mesh.triangles, target.value->mesh.triangles);
  double shift[3] = {0, 0, 0};  // fit reports errors after the best translation
  const auto& a = fitted.value->mesh.positions;
  const auto& b = target.value->mesh.positions;
  for (size_t i = 0; i < a.size(); ++i) shift[i % 3] += (b[i] - a[i]) / 13380.0;
  double mean = 0;
  for (size_t v = 0; v < 13380; ++v) {
    mean += std::hypot(a[3 * v] + shift[0] - b[3 * v], a[3 * v + 1] + shift[1] - b[3 * v + 1],
                       a[3 * v + 2] + shift[2] - b[3 * v + 2]) / 13380.0;
  }
  EXPECT_NEAR(mean, j["mean_error"].get<double>(), 1e-4);
}

TEST(ScapeTrain, EvalDrivesTheBodyWithAMotion) {
  MOCAP_REQUIRE_SHARED();
  const Trained& t = Model();
  ASSERT_EQ(t.train.code, 0) << t.train.err;
  const fs::path out = t.dir.path / "walk.pc2", mdd = t.dir.path / "walk.mdd";
  const CliRun eval = RunMocap("scape eval " + ShellQuote(t.model) + " --pose " + Cmu0101() + " --frames 5:7 -o " +
                               ShellQuote(out));
  ASSERT_EQ(eval.code, 0) << eval.err;
  auto cache = formats::ReadPc2(out.string(), {});
  ASSERT_TRUE(cache.ok());
  EXPECT_EQ(cache.value->vertex_count, 13380u);
  EXPECT_EQ(cache.value->frame_count(), 3u);
  EXPECT_EQ(cache.value->start_frame, 5.0f);
  ASSERT_EQ(RunMocap("scape eval " + ShellQuote(t.model) + " --pose " + Cmu0101() + " --frames 5:7 -o " +
                     ShellQuote(mdd)).code, 0);
  auto timed = formats::ReadMdd(mdd.string(), {});
  ASSERT_TRUE(timed.ok());
  ASSERT_EQ(timed.value->times_s.size(), 3u);
  EXPECT_NEAR(timed.value->times_s[1], 6 * 0.0083333, 1e-6);  // 01_01.bvh: Frame Time .0083333
  EXPECT_EQ(timed.value->positions, cache.value->positions);  // the same frames in both caches
}

TEST(ScapeTrain, BadInputsAreRefusedWithTheirPlace) {
  MOCAP_REQUIRE_SHARED();
  const Trained& t = Model();
  ASSERT_EQ(t.train.code, 0) << t.train.err;
  const fs::path bad = t.dir.path / "bad.json";
  WriteText(bad, R"({"shape": [0.1, "x"]})");
  const CliRun shape = RunMocap("scape eval " + ShellQuote(t.model) + " --shape " + ShellQuote(bad) + " -o " +
                                ShellQuote(t.dir.path / "x.obj"));
  EXPECT_EQ(shape.code, 3);
  EXPECT_NE(shape.err.find("/shape/1"), std::string::npos) << shape.err;
  EXPECT_FALSE(fs::exists(t.dir.path / "x.obj"));
  EXPECT_EQ(RunMocap("scape eval " + ShellQuote(t.model) + " -o " + ShellQuote(t.dir.path / "x.glb")).code, 2);
  WriteText(t.dir.path / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const CliRun mesh = RunMocap("scape fit " + ShellQuote(t.model) + " --mesh " + ShellQuote(t.dir.path / "tri.obj"));
  EXPECT_EQ(mesh.code, 3);
  EXPECT_NE(mesh.err.find("tri.obj:1:1: error: 3 vertices"), std::string::npos) << mesh.err;
  EXPECT_EQ(RunMocap("scape eval " + ShellQuote(t.dir.path / "none.scape") + " -o " + ShellQuote(t.dir.path / "y.obj")).code, 4);
  EXPECT_EQ(RunMocap("scape train --makehuman " + ShellQuote(MakeHumanDir()) + " --poses " + ShellQuote(t.dir.path) +
                     " --shapes " + ShellQuote(t.dir.path) + " -o " + ShellQuote(t.dir.path / "z.scape"))
                .code,
            4);  // no manifest beside the poses folder
}

}  // namespace
}  // namespace mocap::test
