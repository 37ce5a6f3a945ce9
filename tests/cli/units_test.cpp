// SPDX-License-Identifier: MIT
// Units and axes end to end through the CLI: what info reports for every shared file, --units
// auto on every shared humanoid (and its refusals), and round trips through glTF in other units
// and axes.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include "cli_run.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

constexpr double kCmuUnit = 0.0254 / 0.45;  // mocap.cs.cmu.edu FAQ: (1/0.45) * 2.54 / 100 m

std::string Shared(const std::string& relative) { return ShellQuote(SharedData() / relative); }

// Every digit of a double, for an option.
std::string Exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

nlohmann::json InfoJson(const std::string& args) {
  const CliRun run = RunMocap("info --json " + args);
  EXPECT_EQ(run.code, 0) << args << "\n" << run.err;
  return ParseJson(run.out);
}

TEST(Units, InfoStatesUnitAndAxesWithTheirOriginForEverySharedFile) {
  MOCAP_REQUIRE_SHARED();
  size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(SharedData())) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".bvh" && ext != ".glb" && ext != ".gltf" && ext != ".amc") continue;
    const std::string rel = fs::relative(entry.path(), SharedData()).string();
    std::string args = ShellQuote(entry.path());
    if (ext == ".amc") {
      const fs::path asf = rel.find("endorphin") != std::string::npos ? entry.path().parent_path() / "skeleton.asf"
                           : rel.find("01_01") != std::string::npos   ? entry.path().parent_path() / "01.asf"
                           : rel.find("charleston") != std::string::npos
                               ? entry.path().parent_path() / "charleston.asf"
                               : fs::path(entry.path()).replace_extension(".asf");
      args += " --skeleton " + ShellQuote(asf);
    }
    const CliRun run = RunMocap("info --json " + args);
    if (run.code != 0) continue;  // hostile fixtures and files without a skeleton are other tests' business
    const nlohmann::json j = ParseJson(run.out);
    ASSERT_FALSE(j.is_discarded()) << rel;
    ++files;
    ASSERT_TRUE(j.contains("meters_per_unit")) << rel;
    ASSERT_TRUE(j["unit"].is_object() && j["axes"].is_object()) << rel;
    const std::string unit_origin = j["unit"]["origin"], axes_origin = j["axes"]["origin"];
    if (ext == ".bvh") {
      // BVH declares nothing.
      EXPECT_TRUE(j["meters_per_unit"].is_null()) << rel;
      EXPECT_EQ(unit_origin, "unknown") << rel;
      EXPECT_EQ(axes_origin, "unknown") << rel;
    } else if (ext == ".amc") {
      // :units length L -> 1/L inch; no axes.
      EXPECT_EQ(unit_origin, "declared") << rel;
      EXPECT_EQ(axes_origin, "unknown") << rel;
      const double expected = rel.find("endorphin") != std::string::npos ? 0.0254 / 0.01 : kCmuUnit;
      EXPECT_NEAR(j["meters_per_unit"].get<double>(), expected, 1e-12) << rel;
    } else {
      EXPECT_EQ(j["meters_per_unit"].get<double>(), 1.0) << rel;
      EXPECT_EQ(unit_origin, "declared") << rel;
      EXPECT_EQ(axes_origin, "declared") << rel;
      EXPECT_EQ(j["axes"]["up"], "+y") << rel;
      EXPECT_EQ(j["axes"]["forward"], "+z") << rel;
    }
  }
  EXPECT_GE(files, 30u);
}

TEST(Units, OptionsOverrideAndAreReported) {
  MOCAP_REQUIRE_SHARED();
  const nlohmann::json j = InfoJson(Shared("bvh/mixamo/test_freebvh.bvh") + " --units cm --up z --forward -y");
  EXPECT_EQ(j["meters_per_unit"].get<double>(), 0.01);
  EXPECT_EQ(j["unit"]["origin"], "option");
  EXPECT_EQ(j["axes"]["up"], "+z");
  EXPECT_EQ(j["axes"]["forward"], "-y");
  EXPECT_EQ(j["axes"]["origin"], "option");
  EXPECT_EQ(RunMocap("info " + Shared("bvh/mixamo/test_freebvh.bvh") + " --units furlong").code, 2);
  EXPECT_EQ(RunMocap("info " + Shared("bvh/mixamo/test_freebvh.bvh") + " --up y --forward -y").code, 2);
}

TEST(Units, AutoPicksTheUnitOfEverySharedHumanoid) {
  MOCAP_REQUIRE_SHARED();
  // Expected units from the files' provenance (SOURCES.md): CMU trials and the CMU-skeleton
  // Xia set in the CMU unit, Bandai-Namco and Mixamo in centimetres, MakeHuman decimetres (its
  // BVH exports are Z-up: the body's length is taken as its height, with a hint), the ASF/glTF
  // declarations. The rest are the only candidate giving 0.9-2.6 m: inches for the PyMO walk
  // (1.54 m) and the pybvh example (1.63 m), centimetres for the Assimp boxer and pybvh test2.
  const std::map<std::string, double> expected = {
      {"bvh/cmu_cgspeed/01_01.bvh", kCmuUnit},
      {"bvh/cmu_cgspeed_max/131_01.bvh", kCmuUnit},
      {"bvh/xia_style/rest.bvh", kCmuUnit},
      {"bvh/xia_style/depressed_18_000.bvh", kCmuUnit},
      {"bvh/bandai_namco/dataset-1_bow_masculinity_001.bvh", 0.01},
      {"bvh/bandai_namco/dataset-2_wave-left-hand_active_011.bvh", 0.01},
      {"bvh/mixamo/test_freebvh.bvh", 0.01},
      {"bvh/assimp/Boxing_Toes.bvh", 0.01},
      {"bvh/pybvh/bvh_test2.bvh", 0.01},
      {"bvh/makehuman/tpose.bvh", 0.1},
      {"bvh/makehuman/walk1.bvh", 0.1},
      {"bvh/makehuman/face-poseunits.bvh", 0.1},
      {"bvh/pymo/AV_8Walk_Meredith_HVHA_Rep1.bvh", 0.0254},
      {"bvh/pybvh/bvh_example.bvh", 0.0254},
      {"gltf/CesiumMan/CesiumMan.glb", 1.0},
      {"gltf/RiggedFigure/RiggedFigure.glb", 1.0},
      {"asf_amc/cmu/01_01.amc --skeleton " + Shared("asf_amc/cmu/01.asf"), kCmuUnit},
      {"asf_amc/cmu/backflip.amc", kCmuUnit},
      // The endorphin ASF declares length 0.01, i.e. 2.54 m per unit under the CMU convention, but
      // its values are metre-sized (a 1.8 m figure): auto says so.
      {"asf_amc/endorphin/walking.amc --skeleton " + Shared("asf_amc/endorphin/skeleton.asf"), 1.0},
  };
  for (const auto& [file, mpu] : expected) {
    const size_t space = file.find(' ');
    const std::string args = Shared(file.substr(0, space)) + (space == std::string::npos ? "" : file.substr(space));
    const CliRun run = RunMocap("info --json --units auto " + args);
    ASSERT_EQ(run.code, 0) << file << "\n" << run.err;
    const nlohmann::json j = ParseJson(run.out);
    EXPECT_NEAR(j["meters_per_unit"].get<double>(), mpu, 1e-12 * mpu) << file << "\n" << run.err;
    EXPECT_EQ(j["unit"]["origin"], "inferred") << file;
    // The warning gives the height it saw.
    EXPECT_NE(run.err.find("warning[GEN007]: --units auto: the humanoid is "), std::string::npos) << run.err;
    if (file.find("makehuman") != std::string::npos) {
      EXPECT_NE(run.err.find("pass --up z"), std::string::npos) << run.err;
    }
  }
}

TEST(Units, AutoRefusesToGuessOnNonHumanSkeletons) {
  MOCAP_REQUIRE_SHARED();
  for (const char* file : {"gltf/Fox/glTF-Binary/Fox.glb", "gltf/SimpleSkin/SimpleSkin.gltf",
                           "gltf/RiggedSimple/RiggedSimple.glb", "bvh/fairmotion/sinusoidal.bvh",
                           "bvh/pybvh/rotation_first_root.bvh"}) {
    if (!fs::exists(SharedData() / file)) continue;
    const CliRun run = RunMocap("info --units auto " + Shared(file));
    EXPECT_EQ(run.code, 3) << file;
    EXPECT_NE(run.err.find("error[GEN007]: --units auto:"), std::string::npos) << file << "\n" << run.err;
    EXPECT_NE(run.err.find("give the unit"), std::string::npos) << run.err;
  }
}

// Rest height in metres of what `mocap convert` wrote to .glb.
double GlbHeightM(const fs::path& glb) {
  const nlohmann::json j = InfoJson(ShellQuote(glb));
  EXPECT_EQ(j["meters_per_unit"].get<double>(), 1.0);
  return j["rest_height_m"].get<double>();
}

TEST(Units, CmuTrialIsHumanSizedInGlbFromAsfAndFromBvh) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("units_cmu_glb");
  const fs::path from_amc = dir.path / "amc.glb", from_bvh = dir.path / "bvh.glb";
  CliRun run = RunMocap("convert " + Shared("asf_amc/cmu/01_01.amc") + " " + ShellQuote(from_amc) + " --skeleton " +
                        Shared("asf_amc/cmu/01.asf"));
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.err.find("lengths converted from 0.0564444444 m to m"), std::string::npos) << run.err;
  run = RunMocap("convert " + Shared("bvh/cmu_cgspeed/01_01.bvh") + " " + ShellQuote(from_bvh) + " --units " +
                 Exact(kCmuUnit));
  ASSERT_EQ(run.code, 0) << run.err;
  const double h_amc = GlbHeightM(from_amc), h_bvh = GlbHeightM(from_bvh);
  std::printf("[units] CMU 01_01 in .glb: %.4f m from ASF/AMC, %.4f m from the cgspeed BVH\n", h_amc, h_bvh);
  for (double h : {h_amc, h_bvh}) {
    EXPECT_GE(h, 1.4);
    EXPECT_LE(h, 1.9);
  }
  // three.js reads the same heights (float32 storage).
  for (const auto& [glb, ours] : {std::pair{from_amc, h_amc}, std::pair{from_bvh, h_bvh}}) {
    std::string out;
    ASSERT_EQ(RunCommand("node " + ShellQuote(fs::path(MOCAP_SOURCE_DIR) / "scripts" / "gltf_skeleton_height.mjs") + " " +
                             ShellQuote(glb),
                         &out),
              0)
        << out;
    const nlohmann::json three = ParseJson(out);
    ASSERT_FALSE(three.is_discarded()) << out;
    std::printf("[units] three.js: %s -> %.6f m over %d nodes\n", glb.filename().c_str(), three["height"].get<double>(),
                three["nodes"].get<int>());
    EXPECT_NEAR(three["height"].get<double>(), ours, 1e-5);
  }
}

TEST(Units, UnknownUnitToGltfWarnsAndStrictRefuses) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("units_strict");
  const fs::path out = dir.path / "out.glb";
  CliRun run = RunMocap("convert " + Shared("bvh/pybvh/bvh_test2.bvh") + " " + ShellQuote(out));
  EXPECT_EQ(run.code, 0);
  EXPECT_NE(run.err.find("warning[GEN007]: the motion's unit is unknown"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("written to glTF as m"), std::string::npos) << run.err;
  fs::remove(out);
  run = RunMocap("convert --strict " + Shared("bvh/pybvh/bvh_test2.bvh") + " " + ShellQuote(out));
  EXPECT_EQ(run.code, 1) << run.err;
  EXPECT_NE(run.err.find("error[GEN007]"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(out));
  run = RunMocap("convert --strict --units cm " + Shared("bvh/pybvh/bvh_test2.bvh") + " " + ShellQuote(out));
  EXPECT_EQ(run.code, 0) << run.err;
  // glTF is always metres, +y up.
  EXPECT_EQ(RunMocap("convert --units cm --out-units cm " + Shared("bvh/pybvh/bvh_test2.bvh") + " " + ShellQuote(out)).code, 2);
  // --out-units needs a known input unit.
  EXPECT_EQ(RunMocap("convert --out-units cm " + Shared("bvh/pybvh/bvh_test2.bvh") + " " +
                     ShellQuote(dir.path / "out.bvh")).code,
            2);
}

// Reference-free world positions of every joint at a few frames, from `mocap fk` in metres
// when the file's unit is known.
nlohmann::json Fk(const std::string& args) {
  const CliRun run = RunMocap("fk " + args + " --frames 0,1,100,1000");
  EXPECT_EQ(run.code, 0) << args << "\n" << run.err;
  return ParseJson(run.out);
}

TEST(Units, RoundTripsThroughGlbInOtherUnitsAndAxes) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("units_round_trip");
  const std::string src = Shared("bvh/cmu_cgspeed/01_01.bvh");
  const auto convert = [&](const std::string& args) {
    const CliRun run = RunMocap("convert " + args);
    EXPECT_EQ(run.code, 0) << args << "\n" << run.err;
    return run;
  };
  const auto diff = [&](const std::string& args) {
    const CliRun run = RunMocap("diff " + args);
    EXPECT_EQ(run.code, 0) << args << "\n" << run.out << run.err;
    return run;
  };
  // A BVH in centimetres -> glb (metres) -> BVH in centimetres: the source again.
  const std::string cm_glb = ShellQuote(dir.path / "cm.glb"), cm_back = ShellQuote(dir.path / "cm_back.bvh");
  convert(src + " " + cm_glb + " --units cm");
  convert(cm_glb + " " + cm_back + " --out-units cm");
  diff(src + " " + cm_back + " --units cm");
  diff(cm_back + " " + src + " --units cm");
  // A Z-up BVH (the source turned by the axis change) -> glb -> BVH --out-up z.
  const fs::path zup = dir.path / "zup.bvh";
  convert(src + " " + ShellQuote(zup) + " --units cm --out-up z");
  // Independent of our axis code: +y up of the source is +z of the Z-up file, +z forward is -y.
  const nlohmann::json fy = Fk(src), fz = Fk(ShellQuote(zup));
  ASSERT_FALSE(fy.is_discarded() || fz.is_discarded());
  const auto& py = fy["positions"];
  const auto& pz = fz["positions"];
  ASSERT_EQ(py.size(), pz.size());
  double worst = 0;
  for (size_t f = 0; f < py.size(); ++f) {
    for (size_t j = 0; j < py[f].size(); ++j) {
      const double x = py[f][j][0], y = py[f][j][1], z = py[f][j][2];
      const double zx = pz[f][j][0], zy = pz[f][j][1], zz = pz[f][j][2];
      worst = std::max({worst, std::abs(zx - x), std::abs(zy + z), std::abs(zz - y)});
    }
  }
  EXPECT_LT(worst, 1e-4);  // BVH text of rotated values: 6 decimals
  const std::string z_glb = ShellQuote(dir.path / "z.glb"), z_back = ShellQuote(dir.path / "z_back.bvh");
  const CliRun to_glb = convert(ShellQuote(zup) + " " + z_glb + " --units cm --up z");
  EXPECT_NE(to_glb.err.find("axes converted from +z up, -y forward, right-handed to glTF's +y up"), std::string::npos)
      << to_glb.err;
  convert(z_glb + " " + z_back + " --out-units cm --out-up z");
  diff(ShellQuote(zup) + " " + z_back + " --units cm --up z");
  // ASF/AMC -> glb -> ASF/AMC with the CMU unit: the :units length comes back.
  const std::string a_glb = ShellQuote(dir.path / "a.glb"), a_back = ShellQuote(dir.path / "a_back.amc");
  convert(Shared("asf_amc/cmu/01_01.amc") + " " + a_glb + " --skeleton " + Shared("asf_amc/cmu/01.asf"));
  convert(a_glb + " " + a_back + " --out-units " + Exact(kCmuUnit));
  const std::string asf_text = ReadText(dir.path / "a_back.asf");
  EXPECT_NE(asf_text.find("  length 0.45"), std::string::npos) << asf_text.substr(0, 400);
  diff(Shared("asf_amc/cmu/01_01.amc") + " " + a_back + " --skeleton " + Shared("asf_amc/cmu/01.asf") +
       " --skeleton-b " + ShellQuote(dir.path / "a_back.asf"));
}

}  // namespace
}  // namespace mocap::test
