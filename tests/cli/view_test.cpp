// SPDX-License-Identifier: MIT
// mocap view: the page is one self-contained file (three.js inside, nothing fetched), and its
// data, decoded here from base64, holds the frames `mocap fk` computes. The page in a browser is
// tests/view/view_test.mjs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <regex>
#include <string>
#include <vector>

#include "cli_run.h"
#include "readback_util.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

fs::path CmuWalk() { return SharedData() / "bvh" / "cmu_cgspeed_max" / "131_01.bvh"; }

// The JSON element's text, or "" when the page has none.
std::string DataText(const std::string& html) {
  static const std::string kOpen = "<script type=\"application/json\" id=\"mocap-data\">";
  const size_t begin = html.find(kOpen);
  if (begin == std::string::npos) return {};
  const size_t end = html.find("</script>", begin);
  return end == std::string::npos ? std::string() : html.substr(begin + kOpen.size(), end - begin - kOpen.size());
}

std::vector<float> DecodeFloats(const std::string& b64) {
  std::string bytes;
  uint32_t bits = 0;
  int count = 0;
  for (const char c : b64) {
    const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const char* at = std::strchr(table, c);
    if (c == '=' || at == nullptr) break;
    bits = bits << 6 | static_cast<uint32_t>(at - table);
    if ((count += 6) >= 8) {
      count -= 8;
      bytes.push_back(static_cast<char>((bits >> count) & 0xff));
    }
  }
  std::vector<float> out(bytes.size() / 4);
  std::memcpy(out.data(), bytes.data(), out.size() * 4);
  return out;
}

// fk's positions of `frames` in the page's coordinates: glTF's axes (metres when the unit is known).
nlohmann::json FkInViewAxes(const fs::path& file, const std::string& frames) {
  const CliRun plain = RunMocap("fk " + ShellQuote(file) + " --frames 0");
  const bool metres = !ParseJson(plain.out)["meters_per_unit"].is_null();
  const CliRun run = RunMocap("fk " + ShellQuote(file) + " --frames " + frames +
                              " --out-up y --out-forward z --out-handedness right" + (metres ? " --out-units m" : ""));
  EXPECT_EQ(run.code, 0) << run.err;
  return ParseJson(run.out);
}

TEST(CliView, CmuWalkPageIsSelfContainedAndHoldsFksFrames) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("view_walk");
  const fs::path html_path = dir.path / "walk.html";
  const CliRun run = RunMocap("view " + ShellQuote(CmuWalk()) + " -o " + ShellQuote(html_path));
  ASSERT_EQ(run.code, 0) << run.err;
  const std::string html = ReadText(html_path);
  ASSERT_FALSE(html.empty());
  // Nothing to fetch: no script, link or image by URL, no import of a URL or file.
  EXPECT_FALSE(std::regex_search(html, std::regex(R"(<(script|link|img|iframe)[^>]*\s(src|href)\s*=)", std::regex::icase)));
  EXPECT_FALSE(std::regex_search(html, std::regex(R"(\bimport\s*(\(\s*)?["'`])")));
  EXPECT_FALSE(std::regex_search(html, std::regex(R"(\bfrom\s*["'`](https?:|\.|/))")));
  EXPECT_FALSE(std::regex_search(html, std::regex(R"(url\(\s*["']?https?:)", std::regex::icase)));
  // three.js inside, its exports gathered for the viewer, in one module.
  EXPECT_NE(html.find("Copyright 2010-2023 Three.js Authors"), std::string::npos);
  EXPECT_NE(html.find("const mocapThree={"), std::string::npos);
  EXPECT_NE(html.find("WebGLRenderer:"), std::string::npos);
  EXPECT_EQ(std::regex_search(html, std::regex(R"(<script type="module">)")), true);

  const nlohmann::json data = ParseJson(DataText(html));
  ASSERT_FALSE(data.is_discarded());
  const nlohmann::json fk = FkInViewAxes(CmuWalk(), "0,500,993");
  const auto joint_count = fk["joints"].size();
  const auto site_count = fk["end_sites"].size();
  EXPECT_EQ(joint_count, 31u);
  EXPECT_EQ(site_count, 7u);
  ASSERT_EQ(data["motions"].size(), 1u);
  const nlohmann::json& motion = data["motions"][0];
  EXPECT_EQ(motion["names"], fk["joints"]);
  EXPECT_EQ(data["frame_count"], 994);
  EXPECT_EQ(motion["frames"].size(), 994u);
  EXPECT_NEAR(data["frame_time"].get<double>(), fk["frame_time"].get<double>(), 1e-12);
  EXPECT_EQ(data["unit"], fk["meters_per_unit"].is_null() ? "as written in the file (its unit is unknown)" : "m");
  const std::vector<float> joints = DecodeFloats(motion["joints"]);
  const std::vector<float> sites = DecodeFloats(motion["sites"]);
  ASSERT_EQ(joints.size(), 994 * joint_count * 3);
  ASSERT_EQ(sites.size(), 994 * site_count * 3);
  EXPECT_EQ(motion["vertex_count"], 0);
  // Float32 of fk's doubles: within a float's rounding of metres-scale values.
  const int frames[3] = {0, 500, 993};
  double worst = 0;
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(motion["frames"][frames[k]], frames[k]);
    EXPECT_NEAR(motion["times"][frames[k]].get<double>(), fk["times"][k].get<double>(), 1e-12);
    for (size_t j = 0; j < joint_count; ++j) {
      for (size_t a = 0; a < 3; ++a) {
        const double got = joints[(static_cast<size_t>(frames[k]) * joint_count + j) * 3 + a];
        worst = std::max(worst, std::abs(got - fk["positions"][k][j][a].get<double>()));
      }
    }
    for (size_t e = 0; e < site_count; ++e) {
      for (size_t a = 0; a < 3; ++a) {
        const double got = sites[(static_cast<size_t>(frames[k]) * site_count + e) * 3 + a];
        worst = std::max(worst, std::abs(got - fk["end_sites"][e]["positions"][k][a].get<double>()));
      }
    }
  }
  EXPECT_LT(worst, 1e-4);
}

TEST(CliView, FramesSelectsWhatThePageHolds) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("view_frames");
  const fs::path html_path = dir.path / "part.html";
  const CliRun run = RunMocap("view " + ShellQuote(CmuWalk()) + " --frames 100:109 -o " + ShellQuote(html_path));
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json data = ParseJson(DataText(ReadText(html_path)));
  ASSERT_FALSE(data.is_discarded());
  EXPECT_EQ(data["frame_count"], 10);
  const nlohmann::json& motion = data["motions"][0];
  for (int i = 0; i < 10; ++i) EXPECT_EQ(motion["frames"][i], 100 + i);
  EXPECT_EQ(DecodeFloats(motion["joints"]).size(), 10u * 31 * 3);
}

// Side by side: a conversion to glTF beside the original; the glTF's frames are the ones at the
// original's times, and hold the same poses (in metres both, if the BVH's unit is known).
TEST(CliView, OtherMotionIsShownAtTheFirstsTimes) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("view_two");
  const fs::path glb = dir.path / "walk.glb", html_path = dir.path / "two.html";
  ASSERT_EQ(RunMocap("convert " + ShellQuote(CmuWalk()) + " " + ShellQuote(glb) + " --fps 30").code, 0);
  const CliRun run = RunMocap("view " + ShellQuote(CmuWalk()) + " " + ShellQuote(glb) + " --frames 0,120,480 -o " +
                              ShellQuote(html_path));
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json data = ParseJson(DataText(ReadText(html_path)));
  ASSERT_FALSE(data.is_discarded());
  ASSERT_EQ(data["motions"].size(), 2u);
  const nlohmann::json& other = data["motions"][1];
  EXPECT_EQ(other["label"], "walk.glb");
  // 120 fps frames 0, 120, 480 are at 0, 1 and 4 s: the 30 fps glTF's frames 0, 30 and 120.
  EXPECT_EQ(other["frames"], nlohmann::json::array({0, 30, 120}));
  const nlohmann::json fk = FkInViewAxes(glb, "0,30,120");
  const std::vector<float> joints = DecodeFloats(other["joints"]);
  ASSERT_EQ(joints.size(), 3 * fk["joints"].size() * 3);
  double worst = 0;
  for (size_t k = 0; k < 3; ++k) {
    for (size_t j = 0; j < fk["joints"].size(); ++j) {
      for (size_t a = 0; a < 3; ++a) {
        worst = std::max(worst, std::abs(joints[(k * fk["joints"].size() + j) * 3 + a] -
                                         fk["positions"][k][j][a].get<double>()));
      }
    }
  }
  EXPECT_LT(worst, 1e-4);
}

// --mesh: the page's vertices are the ones `mocap skin` writes for the same motion and mesh
// (CesiumMan driven by its own animation, glTF: metres, glTF's axes as the page's), decoded
// from the PC2 cache's bytes; its triangles index them.
TEST(CliView, MeshFramesAreTheSkinnedMeshOfMocapSkin) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("view_mesh");
  const fs::path glb = SharedData() / "gltf" / "CesiumMan" / "CesiumMan.glb";
  const fs::path html_path = dir.path / "mesh.html", pc2 = dir.path / "skin.pc2";
  const CliRun run = RunMocap("view " + ShellQuote(glb) + " --mesh " + ShellQuote(glb) + " -o " + ShellQuote(html_path));
  ASSERT_EQ(run.code, 0) << run.err;
  const CliRun skin = RunMocap("skin " + ShellQuote(glb) + " --mesh " + ShellQuote(glb) + " -o " + ShellQuote(pc2));
  ASSERT_EQ(skin.code, 0) << skin.err;
  std::string error;
  const DecodedCache cache = DecodePc2(ReadText(pc2), error);
  ASSERT_TRUE(error.empty()) << error;
  const nlohmann::json data = ParseJson(DataText(ReadText(html_path)));
  ASSERT_FALSE(data.is_discarded());
  EXPECT_EQ(data["unit"], "m");
  const nlohmann::json& motion = data["motions"][0];
  ASSERT_EQ(motion["vertex_count"], cache.points);
  ASSERT_EQ(motion["frames"].size(), cache.samples);
  const std::vector<float> vertices = DecodeFloats(motion["vertices"]);
  ASSERT_EQ(vertices.size(), cache.positions.size());
  double worst = 0;
  for (size_t i = 0; i < vertices.size(); ++i) worst = std::max(worst, double{std::abs(vertices[i] - cache.positions[i])});
  EXPECT_LT(worst, 1e-5);
  const std::vector<float> triangle_bits = DecodeFloats(motion["triangles"]);
  std::vector<uint32_t> triangles(triangle_bits.size());
  std::memcpy(triangles.data(), triangle_bits.data(), triangles.size() * 4);
  ASSERT_GT(triangles.size(), 0u);
  EXPECT_EQ(triangles.size() % 3, 0u);
  EXPECT_LT(*std::max_element(triangles.begin(), triangles.end()), cache.points);
}

TEST(CliView, ErrorsNameTheirCauseAndWriteNothing) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("view_errors");
  const fs::path out = dir.path / "out.html";
  const fs::path absent = dir.path / "absent.bvh";
  CliRun run = RunMocap("view " + ShellQuote(absent) + " -o " + ShellQuote(out));
  EXPECT_EQ(run.code, 4) << run.err;
  EXPECT_NE(run.err.find(absent.string()), std::string::npos) << run.err;
  run = RunMocap("view " + ShellQuote(CmuWalk()) + " --frames 5:2000 -o " + ShellQuote(out));
  EXPECT_EQ(run.code, 2) << run.err;
  EXPECT_NE(run.err.find("--frames"), std::string::npos) << run.err;
  run = RunMocap("view " + ShellQuote(CmuWalk()) + " --frames x -o " + ShellQuote(out));
  EXPECT_EQ(run.code, 2) << run.err;
  run = RunMocap("view " + ShellQuote(CmuWalk()) + " -o " + ShellQuote(dir.path / "out.png"));
  EXPECT_EQ(run.code, 2) << run.err;
  EXPECT_NE(run.err.find("OUT.html"), std::string::npos) << run.err;
  // 994 frames x 38 points x 3 values x 4 bytes = 453,264 bytes: over a 400,000-byte budget,
  // which holds 877 frames.
  run = RunMocap("view " + ShellQuote(CmuWalk()) + " --max-data-bytes 400000 -o " + ShellQuote(out));
  EXPECT_EQ(run.code, 3) << run.err;
  EXPECT_NE(run.err.find("453264 bytes"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("at most 877 frames"), std::string::npos) << run.err;
  EXPECT_EQ(RunMocap("view " + ShellQuote(CmuWalk()) + " --max-data-bytes 453264 --frames 0:9 -o " + ShellQuote(out)).code, 0);
  fs::remove(out);
  run = RunMocap("view " + ShellQuote(CmuWalk()) + " " + ShellQuote(absent) + " -o " + ShellQuote(out));
  EXPECT_EQ(run.code, 4) << run.err;
  EXPECT_NE(run.err.find(absent.string()), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace mocap::test
