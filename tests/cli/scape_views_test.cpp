// SPDX-License-Identifier: MIT
// mocap scape render / fit --silhouette / measure / reshape on a small model trained through the
// CLI once per build (2 poses and 10 shapes, 6 components; the library tests in tests/body carry
// the acceptance figures of issue 16).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>

#include "cached_fixture.h"
#include "cli_run.h"
#include "mocap/body/body_image.h"
#include "mocap/body/camera.h"
#include "mocap/formats/vertex_cache.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

void WriteText(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

struct Model {
  TempDirGuard dir{"scape_views"};  // this process's outputs
  fs::path model, shapes;           // in the fixture made once per build (read-only); empty on failure
};

// Trained once per build (cached_fixture.h); the template's box is x -5..5, y -8.2..8.5,
// z -1..3.2 (dm).
const Model& Trained() {
  static Model m;
  static const bool done = [] {
    const fs::path fixture = CachedFixture("scape_views_v1", [](const fs::path& dir) {
      const CliRun synth = RunMocap("scape synth --makehuman " + ShellQuote(SharedData() / "body_models" / "makehuman") +
                                    " --poses 2 --shapes 10 --seed 5 -o " + ShellQuote(dir / "set"));
      EXPECT_EQ(synth.code, 0) << synth.err;
      const CliRun train = RunMocap("scape train --poses " + ShellQuote(dir / "set" / "poses") + " --shapes " +
                                    ShellQuote(dir / "set" / "shapes") + " --components 6 -o " + ShellQuote(dir / "m.scape"));
      EXPECT_EQ(train.code, 0) << train.err;
      return synth.code == 0 && train.code == 0;
    });
    if (!fixture.empty()) {
      m.model = fixture / "m.scape";
      m.shapes = fixture / "set" / "shapes";
    }
    return true;
  }();
  (void)done;
  return m;
}

#define MOCAP_REQUIRE_MODEL() \
  MOCAP_REQUIRE_SHARED();     \
  ASSERT_FALSE(Trained().model.empty()) << "the model could not be made"

// An orthographic 512-pixel camera around the vertical (yaw degrees; 0 looks at the body's front).
fs::path Camera(const std::string& name, double yaw) {
  const double a = yaw * 3.14159265358979323846 / 180;
  const body::Camera c = body::OrthographicCamera(Vec3(-std::sin(a), 0, -std::cos(a)), Vec3::UnitY(), Vec3(0, 0.16, 1.1),
                                                  27, 512, 512);
  const fs::path p = Trained().dir.path / (name + ".json");
  WriteText(p, body::CameraJsonText(c));
  return p;
}

std::vector<double> ObjPositions(const fs::path& p) {
  const auto obj = formats::ReadObj(p.string());
  EXPECT_TRUE(obj.ok()) << obj.diagnostics.FormatAll();
  return obj.ok() ? std::vector<double>(obj.value->mesh.positions.begin(), obj.value->mesh.positions.end())
                  : std::vector<double>{};
}

// Mean vertex distance after the best translation, and the height along y.
std::pair<double, double> ShapeError(const std::vector<double>& a, const std::vector<double>& b) {
  const size_t n = a.size() / 3;
  Vec3 offset = Vec3::Zero();
  double lo = 1e300, hi = -1e300;
  for (size_t v = 0; v < n; ++v) {
    offset += (Eigen::Map<const Vec3>(&a[3 * v]) - Eigen::Map<const Vec3>(&b[3 * v])) / static_cast<double>(n);
    lo = std::min(lo, a[3 * v + 1]), hi = std::max(hi, a[3 * v + 1]);
  }
  double mean = 0;
  for (size_t v = 0; v < n; ++v)
    mean += (Eigen::Map<const Vec3>(&a[3 * v]) - Eigen::Map<const Vec3>(&b[3 * v]) - offset).norm() / static_cast<double>(n);
  return {mean, hi - lo};
}

TEST(ScapeViews, RenderedSilhouettesFitBackAndRenderTheSame) {
  MOCAP_REQUIRE_MODEL();
  const fs::path d = Trained().dir.path, model = Trained().model;
  WriteText(d / "truth.json", R"({"shape": [2, -1.5, 1, 0.5, -0.5, 0.2]})");
  std::string views;
  for (const auto& [name, yaw] : {std::pair{"front", 0.0}, std::pair{"side", 90.0}}) {
    const fs::path camera = Camera(name, yaw), png = d / (std::string(name) + ".png");
    const CliRun r = RunMocap("scape render " + ShellQuote(model) + " --shape " + ShellQuote(d / "truth.json") +
                              " --camera " + ShellQuote(camera) + " -o " + ShellQuote(png) + " --preview " +
                              ShellQuote(d / (std::string(name) + "_shaded.png")));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find(": 512 x 512, "), std::string::npos) << r.out;
    views += " --silhouette " + ShellQuote(camera) + " " + ShellQuote(png);
  }
  const CliRun fit = RunMocap("scape fit " + ShellQuote(model) + views + " --json -o " + ShellQuote(d / "fit.json"));
  ASSERT_EQ(fit.code, 0) << fit.err;
  const nlohmann::json j = ParseJson(fit.out);
  ASSERT_TRUE(j.is_object()) << fit.out;
  EXPECT_TRUE(j["ok"].get<bool>());
  EXPECT_EQ(j["shape"].size(), 6u);
  ASSERT_EQ(j["views"].size(), 2u);
  for (const auto& v : j["views"]) EXPECT_GT(v["iou"].get<double>(), 0.97) << v;
  // The fitted body against the truth, both written by eval.
  for (const char* which : {"truth", "fit"}) {
    const CliRun e = RunMocap("scape eval " + ShellQuote(model) + " --shape " + ShellQuote(d / (std::string(which) + ".json")) +
                              " -o " + ShellQuote(d / (std::string(which) + ".obj")));
    ASSERT_EQ(e.code, 0) << e.err;
  }
  const auto [error, height] = ShapeError(ObjPositions(d / "fit.obj"), ObjPositions(d / "truth.obj"));
  std::printf("cli silhouette fit, 2 views: mean vertex error %.4f dm (%.3f%% of %.2f dm)\n", error, 100 * error / height, height);
  EXPECT_LT(error, 0.02 * height);
  // render applies the fit's placement: its silhouette is the image it was fitted to, nearly.
  const CliRun again = RunMocap("scape render " + ShellQuote(model) + " --shape " + ShellQuote(d / "fit.json") +
                                " --camera " + ShellQuote(d / "front.json") + " -o " + ShellQuote(d / "refit.png"));
  ASSERT_EQ(again.code, 0) << again.err;
  const auto a = body::LoadSilhouettePng((d / "front.png").string()), b = body::LoadSilhouettePng((d / "refit.png").string());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NEAR(body::MaskIoU(*a.value, *b.value), j["views"][0]["iou"].get<double>(), 1e-12);
}

TEST(ScapeViews, FitPoseFindsATurnedArmAndRenderPosesTheBody) {
  MOCAP_REQUIRE_MODEL();
  const fs::path d = Trained().dir.path, model = Trained().model;
  const std::vector<std::pair<const char*, double>> cameras = {{"p0", 0.0}, {"p45", 45.0}, {"p90", 90.0}, {"p135", 135.0}};
  // A pose file as fit --fit-pose writes it: the rest pose from a fit to rest-pose views, then the
  // left upper arm turned by 20 degrees about its own x axis.
  WriteText(d / "rest_shape.json", R"({"shape": [1, -1, 0.5, 0, 0, 0]})");
  std::string rest_views;
  for (const auto& [name, yaw] : cameras) {
    const fs::path png = d / (std::string(name) + "_rest.png");
    ASSERT_EQ(RunMocap("scape render " + ShellQuote(model) + " --shape " + ShellQuote(d / "rest_shape.json") +
                       " --camera " + ShellQuote(Camera(name, yaw)) + " -o " + ShellQuote(png)).code, 0);
    rest_views += " --silhouette " + ShellQuote(d / (std::string(name) + ".json")) + " " + ShellQuote(png);
  }
  // (One coarse level of a few steps: only the file's form matters here.)
  const CliRun rest = RunMocap("scape fit " + ShellQuote(model) + rest_views + " --fit-pose --levels 1 --iterations 3 --json");
  ASSERT_EQ(rest.code, 0) << rest.err;
  nlohmann::json truth = ParseJson(rest.out);
  ASSERT_TRUE(truth.is_object() && truth.contains("pose") && truth.contains("fitted_joints")) << rest.out;
  EXPECT_GT(truth["fitted_joints"].size(), 10u);
  const auto& names = truth["pose"]["joints"];
  const auto arm = std::find(names.begin(), names.end(), "upperarm01.L");
  ASSERT_NE(arm, names.end());
  auto& q = truth["pose"]["rotations"][static_cast<size_t>(arm - names.begin())];
  const Quat turned = QuatFromWXYZ(q[0], q[1], q[2], q[3]) * Quat(Eigen::AngleAxisd(20 * kDegToRad, Vec3::UnitX()));
  q = {turned.w(), turned.x(), turned.y(), turned.z()};
  WriteText(d / "posed_truth.json", truth.dump());
  std::string views;
  for (const auto& [name, yaw] : cameras) {
    const fs::path png = d / (std::string(name) + "_posed.png");
    ASSERT_EQ(RunMocap("scape render " + ShellQuote(model) + " --shape " + ShellQuote(d / "posed_truth.json") +
                       " --camera " + ShellQuote(d / (std::string(name) + ".json")) + " -o " + ShellQuote(png)).code, 0);
    views += " --silhouette " + ShellQuote(d / (std::string(name) + ".json")) + " " + ShellQuote(png);
  }
  // Without --fit-pose the arm stays at rest; with it the fit finds it.
  const CliRun fixed = RunMocap("scape fit " + ShellQuote(model) + views + " --min-iou 0 --json");
  const CliRun fit = RunMocap("scape fit " + ShellQuote(model) + views + " --fit-pose --json -o " + ShellQuote(d / "posed_fit.json"));
  ASSERT_EQ(fixed.code, 0) << fixed.err;
  ASSERT_EQ(fit.code, 0) << fit.err;
  const nlohmann::json jf = ParseJson(fixed.out), j = ParseJson(fit.out);
  for (size_t v = 0; v < cameras.size(); ++v) {
    std::printf("cli pose fit, view %zu: IoU %.4f (%.4f at the rest pose)\n", v + 1, j["views"][v]["iou"].get<double>(),
                jf["views"][v]["iou"].get<double>());
    // The small model of this fixture (2 poses, 10 shapes) fits less closely than the library
    // tests' (which hold the 0.97 of issue 16): measured 0.966-0.980.
    EXPECT_GT(j["views"][v]["iou"].get<double>(), 0.95);
  }
  EXPECT_LT(jf["views"][0]["iou"].get<double>(), j["views"][0]["iou"].get<double>());
  // render poses the body as fitted: its silhouette has the fit's IoU against the image.
  ASSERT_EQ(RunMocap("scape render " + ShellQuote(model) + " --shape " + ShellQuote(d / "posed_fit.json") + " --camera " +
                     ShellQuote(d / "p0.json") + " -o " + ShellQuote(d / "posed_refit.png")).code, 0);
  const auto a = body::LoadSilhouettePng((d / "p0_posed.png").string());
  const auto b = body::LoadSilhouettePng((d / "posed_refit.png").string());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NEAR(body::MaskIoU(*a.value, *b.value), j["views"][0]["iou"].get<double>(), 1e-12);
  // A pose of another skeleton is refused with its JSON pointer.
  nlohmann::json bad = truth;
  bad["pose"]["joints"][0] = "nobody";
  WriteText(d / "bad_pose.json", bad.dump());
  const CliRun refused = RunMocap("scape render " + ShellQuote(model) + " --shape " + ShellQuote(d / "bad_pose.json") +
                                  " --camera " + ShellQuote(d / "p0.json") + " -o " + ShellQuote(d / "bad.png"));
  EXPECT_EQ(refused.code, 3) << refused.err;  // bad input
  EXPECT_NE(refused.err.find("/pose/joints/0: expected"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(d / "bad.png"));
}

TEST(ScapeViews, SilhouettesOfNoBodyAreRefusedOrFail) {
  MOCAP_REQUIRE_MODEL();
  const fs::path d = Trained().dir.path, model = Trained().model, front = Camera("front", 0), side = Camera("side", 90);
  body::BodyImage empty = body::BlankImage(512, 512), box = empty;
  for (int32_t y = 30; y < 480; ++y) {
    for (int32_t x = 150; x < 360; ++x) box.pixels[static_cast<size_t>(y * 512 + x)] = 1;
  }
  WriteText(d / "empty.png", body::EncodeGrayPng(empty, 255));
  WriteText(d / "box.png", body::EncodeGrayPng(box, 255));
  WriteText(d / "small.png", body::EncodeGrayPng(body::BlankImage(256, 256), 255));
  WriteText(d / "bad.json", R"({"width": 512, "height": 512, "P": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0]})");
  auto fit = [&](const fs::path& camera1, const fs::path& image1, const fs::path& image2) {
    return RunMocap("scape fit " + ShellQuote(model) + " --silhouette " + ShellQuote(camera1) + " " + ShellQuote(image1) +
                    " --silhouette " + ShellQuote(side) + " " + ShellQuote(image2) + " -o " + ShellQuote(d / "c.json"));
  };
  const CliRun no_body = fit(front, d / "empty.png", d / "box.png");
  EXPECT_EQ(no_body.code, 3);
  EXPECT_NE(no_body.err.find("empty.png: error: the silhouette is empty (no nonzero pixel)"), std::string::npos) << no_body.err;
  const CliRun size = fit(front, d / "small.png", d / "box.png");
  EXPECT_EQ(size.code, 3);
  EXPECT_NE(size.err.find("small.png: error: the image is 256 x 256, its camera 512 x 512"), std::string::npos) << size.err;
  const CliRun camera = fit(d / "bad.json", d / "box.png", d / "box.png");
  EXPECT_EQ(camera.code, 3);
  EXPECT_NE(camera.err.find("bad.json: error[BODY005]: /P: expected 12 numbers"), std::string::npos) << camera.err;
  const CliRun boxes = fit(front, d / "box.png", d / "box.png");
  EXPECT_EQ(boxes.code, 1) << boxes.out << boxes.err;
  EXPECT_NE(boxes.err.find("error: the fit failed: view "), std::string::npos) << boxes.err;
  EXPECT_FALSE(fs::exists(d / "c.json"));
  const CliRun both = RunMocap("scape fit " + ShellQuote(model) + " --mesh x.obj --silhouette a.json b.png");
  EXPECT_EQ(both.code, 2);
}

TEST(ScapeViews, ReshapedBodiesReachTheirMeasurementsAndReadBack) {
  MOCAP_REQUIRE_MODEL();
  const fs::path d = Trained().dir.path, model = Trained().model;
  const char* shapes[5] = {"[1, 0, 0]", "[-1.5, 0.5]", "[0, 2, -1]", "[0.5, -0.5, 0.5, 1]", "[]"};
  const char* sets[5] = {"--set height=+3% --set volume=+10%", "--set height=-2% --set volume=-5%",
                         "--set height=17.5 --set volume=+0%", "--set volume=+15%", "--set height=16 --set volume=60"};
  for (int i = 0; i < 5; ++i) {
    const fs::path in = d / ("in" + std::to_string(i) + ".json"), out = d / ("reshaped" + std::to_string(i) + ".obj");
    WriteText(in, std::string(R"({"shape": )") + shapes[i] + "}");
    const CliRun r = RunMocap("scape reshape " + ShellQuote(model) + " --shape " + ShellQuote(in) + " --shapes " +
                              ShellQuote(Trained().shapes) + " " + sets[i] + " --json -o " + ShellQuote(out));
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json j = ParseJson(r.out);
    ASSERT_TRUE(j.is_object()) << r.out;
    EXPECT_TRUE(j["reached"].get<bool>());
    // Read back and measured by `measure`, against the targets the reshape aimed at.
    const CliRun m = RunMocap("scape measure " + ShellQuote(out) + " --json");
    ASSERT_EQ(m.code, 0) << m.err;
    const nlohmann::json got = ParseJson(m.out);
    ASSERT_TRUE(got.is_object()) << m.out;
    EXPECT_TRUE(got["closed"].get<bool>());
    for (const auto& [name, target] : j["targets"].items()) {
      EXPECT_NEAR(got[name].get<double>() / target.get<double>(), 1, 0.005) << i << " " << name;  // issue 16: 0.5%
    }
    const double before = j["before"]["volume"].get<double>();
    if (std::string(sets[i]).find("volume=+10%") != std::string::npos) {
      EXPECT_NEAR(j["targets"]["volume"].get<double>(), 1.1 * before, 1e-9 * before);
    }
  }
  const CliRun bad = RunMocap("scape reshape " + ShellQuote(model) + " --shape " + ShellQuote(d / "in0.json") + " --shapes " +
                              ShellQuote(Trained().shapes) + " --set weight=70 -o " + ShellQuote(d / "x.obj"));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--set weight=70: expected NAME=VALUE with NAME height, volume, chest, waist or hips"), std::string::npos)
      << bad.err;
}

TEST(ScapeViews, MeasurePrintsTheFiguresAndTheirSections) {
  MOCAP_REQUIRE_SHARED();
  const fs::path base = SharedData() / "body_models" / "makehuman" / "base.obj";
  const CliRun m = RunMocap("scape measure " + ShellQuote(base));
  ASSERT_EQ(m.code, 0) << m.err;
  // base.obj holds helper geometry too (eyes, teeth, tights, joint cubes): not one closed surface.
  EXPECT_NE(m.out.find("volume: - (not closed: "), std::string::npos) << m.out;
  EXPECT_NE(m.out.find("waist: "), std::string::npos) << m.out;
  std::smatch h;
  ASSERT_TRUE(std::regex_search(m.out, h, std::regex("height: ([0-9.]+)"))) << m.out;
  const std::vector<double> p = ObjPositions(base);
  double lo = 1e300, hi = -1e300;
  for (size_t v = 0; 3 * v < p.size(); ++v) lo = std::min(lo, p[3 * v + 1]), hi = std::max(hi, p[3 * v + 1]);
  EXPECT_NEAR(std::stod(h[1]), hi - lo, 1e-6 * (hi - lo));
}

}  // namespace
}  // namespace mocap::test
