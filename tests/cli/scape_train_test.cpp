// SPDX-License-Identifier: MIT
// mocap scape train / eval / fit on a small MakeHuman training set (a few poses and shapes, so
// the test takes seconds; the figures of a larger set are in the README).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <utility>
#include <vector>

#include "cli_run.h"
#include "mocap/formats/gltf.h"
#ifdef MOCAP_HAVE_OPENEXR
#include "mocap/formats/vat.h"
#endif
#include "mocap/formats/vertex_cache.h"
#include "mocap/skin/mesh_normals.h"
#include "readback_util.h"
#include "scape_fixture.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

TEST(ScapeTrain, LearnedPosesBeatRigidPartsOnHeldOutPoses) {
  MOCAP_REQUIRE_SHARED();
  const ScapeData& t = Model();
  ASSERT_EQ(t.train.code, 0) << t.train.err;
  EXPECT_NE(t.train.out.find("20 parts"), std::string::npos) << t.train.out;
  EXPECT_NE(t.train.out.find("explained variance: 1:"), std::string::npos) << t.train.out;
  EXPECT_NE(t.train.out.find("): 24 from the manifest, 0 by per-part Procrustes"), std::string::npos) << t.train.out;
  std::smatch m;
  const std::regex held(R"(held-out poses \(2\): rigid parts mean ([0-9.e+-]+) max [0-9.e+-]+, learned mean ([0-9.e+-]+))");
  ASSERT_TRUE(std::regex_search(t.train.out, m, held)) << t.train.out;
  const double rigid = std::stod(m[1]), learned = std::stod(m[2]);
  EXPECT_GT(rigid, 0.0);
  // Measured: rigid mean 0.710 dm, learned 0.179 (24 training poses; the README has larger sets).
  EXPECT_LT(learned, 0.5 * rigid);  // issue 14: at most half
  ASSERT_TRUE(fs::exists(t.model));
  const std::regex shapes(R"(held-out shapes \(3\): fit mean ([0-9.e+-]+))");
  ASSERT_TRUE(std::regex_search(t.train.out, m, shapes)) << t.train.out;
  EXPECT_LT(std::stod(m[1]), 0.168);  // 1% of the 16.8 dm body, from 16 bodies over 24 targets (measured 0.148)
}

// The held-out line and the per-part line of a `scape train --test-poses` run: overall rigid and
// learned means, and each part's rigid and learned means.
struct HeldOutErrors {
  double rigid = 0, learned = 0, learned_max = 0;
  std::vector<std::pair<double, double>> parts;  // (rigid, learned) per part, largest learned first
};

HeldOutErrors ParseHeldOut(const std::string& out) {
  HeldOutErrors e;
  std::smatch m;
  const std::regex all(R"(held-out poses \([0-9]+\): rigid parts mean ([0-9.e+-]+) max [0-9.e+-]+, learned mean ([0-9.e+-]+) max ([0-9.e+-]+))");
  if (!std::regex_search(out, m, all)) return e;
  e.rigid = std::stod(m[1]);
  e.learned = std::stod(m[2]);
  e.learned_max = std::stod(m[3]);
  std::smatch line;
  if (!std::regex_search(out, line, std::regex(R"(held-out poses by part \(mean, rigid / learned\):([^\n]*))"))) return e;
  const std::string parts = line[1];
  const std::regex part(R"( [A-Za-z0-9_.]+ ([0-9.e+-]+)/([0-9.e+-]+))");
  for (auto it = std::sregex_iterator(parts.begin(), parts.end(), part); it != std::sregex_iterator(); ++it)
    e.parts.emplace_back(std::stod((*it)[1]), std::stod((*it)[2]));
  return e;
}

// Issue 14, held-out poses of another motion: a model trained on motion frames only (CMU 01_01,
// --random-poses 0) at most halves the rigid parts' error on frames of a motion training never saw
// (xia_style's depressed walk); trained on the default set, half of it random poses, it does not.
TEST(ScapeTrain, MotionFramesGeneralizeToAnotherMotionAndRandomPosesDoNot) {
  MOCAP_REQUIRE_SHARED();
  const ScapeData& t = Sets();
  ASSERT_TRUE(t.synthesized);
  TempDirGuard dir("scape_other_motion");
  const std::string mh = " --makehuman " + ShellQuote(MakeHumanDir());
  const CliRun frames = RunMocap("scape synth" + mh + " --poses 24 --shapes 2 --seed 3 --random-poses 0 --motion " +
                                 Cmu0101() + " -o " + ShellQuote(dir.path / "frames"));
  ASSERT_EQ(frames.code, 0) << frames.err;
  const fs::path other = SharedData() / "bvh" / "xia_style" / "depressed_18_000.bvh";
  const CliRun held = RunMocap("scape synth" + mh + " --poses 4 --shapes 0 --seed 4 --random-poses 0 --motion " +
                               ShellQuote(other) + " -o " + ShellQuote(dir.path / "held"));
  ASSERT_EQ(held.code, 0) << held.err;
  auto train = [&](const fs::path& poses) {
    const CliRun r = RunMocap("scape train" + mh + " --poses " + ShellQuote(poses) + " --shapes " +
                              ShellQuote(dir.path / "frames" / "shapes") + " --test-poses " +
                              ShellQuote(dir.path / "held" / "poses") + " -o " + ShellQuote(dir.path / "m.scape"));
    EXPECT_EQ(r.code, 0) << r.err;
    std::printf("%s", r.out.c_str());
    return ParseHeldOut(r.out);
  };
  const HeldOutErrors motion = train(dir.path / "frames" / "poses"), mixed = train(t.sets / "a" / "poses");
  ASSERT_GT(motion.rigid, 0.0);
  // Measured: rigid parts mean 0.621 dm; learned 0.142 from motion frames, 0.568 from set a (the
  // same seed and motion, every other pose random).
  EXPECT_LT(motion.learned, 0.5 * motion.rigid);
  EXPECT_EQ(mixed.rigid, motion.rigid);  // the same held-out meshes
  EXPECT_GT(mixed.learned, motion.learned);
  // The per-part line: all 20 parts, largest learned error first, the overall means in their range.
  ASSERT_EQ(motion.parts.size(), 20u);
  double low = motion.parts.back().second, high = motion.parts.front().second, rigid_low = 1e9, rigid_high = 0;
  for (size_t i = 0; i < motion.parts.size(); ++i) {
    if (i > 0) {
      EXPECT_LE(motion.parts[i].second, motion.parts[i - 1].second);
    }
    rigid_low = std::min(rigid_low, motion.parts[i].first);
    rigid_high = std::max(rigid_high, motion.parts[i].first);
  }
  EXPECT_LE(high, motion.learned_max);
  EXPECT_GT(motion.learned, low);
  EXPECT_LT(motion.learned, high);
  EXPECT_GT(motion.rigid, rigid_low);
  EXPECT_LT(motion.rigid, rigid_high);
}

// Issue 14's held-out criterion on motions that training never saw, of another studio and
// skeleton: 32 frames of four motions (CMU, Xia, PyMO, Mixamo) against 8 frames of the two
// Bandai-Namco ones. Measured: rigid parts mean 0.670 dm, learned 0.199 (before the retarget took
// a standing frame as Bandai-Namco's reference pose, its thighs turned 107 to 170 degrees about
// themselves and the learned error was above 0.5 of rigid).
TEST(ScapeTrain, MotionFramesOfFourMotionsGeneralizeToBandaiNamco) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("scape_bandai");
  const std::string mh = " --makehuman " + ShellQuote(MakeHumanDir());
  const fs::path bvh = SharedData() / "bvh";
  std::string motions;
  for (const char* m : {"cmu_cgspeed/01_01.bvh", "xia_style/depressed_18_000.bvh", "pymo/AV_8Walk_Meredith_HVHA_Rep1.bvh",
                        "mixamo/test_freebvh.bvh"})
    motions += " --motion " + ShellQuote(bvh / m);
  const CliRun frames = RunMocap("scape synth" + mh + " --poses 32 --shapes 2 --seed 3 --random-poses 0" + motions +
                                 " -o " + ShellQuote(dir.path / "frames"));
  ASSERT_EQ(frames.code, 0) << frames.err;
  const CliRun held = RunMocap("scape synth" + mh + " --poses 8 --shapes 0 --seed 4 --random-poses 0 --motion " +
                               ShellQuote(bvh / "bandai_namco/dataset-1_bow_masculinity_001.bvh") + " --motion " +
                               ShellQuote(bvh / "bandai_namco/dataset-2_wave-left-hand_active_011.bvh") + " -o " +
                               ShellQuote(dir.path / "held"));
  ASSERT_EQ(held.code, 0) << held.err;
  const CliRun r = RunMocap("scape train" + mh + " --poses " + ShellQuote(dir.path / "frames" / "poses") + " --shapes " +
                            ShellQuote(dir.path / "frames" / "shapes") + " --test-poses " +
                            ShellQuote(dir.path / "held" / "poses") + " -o " + ShellQuote(dir.path / "m.scape"));
  ASSERT_EQ(r.code, 0) << r.err;
  std::printf("%s", r.out.c_str());
  const HeldOutErrors e = ParseHeldOut(r.out);
  ASSERT_GT(e.rigid, 0.0);
  EXPECT_LT(e.learned, 0.5 * e.rigid);
}

TEST(ScapeTrain, HeldOutShapesMixTargetsTrainingNeverSaw) {
  MOCAP_REQUIRE_SHARED();
  const ScapeData& t = Sets();
  ASSERT_TRUE(t.synthesized);
  const nlohmann::json a = ParseJson(ReadText(t.sets / "a" / "manifest.json"));
  const nlohmann::json b = ParseJson(ReadText(t.sets / "b" / "manifest.json"));
  std::set<std::string> trained;
  for (const auto& s : a["shapes"]) {
    for (const auto& name : s["targets"]) trained.insert(name.get<std::string>());
  }
  for (const auto& s : b["shapes"]) {
    for (const auto& name : s["targets"]) EXPECT_EQ(trained.count(name.get<std::string>()), 0u) << name;
  }
}

TEST(ScapeTrain, FitRecoversATrainingBodyAndEvalWritesIt) {
  MOCAP_REQUIRE_SHARED();
  const ScapeData& t = Model();
  ASSERT_EQ(t.train.code, 0) << t.train.err;
  const fs::path body = t.sets / "a" / "shapes" / "shape_0002.obj", coeffs = t.dir.path / "c.json";
  const CliRun fit =
      RunMocap("scape fit " + ShellQuote(t.model) + " --mesh " + ShellQuote(body) + " --json -o " + ShellQuote(coeffs));
  ASSERT_EQ(fit.code, 0) << fit.err;
  const nlohmann::json j = ParseJson(fit.out);
  ASSERT_TRUE(j.is_object()) << fit.out;
  std::smatch k;
  ASSERT_TRUE(std::regex_search(t.train.out, k, std::regex(R"(bodies in [0-9.]+ s, ([0-9]+) components)")));
  EXPECT_EQ(j["shape"].size(), std::stoul(k[1]));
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
  const ScapeData& t = Model();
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
  const ScapeData& t = Model();
  ASSERT_EQ(t.train.code, 0) << t.train.err;
  const fs::path bad = t.dir.path / "bad.json";
  WriteText(bad, R"({"shape": [0.1, "x"]})");
  const CliRun shape = RunMocap("scape eval " + ShellQuote(t.model) + " --shape " + ShellQuote(bad) + " -o " +
                                ShellQuote(t.dir.path / "x.obj"));
  EXPECT_EQ(shape.code, 3);
  EXPECT_NE(shape.err.find("/shape/1"), std::string::npos) << shape.err;
  EXPECT_FALSE(fs::exists(t.dir.path / "x.obj"));
  EXPECT_EQ(RunMocap("scape eval " + ShellQuote(t.model) + " -o " + ShellQuote(t.dir.path / "x.fbx")).code, 2);
  EXPECT_EQ(RunMocap("scape eval " + ShellQuote(t.model) + " --vat-offsets -o " + ShellQuote(t.dir.path / "x.pc2")).code, 2);
  EXPECT_FALSE(fs::exists(t.dir.path / "x.pc2"));
  WriteText(t.dir.path / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const CliRun mesh = RunMocap("scape fit " + ShellQuote(t.model) + " --mesh " + ShellQuote(t.dir.path / "tri.obj"));
  EXPECT_EQ(mesh.code, 3);
  EXPECT_NE(mesh.err.find("tri.obj:1:1: error: 3 vertices"), std::string::npos) << mesh.err;
  EXPECT_EQ(RunMocap("scape eval " + ShellQuote(t.dir.path / "none.scape") + " -o " + ShellQuote(t.dir.path / "y.obj")).code, 4);
}

// A folder `name` of t.dir with poses/ holding links to `poses` and, unless `manifest` is null, a
// manifest.json.
fs::path PoseFolder(const ScapeData& t, const std::string& name, const std::vector<std::pair<fs::path, std::string>>& poses,
                    const nlohmann::json* manifest) {
  const fs::path at = t.dir.path / name;
  fs::create_directories(at / "poses");
  for (const auto& [target, link] : poses) fs::create_symlink(target, at / "poses" / link);
  if (manifest) WriteText(at / "manifest.json", manifest->dump());
  return at;
}

TEST(ScapeTrain, TemplateComesFromTheManifestWithoutMakeHuman) {
  MOCAP_REQUIRE_SHARED();
  const ScapeData& t = Sets();
  ASSERT_TRUE(t.synthesized);
  const fs::path a = t.sets / "a", b = t.sets / "b";
  const nlohmann::json manifest = ParseJson(ReadText(b / "manifest.json"));
  ASSERT_TRUE(manifest.contains("makehuman")) << manifest.dump();
  EXPECT_EQ(fs::path(manifest["makehuman"].get<std::string>()), t.sets / "mh_b");  // absolute, as synth read it
  // b's two motion poses with their manifest entries, and a pose of a that b's manifest does not list.
  const fs::path mixed = PoseFolder(t, "mixed",
                                    {{b / "poses" / "pose_0000.obj", "pose_0000.obj"},
                                     {b / "poses" / "pose_0002.obj", "pose_0002.obj"},
                                     {a / "poses" / "pose_0001.obj", "unlisted.obj"}},
                                    &manifest);
  const CliRun r = RunMocap("scape train --poses " + ShellQuote(mixed / "poses") + " --shapes " + ShellQuote(b / "shapes") +
                            " -o " + ShellQuote(mixed / "m.scape"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("template: 13380 vertices, 26756 triangles, 20 parts"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("): 2 from the manifest, 1 by per-part Procrustes"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(mixed / "m.scape"));
}

TEST(ScapeTrain, TemplateFolderMissingEverywhereIsAUsageError) {
  MOCAP_REQUIRE_SHARED();
  const ScapeData& t = Sets();
  ASSERT_TRUE(t.synthesized);
  const fs::path b = t.sets / "b";
  const std::vector<std::pair<fs::path, std::string>> one = {{b / "poses" / "pose_0000.obj", "pose_0000.obj"}};
  const std::string rest = " --shapes " + ShellQuote(b / "shapes") + " -o " + ShellQuote(t.dir.path / "z.scape");
  const fs::path bare = PoseFolder(t, "bare", one, nullptr);
  const CliRun none = RunMocap("scape train --poses " + ShellQuote(bare / "poses") + rest);
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.err.find("no --makehuman, and no manifest beside --poses"), std::string::npos) << none.err;
  nlohmann::json manifest = ParseJson(ReadText(b / "manifest.json"));
  manifest.erase("makehuman");
  const fs::path old = PoseFolder(t, "old", one, &manifest);
  const CliRun unrecorded = RunMocap("scape train --poses " + ShellQuote(old / "poses") + rest);
  EXPECT_EQ(unrecorded.code, 2);
  EXPECT_NE(unrecorded.err.find((old / "manifest.json").string() + " has no /makehuman"), std::string::npos) << unrecorded.err;
  EXPECT_FALSE(fs::exists(t.dir.path / "z.scape"));
}

TEST(ScapeTrain, ManifestErrorsAreLocated) {
  MOCAP_REQUIRE_SHARED();
  const ScapeData& t = Sets();
  ASSERT_TRUE(t.synthesized);
  const fs::path b = t.sets / "b";
  const std::vector<std::pair<fs::path, std::string>> one = {{b / "poses" / "pose_0000.obj", "pose_0000.obj"}};
  const std::string rest = " --shapes " + ShellQuote(b / "shapes") + " -o " + ShellQuote(t.dir.path / "z.scape");
  nlohmann::json manifest = ParseJson(ReadText(b / "manifest.json"));
  nlohmann::json typed = manifest;
  typed["makehuman"] = 7;
  const fs::path number = PoseFolder(t, "number", one, &typed);
  const CliRun r = RunMocap("scape train --poses " + ShellQuote(number / "poses") + rest);
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find((number / "manifest.json").string() + ": error[BODY008]: /makehuman:"), std::string::npos) << r.err;
  nlohmann::json renamed = manifest;
  renamed["joints"][5] = "not-a-joint";
  const fs::path joint = PoseFolder(t, "joint", one, &renamed);
  const CliRun n = RunMocap("scape train --poses " + ShellQuote(joint / "poses") + rest);
  EXPECT_EQ(n.code, 3);
  EXPECT_NE(n.err.find((joint / "manifest.json").string() + ": error[BODY008]: /joints/5: does not match joint 5"),
            std::string::npos)
      << n.err;
  manifest["poses"][0]["rotations"][3] = {2, 0, 0, 0};
  const fs::path rotation = PoseFolder(t, "rotation", one, &manifest);
  const CliRun q = RunMocap("scape train --poses " + ShellQuote(rotation / "poses") + rest);
  EXPECT_EQ(q.code, 3);
  EXPECT_NE(q.err.find((rotation / "manifest.json").string() + ": error[BODY008]: /poses/0/rotations/3: not a unit quaternion"),
            std::string::npos)
      << q.err;
  EXPECT_FALSE(fs::exists(t.dir.path / "z.scape"));
}

TEST(ScapeTrain, ProcrustesRotationsStillBeatRigidPartsOnHeldOutPoses) {
  MOCAP_REQUIRE_SHARED();
  const ScapeData& t = Sets();
  ASSERT_TRUE(t.synthesized);
  const fs::path a = t.sets / "a", b = t.sets / "b";
  // Three shapes only: the shape model is not what this test measures.
  const CliRun r = RunMocap("scape train --procrustes --poses " + ShellQuote(a / "poses") + " --shapes " +
                            ShellQuote(b / "shapes") + " --test-poses " + ShellQuote(b / "poses") + " -o " +
                            ShellQuote(t.dir.path / "procrustes.scape"));
  std::printf("%s", r.out.c_str());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("): 0 from the manifest, 24 by per-part Procrustes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("): 0 from the manifest, 2 by per-part Procrustes"), std::string::npos) << r.out;  // held out
  std::smatch m;
  const std::regex held(R"(held-out poses \(2\): rigid parts mean ([0-9.e+-]+) max [0-9.e+-]+, learned mean ([0-9.e+-]+))");
  ASSERT_TRUE(std::regex_search(r.out, m, held)) << r.out;
  const double rigid = std::stod(m[1]), learned = std::stod(m[2]);
  EXPECT_GT(rigid, 0.0);
  // --procrustes estimates the held-out poses' rotations too, so both models are measured with
  // each part's best rigid fit. Measured: rigid mean 0.383 dm, learned 0.0893. (Driven by the
  // manifest's rotations instead, this model does worse: rigid 0.710, learned 0.555; half of a's
  // poses are random ones, which turn joints inside a part, and the part's fit takes those in.)
  EXPECT_LT(learned, 0.5 * rigid);
}

// Frames 5 to 8 of 01_01.bvh (Frame Time .0083333) through eval to `out` (and to .pc2 as the
// reference); the .pc2's frames, or nothing after a failure.
std::optional<formats::VertexCache> EvalWalk(const ScapeData& t, const fs::path& out, const std::string& options = "") {
  const fs::path pc2 = t.dir.path / "walk_5_8.pc2";
  for (const fs::path& o : {out, pc2}) {
    const CliRun r = RunMocap("scape eval " + ShellQuote(t.model) + " --pose " + Cmu0101() + " --frames 5:8 -o " +
                              ShellQuote(o) + (o == out ? options : ""));
    EXPECT_EQ(r.code, 0) << r.err;
    if (r.code != 0) return std::nullopt;
  }
  auto cache = formats::ReadPc2(pc2.string(), {});
  EXPECT_TRUE(cache.ok()) << cache.diagnostics.FormatAll();
  if (!cache.ok()) return std::nullopt;
  EXPECT_EQ(cache.value->frame_count(), 4u);
  return std::move(*cache.value);
}
// eval's .obj of the model's mean shape in the rest pose.
auto MeanBodyAtRest(const ScapeData& t) {
  const fs::path obj = t.dir.path / "mean_rest.obj";
  EXPECT_EQ(RunMocap("scape eval " + ShellQuote(t.model) + " -o " + ShellQuote(obj)).code, 0);
  return formats::ReadObj(obj.string());
}

std::vector<double> WalkTimes() { return {5 * 0.0083333, 6 * 0.0083333, 7 * 0.0083333, 8 * 0.0083333}; }

// glTF positions are float(0.1 x the dm value): the scale's rounding, half a float ulp.
void ExpectMetresOfDecimetres(std::span<const float> metres, std::span<const float> dm, ErrorStats& stats) {
  ASSERT_EQ(metres.size(), dm.size());
  for (size_t i = 0; i < dm.size(); ++i) {
    const double expected = 0.1 * static_cast<double>(dm[i]);
    stats.Add(std::abs(metres[i] - expected) / (std::abs(expected) + 1e-30), "value " + std::to_string(i));
  }
}

TEST(ScapeTrain, EvalToGlbIsValidatorCleanAndPlaysThePc2FramesInMetres) {
  MOCAP_REQUIRE_SHARED();
  const ScapeData& t = Model();
  ASSERT_EQ(t.train.code, 0) << t.train.err;
  const fs::path glb = t.dir.path / "walk.glb";
  const auto pc2 = EvalWalk(t, glb);
  ASSERT_TRUE(pc2);
  const std::vector<double> times = WalkTimes();
  const auto readings = ReadGltfIndependently(t.dir.path, {{glb, times}});
  ASSERT_EQ(readings.size(), 1u);
  ExpectCleanReading(readings[0]);
  std::printf("validator: %s\n", readings[0]["validator"].dump().c_str());
  ErrorStats three, ours;
  for (size_t f = 0; f < times.size(); ++f) {
    const nlohmann::json& shown = readings[0]["visible_meshes"][f];
    ASSERT_EQ(shown.size(), 1u) << "t = " << times[f];
    EXPECT_EQ(shown[0]["node"], f);
    std::vector<float> read;
    for (const auto& x : shown[0]["positions"]) read.push_back(static_cast<float>(x.get<double>()));
    ExpectMetresOfDecimetres(read, pc2->Frame(f), three);
  }
  const auto asset = formats::ReadGltfFile(glb.string(), {});
  ASSERT_TRUE(asset.ok()) << asset.diagnostics.FormatAll();
  ASSERT_EQ(asset.value->primitives.size(), times.size());
  const auto rest = MeanBodyAtRest(t);
  ASSERT_TRUE(rest.ok()) << rest.diagnostics.FormatAll();
  size_t normals_off = 0, same_as_next = 0;
  for (size_t f = 0; f < times.size(); ++f) {
    const skin::Mesh& g = asset.value->primitives[f].geometry;
    ExpectMetresOfDecimetres(g.positions, pc2->Frame(f), ours);
    EXPECT_EQ(g.triangles, rest.value->mesh.triangles);  // dm -> m turns nothing: the same winding
    // The frame's own normals: the area-weighted normals of the .pc2's frame (dm -> m: the same).
    skin::Mesh m;
    m.positions.assign(pc2->Frame(f).begin(), pc2->Frame(f).end());
    m.triangles = g.triangles;
    skin::ComputeVertexNormals(m);
    ASSERT_EQ(g.normals.size(), m.normals.size());
    for (size_t i = 0; i < m.normals.size(); ++i) normals_off += g.normals[i] != m.normals[i];
    if (f + 1 < times.size()) same_as_next += g.normals == asset.value->primitives[f + 1].geometry.normals;
  }
  std::printf("glb vs pc2 / 10: three.js max relative %.3g, ours %.3g\n", three.max, ours.max);
  EXPECT_LE(three.max, 0x1p-24) << three.Summary();
  EXPECT_LE(ours.max, 0x1p-24) << ours.Summary();
  EXPECT_EQ(normals_off, 0u);
  EXPECT_EQ(same_as_next, 0u);  // each frame has normals of its own
  std::printf("walk.glb: %ju bytes for 4 frames of 13380 vertices\n", static_cast<uintmax_t>(fs::file_size(glb)));
}

#ifdef MOCAP_HAVE_OPENEXR
TEST(ScapeTrain, EvalToExrReadsBackAsThePc2) {
  MOCAP_REQUIRE_SHARED();
  const ScapeData& t = Model();
  ASSERT_EQ(t.train.code, 0) << t.train.err;
  const fs::path exr = t.dir.path / "walk.exr";
  const auto pc2 = EvalWalk(t, exr, " --vat-normals");
  ASSERT_TRUE(pc2);
  formats::VatInfo info;
  auto vat = formats::ReadVat(exr.string(), {}, &info);
  ASSERT_TRUE(vat.ok()) << vat.diagnostics.FormatAll();
  EXPECT_EQ(vat.value->positions, pc2->positions);  // float texels: exact
  ASSERT_EQ(info.times_s.size(), 4u);
  for (size_t f = 0; f < 4; ++f) EXPECT_EQ(info.times_s[f], WalkTimes()[f]);
  EXPECT_NEAR(info.fps, 1 / 0.0083333, 1e-9);
  ASSERT_EQ(vat.value->normals.size(), pc2->positions.size());
  // OpenEXR's own reader: texel (v % width, f * rows_per_frame + v / width).
  std::string error;
  const ExrImage image = ReadExrRgb(exr, error);
  ASSERT_EQ(error, "");
  ASSERT_EQ(static_cast<uint32_t>(image.width), info.width);
  size_t mismatches = 0;
  for (size_t f = 0; f < 4; ++f) {
    for (size_t v = 0; v < 13380; ++v) {
      const size_t texel = (f * info.rows_per_frame + v / info.width) * info.width + v % info.width;
      for (size_t c = 0; c < 3; ++c) mismatches += image.rgb[3 * texel + c] != pc2->positions[3 * (f * 13380 + v) + c];
    }
  }
  EXPECT_EQ(mismatches, 0u);
  // Offsets from the body in the rest pose (eval's .obj of the same shape): (p - rest) + rest
  // rounds twice in float, within 2 ulp of the largest coordinate (< 16 dm).
  const fs::path offsets = t.dir.path / "walk_offsets.exr";
  ASSERT_TRUE(EvalWalk(t, offsets, " --vat-offsets"));
  const auto rest = MeanBodyAtRest(t);
  ASSERT_TRUE(rest.ok()) << rest.diagnostics.FormatAll();
  auto from_rest = formats::ReadVat(offsets.string(), rest.value->mesh.positions, &info);
  ASSERT_TRUE(from_rest.ok()) << from_rest.diagnostics.FormatAll();
  EXPECT_TRUE(info.offsets_from_rest);
  ASSERT_EQ(from_rest.value->positions.size(), pc2->positions.size());
  ErrorStats e;
  for (size_t i = 0; i < pc2->positions.size(); ++i) e.Add(std::abs(from_rest.value->positions[i] - pc2->positions[i]), "value " + std::to_string(i));
  EXPECT_LE(e.max, 2 * 0x1p-19) << e.Summary();  // ulp(16) = 2^-19
}
#endif  // MOCAP_HAVE_OPENEXR

}  // namespace
}  // namespace mocap::test
