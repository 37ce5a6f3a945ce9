// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "cli_run.h"

namespace mocap::test {
namespace {

// Hand-computed world positions of tests/data/cli/two_joints_hand_computed.bvh.
// Root: 6 channels (position, then Zrotation Xrotation Yrotation = Rz*Rx*Ry), Arm at OFFSET
// (0 10 0) with an End Site at (5 0 0).
//  row 0: rest                              Root (0,0,0)  Arm (0,10,0)   end (5,10,0)
//  row 1: Root at (1,2,3), Rz(90)           Root (1,2,3)  Arm (-9,2,3)   end (-9,7,3)
//  row 2: Arm Rz(90)                        Root (0,0,0)  Arm (0,10,0)   end (0,15,0)
//  row 3: Root Rz(90)*Rx(90)                Root (0,0,0)  Arm (0,0,10)   end (0,5,10)
struct Expected {
  double root[3], arm[3], end[3];
};
constexpr Expected kExpected[4] = {
    {{0, 0, 0}, {0, 10, 0}, {5, 10, 0}},
    {{1, 2, 3}, {-9, 2, 3}, {-9, 7, 3}},
    {{0, 0, 0}, {0, 10, 0}, {0, 15, 0}},
    {{0, 0, 0}, {0, 0, 10}, {0, 5, 10}},
};
constexpr double kTol = 1e-12;  // double FK of two joints: rounding of cos(90 deg) only

void ExpectPoint(const nlohmann::json& p, const double (&e)[3], const std::string& what) {
  ASSERT_TRUE(p.is_array() && p.size() == 3) << what << ": " << p;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(p[k].get<double>(), e[k], kTol) << what << " coordinate " << k;
}

TEST(CliFk, MatchesHandComputedPositions) {
  const CliRun run = RunMocap("fk " + ShellQuote(CliData("two_joints_hand_computed.bvh")));
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json j = ParseJson(run.out);
  ASSERT_FALSE(j.is_discarded()) << run.out;
  EXPECT_EQ(j["frames"], nlohmann::json({0, 1, 2, 3}));  // at most 12 frames: all of them
  EXPECT_EQ(j["joints"], nlohmann::json({"Root", "Arm"}));
  EXPECT_EQ(j["parents"], nlohmann::json({nullptr, "Root"}));
  ASSERT_EQ(j["positions"].size(), 4u);
  ASSERT_EQ(j["end_sites"].size(), 1u);
  EXPECT_EQ(j["end_sites"][0]["parent"], "Arm");
  for (int f = 0; f < 4; ++f) {
    ExpectPoint(j["positions"][f][0], kExpected[f].root, "root at row " + std::to_string(f));
    ExpectPoint(j["positions"][f][1], kExpected[f].arm, "arm at row " + std::to_string(f));
    ExpectPoint(j["end_sites"][0]["positions"][f], kExpected[f].end, "end site at row " + std::to_string(f));
  }
}

TEST(CliFk, OracleSchemaOnRequest) {
  const std::string path = CliData("two_joints_hand_computed.bvh").string();
  const CliRun run = RunMocap("fk " + ShellQuote(path) + " --schema oracle");
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json j = ParseJson(run.out);
  ASSERT_FALSE(j.is_discarded());
  for (const char* key : {"data", "frame_count", "frame_time", "frames", "joints", "parents", "positions", "end_sites"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["data"], path);  // the path as given
  EXPECT_EQ(j["frame_count"], 4);
  EXPECT_EQ(j["frame_time"].get<double>(), 0.0333333);
}

TEST(CliFk, FrameSelections) {
  const std::string in = ShellQuote(CliData("two_joints_hand_computed.bvh"));
  const auto frames_of = [&](const std::string& selection) {
    const CliRun run = RunMocap("fk " + in + " --frames " + selection);
    EXPECT_EQ(run.code, 0) << selection << ": " << run.err;
    const nlohmann::json j = ParseJson(run.out);
    EXPECT_EQ(j["positions"].size(), j["frames"].size());
    EXPECT_EQ(j["end_sites"][0]["positions"].size(), j["frames"].size());
    return j["frames"];
  };
  EXPECT_EQ(frames_of("all"), nlohmann::json({0, 1, 2, 3}));
  EXPECT_EQ(frames_of("3,1"), nlohmann::json({3, 1}));
  EXPECT_EQ(frames_of("1:2"), nlohmann::json({1, 2}));  // inclusive range
  EXPECT_EQ(frames_of("2:"), nlohmann::json({2, 3}));
  EXPECT_EQ(frames_of(":0"), nlohmann::json::array({0}));  // array(): clang reads json({0}) as null

  const CliRun run = RunMocap("fk " + in + " --frames 3,1");
  const nlohmann::json j = ParseJson(run.out);
  ExpectPoint(j["positions"][0][1], kExpected[3].arm, "first listed frame is row 3");
  ExpectPoint(j["positions"][1][1], kExpected[1].arm, "second listed frame is row 1");
}

TEST(CliFk, DefaultFramesAreTwelveSpreadFrames) {
  const TempDirGuard dir("fk_default");
  const auto walk = dir.path / "walk.bvh";
  ASSERT_EQ(RunMocap("demo " + ShellQuote(walk)).code, 0);  // 61 frames
  const CliRun run = RunMocap("fk " + ShellQuote(walk));
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json j = ParseJson(run.out);
  // round(i * 60 / 11), i = 0..11
  EXPECT_EQ(j["frames"], nlohmann::json({0, 5, 11, 16, 22, 27, 33, 38, 44, 49, 55, 60}));
  EXPECT_EQ(j["positions"].size(), 12u);
  EXPECT_EQ(j["positions"][0].size(), 21u);
  EXPECT_EQ(j["end_sites"].size(), 5u);
}

TEST(CliFk, EndSitesCanBeLeftOut) {
  const std::string in = ShellQuote(CliData("two_joints_hand_computed.bvh"));
  EXPECT_TRUE(ParseJson(RunMocap("fk " + in + " --end-sites").out).contains("end_sites"));
  const nlohmann::json j = ParseJson(RunMocap("fk " + in + " --no-end-sites").out);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_FALSE(j.contains("end_sites"));
  EXPECT_EQ(j["positions"].size(), 4u);
}

TEST(CliFk, DeclaredCountIsFrameCountAndEveryRowIsReachable) {
  // Frames: 2 with 3 rows present: frame_count is the declared value (oracle schema), the
  // default frames stay below it, and --frames can still ask for the extra row.
  const std::string in = ShellQuote(CliData("frames_header_too_small.bvh"));
  const nlohmann::json j = ParseJson(RunMocap("fk " + in + " --schema oracle").out);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["frame_count"], 2);
  EXPECT_EQ(j["loaded_frame_count"], 3);
  EXPECT_EQ(j["frames"], nlohmann::json({0, 1}));
  // The common schema counts the rows read and gives the declared count beside it.
  const nlohmann::json common = ParseJson(RunMocap("fk " + in).out);
  ASSERT_FALSE(common.is_discarded());
  EXPECT_EQ(common["frame_count"], 3);
  EXPECT_EQ(common["declared_frame_count"], 2);
  EXPECT_EQ(common["frames"], nlohmann::json({0, 1}));
  const nlohmann::json extra = ParseJson(RunMocap("fk " + in + " --frames 2").out);
  ASSERT_FALSE(extra.is_discarded());
  EXPECT_EQ(extra["positions"][0][0], nlohmann::json({2.0, 0.0, 0.0}));
}

// The common schema has the same keys for every format, and glTF takes --frames (frames of the
// sampled clip, which lie on the file's own key grid).
TEST(CliFk, OneSchemaForEveryFormat) {
  const TempDirGuard dir("fk_schema");
  const std::string bvh = CliData("two_joints_hand_computed.bvh").string();
  const nlohmann::json reference = ParseJson(RunMocap("fk " + ShellQuote(bvh) + " --frames all").out);
  ASSERT_FALSE(reference.is_discarded());
  std::vector<std::string> extensions = {".glb", ".gltf", ".amc", ".bvh"};
#ifdef MOCAP_HAVE_ASSIMP
  extensions.push_back(".dae");
#endif
  for (const std::string& ext : extensions) {
    SCOPED_TRACE(ext);
    const auto out = dir.path / ("copy" + ext);
    ASSERT_EQ(RunMocap("convert " + ShellQuote(bvh) + " " + ShellQuote(out)).code, 0);
    const std::string extra = ext == ".amc" ? " --skeleton " + ShellQuote(dir.path / "copy.asf") + " --fps 30" : "";
    const CliRun run = RunMocap("fk " + ShellQuote(out) + " --frames 1,3" + extra);
    ASSERT_EQ(run.code, 0) << run.err;
    const nlohmann::json j = ParseJson(run.out);
    ASSERT_FALSE(j.is_discarded());
    std::vector<std::string> keys, expected;
    for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
    for (auto it = reference.begin(); it != reference.end(); ++it) expected.push_back(it.key());
    EXPECT_EQ(keys, expected);
    EXPECT_EQ(j["frames"], nlohmann::json({1, 3}));
    ASSERT_EQ(j["times"].size(), 2u);
    // 3 x 0.0333333 (BVH), float32 key times (glTF), or 3 / 30 (the AMC read at --fps 30).
    EXPECT_NEAR(j["times"][1].get<double>(), 3 * 0.0333333, 2e-7);
    // Arm of rows 1 and 3 (the hand-computed table above), float32 storage at worst.
    for (int i = 0; i < 2; ++i) {
      const nlohmann::json& names = j["joints"];
      const auto arm = std::find(names.begin(), names.end(), "Arm") - names.begin();
      ASSERT_LT(arm, static_cast<std::ptrdiff_t>(names.size())) << names;
      const nlohmann::json& p = j["positions"][i][arm];
      const Expected& e = kExpected[i == 0 ? 1 : 3];
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(p[k].get<double>(), e.arm[k], 1e-5) << "sample " << i;
      ASSERT_EQ(j["rotations"][i][arm].size(), 4u);
    }
  }
}

// --times works for every format: poses between frames are interpolated (slerp, linear).
TEST(CliFk, TimesInterpolateBetweenFrames) {
  const TempDirGuard dir("fk_times");
  const std::string bvh = CliData("two_joints_hand_computed.bvh").string();
  const auto glb = dir.path / "copy.glb";
  ASSERT_EQ(RunMocap("convert " + ShellQuote(bvh) + " " + ShellQuote(glb)).code, 0);
  // Halfway between row 1 (Root at (1,2,3), Rz(90)) and row 2 (Root at 0, Arm Rz(90)): Root at
  // (0.5, 1, 1.5) turned Rz(45), Arm turned Rz(45) more; the Arm origin is Root + Rz(45) (0,10,0).
  const double h = 10 * std::sqrt(0.5);
  const double arm[3] = {0.5 - h, 1 + h, 1.5};
  for (const std::string& file : {bvh, glb.string()}) {
    SCOPED_TRACE(file);
    const CliRun run = RunMocap("fk " + ShellQuote(file) + " --times 0.04999995,0.0333333");
    ASSERT_EQ(run.code, 0) << run.err;
    const nlohmann::json j = ParseJson(run.out);
    ASSERT_FALSE(j.is_discarded());
    EXPECT_TRUE(j["frames"].is_null());
    const double tol = file == bvh ? 1e-9 : 1e-5;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(j["positions"][0][1][k].get<double>(), arm[k], tol);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(j["positions"][1][1][k].get<double>(), kExpected[1].arm[k], tol);
  }
  EXPECT_EQ(RunMocap("fk " + ShellQuote(bvh) + " --times 0.1 --frames 1").code, 2);
  EXPECT_EQ(RunMocap("fk " + ShellQuote(bvh) + " --times 0.1,x").code, 2);
  EXPECT_EQ(RunMocap("fk " + ShellQuote(bvh) + " --schema three").code, 2);
}

TEST(CliFk, DoublesRoundTrip) {
  // 0.1 + 0.2 style values must print with full precision: x = 1/3 exactly as parsed.
  const TempDirGuard dir("fk_precision");
  const auto path = dir.path / "third.bvh";
  std::ofstream(path) << "HIERARCHY\nROOT R\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n"
                         " End Site\n {\n  OFFSET 0 0 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n"
                         "0.33333333333333331 1e-300 -123456.78901234567\n";
  const nlohmann::json j = ParseJson(RunMocap("fk " + ShellQuote(path)).out);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["positions"][0][0][0].get<double>(), 1.0 / 3.0);
  EXPECT_EQ(j["positions"][0][0][1].get<double>(), 1e-300);
  EXPECT_EQ(j["positions"][0][0][2].get<double>(), -123456.78901234567);
}

TEST(CliFk, NonUtf8NamesStillGiveValidJson) {
  const TempDirGuard dir("fk_latin1");
  const auto path = dir.path / "latin1.bvh";
  std::ofstream(path, std::ios::binary) << "HIERARCHY\nROOT Caf\xe9\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n"
                                           " End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3\n";
  for (const char* command : {"fk ", "info --json ", "validate --json "}) {
    const CliRun run = RunMocap(command + ShellQuote(path));
    EXPECT_EQ(run.code, 0) << command << run.err;
    EXPECT_FALSE(ParseJson(run.out).is_discarded()) << command << run.out;
  }
  const nlohmann::json j = ParseJson(RunMocap("fk " + ShellQuote(path)).out);
  EXPECT_EQ(j["joints"][0], "Caf\xef\xbf\xbd");  // the Latin-1 byte becomes U+FFFD
}

}  // namespace
}  // namespace mocap::test
