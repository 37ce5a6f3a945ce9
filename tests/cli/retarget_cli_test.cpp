// SPDX-License-Identifier: MIT
// `mocap retarget` end to end, and CMU 01_01 driving the skinned MakeHuman body.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "mocap/formats/motion_io.h"
#include "mocap/skeleton/motion_diff.h"
#include "test_data.h"

namespace mocap::retarget {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

int Mocap(const std::string& args, std::string* out = nullptr) {
  return test::RunCommand("'" + test::CliPath() + "' " + args + " 2>&1", out);
}

TEST(RetargetCli, OwnSkeletonDiffIsZero) {
  MOCAP_REQUIRE_SHARED();
  const fs::path dir = test::TempDir("retarget_identity");
  const fs::path src = test::SharedData() / "bvh/cmu_cgspeed/01_01.bvh";
  std::string out;
  ASSERT_EQ(Mocap("retarget " + Q(src) + " --to " + Q(src) + " -o " + Q(dir / "same.bvh"), &out), 0) << out;
  auto a = formats::LoadMotion(src.string(), {});
  auto b = formats::LoadMotion((dir / "same.bvh").string(), {});
  ASSERT_TRUE(a.value && b.value);
  const DiffReport d = DiffMotions(a.value->motion, b.value->motion);
  EXPECT_TRUE(d.unmatched_a.empty() && d.unmatched_b.empty());
  EXPECT_LE(d.max_position, 1e-9);  // through BVH text: 6+ significant digits of the writer
  EXPECT_LE(d.max_local_rotation_deg, 1e-9);
}

TEST(RetargetCli, RejectsBadOptionsAndMaps) {
  MOCAP_REQUIRE_SHARED();
  const fs::path dir = test::TempDir("retarget_bad");
  const fs::path src = test::SharedData() / "bvh/cmu_cgspeed/01_01.bvh";
  std::string out;
  EXPECT_EQ(Mocap("retarget " + Q(src) + " --to " + Q(src) + " -o " + Q(dir / "x.bvh") + " --root-scale big", &out), 2);
  EXPECT_EQ(Mocap("retarget " + Q(src) + " --to " + Q(src) + " -o " + Q(dir / "x.bvh") + " --feet glue", &out), 2);
  std::ofstream(dir / "bad.json") << R"({"source": {"left_elbow": "LeftForeArm"}})";
  EXPECT_EQ(Mocap("retarget " + Q(src) + " --to " + Q(src) + " -o " + Q(dir / "x.bvh") + " --map " + Q(dir / "bad.json"), &out), 3);
  EXPECT_NE(out.find("/source/left_elbow"), std::string::npos) << out;
  EXPECT_NE(out.find("RTG001"), std::string::npos) << out;
}

// MakeHuman's skeleton is in decimetres: --out-units m scales every length of the BVH written by
// 0.1 and leaves every rotation; glTF outputs (always metres) refuse the option.
TEST(RetargetCli, OutUnitsConvertTheWrittenMotion) {
  MOCAP_REQUIRE_SHARED();
  const fs::path dir = test::TempDir("retarget_units");
  const fs::path src = test::SharedData() / "bvh/cmu_cgspeed/01_01.bvh";
  const fs::path mhskel = test::SharedData() / "body_models/makehuman/default.mhskel";
  std::string out;
  const std::string common = "retarget " + Q(src) + " --to " + Q(mhskel) + " -o ";
  ASSERT_EQ(Mocap(common + Q(dir / "dm.bvh"), &out), 0) << out;
  ASSERT_EQ(Mocap(common + Q(dir / "m.bvh") + " --out-units m", &out), 0) << out;
  EXPECT_NE(out.find("lengths converted from dm to m"), std::string::npos) << out;
  auto dm = formats::LoadMotion((dir / "dm.bvh").string(), {});
  auto m = formats::LoadMotion((dir / "m.bvh").string(), {});
  ASSERT_TRUE(dm.value && m.value);
  const Clip& a = dm.value->motion.clip;
  const Clip& b = m.value->motion.clip;
  ASSERT_EQ(a.frame_count, b.frame_count);
  ASSERT_EQ(a.rotations.size(), b.rotations.size());
  double worst_length = 0, worst_angle = 0;
  for (size_t i = 0; i < a.rotations.size(); ++i) {
    const int64_t f = static_cast<int64_t>(i) / a.joint_count;
    const int32_t j = static_cast<int32_t>(static_cast<int64_t>(i) % a.joint_count);
    worst_length = std::max(worst_length, (0.1 * a.translation(f, j) - b.translation(f, j)).norm());
    worst_angle = std::max(worst_angle, a.rotations[i].angularDistance(b.rotations[i]));
  }
  EXPECT_LT(worst_length, 1e-9);
  EXPECT_LT(worst_angle, 1e-9);
  EXPECT_EQ(Mocap(common + Q(dir / "x.glb") + " --out-units cm", &out), 2) << out;
  EXPECT_NE(out.find("always metres"), std::string::npos) << out;
}

TEST(RetargetCli, DrivesTheSkinnedMakeHumanBody) {
  MOCAP_REQUIRE_SHARED();
  const fs::path dir = test::TempDir("retarget_skin");
  const fs::path src = test::SharedData() / "bvh/cmu_cgspeed/01_01.bvh";
  const fs::path mhskel = test::SharedData() / "body_models/makehuman/default.mhskel";
  std::string out;
  ASSERT_EQ(Mocap("retarget " + Q(src) + " --to " + Q(mhskel) + " -o " + Q(dir / "mh.bvh") +
                      " --feet lock --report " + Q(dir / "report.json"),
                  &out),
            0)
      << out;
  std::cout << out;
  std::ifstream report_in(dir / "report.json");
  const json report = json::parse(report_in, nullptr, false);
  ASSERT_FALSE(report.is_discarded());
  EXPECT_EQ(report["target_preset"], "makehuman_default");
  EXPECT_LE(report["feet"]["target_skating_after"].get<double>(), report["feet"]["source_skating"].get<double>());
  EXPECT_LE(report["bone_directions"]["max_deg"].get<double>(), 10.0);

  for (const char* ext : {"glb", "pc2"}) {
    const fs::path target = dir / (std::string("mh.") + ext);
    ASSERT_EQ(Mocap("skin " + Q(dir / "mh.bvh") + " --mesh " + Q(mhskel) + " --method dqs --fps 30 -o " + Q(target), &out), 0)
        << out;
    ASSERT_TRUE(fs::exists(target));
    EXPECT_GT(fs::file_size(target), 1000u);
  }
  std::string validator;
  ASSERT_EQ(test::RunCommand("node '" + std::string(MOCAP_SOURCE_DIR) + "/scripts/gltf_validate.mjs' " +
                                 Q(dir / "mh.glb") + " 2>&1",
                             &validator),
            0)
      << validator;
  const json v = json::parse(validator, nullptr, false);
  ASSERT_FALSE(v.is_discarded()) << validator;
  EXPECT_EQ(v["numErrors"], 0) << validator;
  EXPECT_EQ(v["numWarnings"], 0) << validator;
}

}  // namespace
}  // namespace mocap::retarget
