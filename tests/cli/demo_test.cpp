// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <cmath>

#include "cli_run.h"
#include "mocap/demo/demo_motion.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "test_math.h"

namespace mocap::test {
namespace {

TEST(DemoWalk, IsAValidTwentyOneJointHumanoid) {
  mocap::Diagnostics diagnostics;
  const std::optional<Motion> motion = demo::GenerateDemoWalk({}, diagnostics);
  ASSERT_TRUE(motion) << diagnostics.FormatAll();
  EXPECT_EQ(motion->skeleton.joint_count(), 21);
  EXPECT_EQ(motion->skeleton.end_sites.size(), 5u);
  EXPECT_EQ(motion->skeleton.Validate(), "");
  EXPECT_EQ(motion->clip.Validate(motion->skeleton), "");
  EXPECT_EQ(motion->clip.frame_count, 61);  // 2 s at 30 fps, both ends included
  EXPECT_EQ(motion->clip.rate.ToString(), "30");
  EXPECT_DOUBLE_EQ(motion->clip.duration_s(), 2.0);
  EXPECT_DOUBLE_EQ(motion->skeleton.coords.meters_per_unit, 0.01);
}

TEST(DemoWalk, WalksForwardWithFeetNearTheGround) {
  mocap::Diagnostics diagnostics;
  const std::optional<Motion> motion = demo::GenerateDemoWalk({}, diagnostics);
  ASSERT_TRUE(motion);
  const Skeleton& s = motion->skeleton;
  const Clip& c = motion->clip;
  std::vector<Vec3> joints, sites, first_joints;
  FramePositions(s, c, 0, first_joints, sites);
  FramePositions(s, c, c.frame_count - 1, joints, sites);
  // 110 cm/s for 2 s along +Z.
  EXPECT_NEAR(joints[0].z() - first_joints[0].z(), 220.0, 1e-9);
  double lowest = INFINITY, highest = -INFINITY;
  for (int64_t f = 0; f < c.frame_count; ++f) {
    FramePositions(s, c, f, joints, sites);
    lowest = std::min(lowest, std::min(sites[3].y(), sites[4].y()));  // toe tips
    highest = std::max(highest, sites[0].y());                         // head top
  }
  EXPECT_GT(lowest, -15.0);
  EXPECT_LT(lowest, 15.0);
  EXPECT_GT(highest, 150.0);
  EXPECT_LT(highest, 200.0);
}

TEST(DemoWalk, HonoursRateAndDuration) {
  demo::DemoWalkOptions options;
  options.rate = FrameRate::Rational(30000, 1001);
  options.seconds = 1.0;
  mocap::Diagnostics diagnostics;
  const std::optional<Motion> motion = demo::GenerateDemoWalk(options, diagnostics);
  ASSERT_TRUE(motion);
  EXPECT_EQ(motion->clip.frame_count, 31);  // round(29.97) + 1
  EXPECT_EQ(motion->clip.rate.ToString(), "30000/1001");
  EXPECT_EQ(motion->clip.frame_time_s, 1001.0 / 30000.0);
}

TEST(DemoWalk, RejectsInvalidOptions) {
  demo::DemoWalkOptions options;
  options.seconds = -1;
  mocap::Diagnostics diagnostics;
  EXPECT_FALSE(demo::GenerateDemoWalk(options, diagnostics));
  EXPECT_TRUE(diagnostics.HasErrors());
  options.seconds = 1e12;
  EXPECT_FALSE(demo::GenerateDemoWalk(options, diagnostics));
  options.seconds = NAN;
  EXPECT_FALSE(demo::GenerateDemoWalk(options, diagnostics));
}

TEST(CliDemo, DemoInfoFkConvertChain) {
  const TempDirGuard dir("demo_chain");
  const auto walk = dir.path / "walk.bvh";
  const auto converted = dir.path / "walk_xyz.bvh";
  const CliRun demo = RunMocap("demo " + ShellQuote(walk) + " --fps 60 --seconds 1");
  ASSERT_EQ(demo.code, 0) << demo.err;

  const nlohmann::json info = ParseJson(RunMocap("info --json " + ShellQuote(walk)).out);
  ASSERT_FALSE(info.is_discarded());
  EXPECT_EQ(info["joint_count"], 21);
  EXPECT_EQ(info["frame_count"], 61);
  EXPECT_EQ(info["rate"], "60");
  EXPECT_EQ(info["end_site_count"], 5);

  const CliRun convert =
      RunMocap("convert " + ShellQuote(walk) + " " + ShellQuote(converted) + " --rotation-order XYZ");
  ASSERT_EQ(convert.code, 0) << convert.err;
  const nlohmann::json converted_info = ParseJson(RunMocap("info --json " + ShellQuote(converted)).out);
  ASSERT_FALSE(converted_info.is_discarded());
  EXPECT_EQ(converted_info["joints"][1]["channels"], nlohmann::json({"Zrotation", "Yrotation", "Xrotation"}));
  EXPECT_EQ(converted_info["frame_count"], 61);

  const nlohmann::json a = ParseJson(RunMocap("fk " + ShellQuote(walk)).out);
  const nlohmann::json b = ParseJson(RunMocap("fk " + ShellQuote(converted)).out);
  ASSERT_FALSE(a.is_discarded());
  ASSERT_FALSE(b.is_discarded());
  EXPECT_EQ(a["frames"], b["frames"]);
  ErrorStats stats;
  for (size_t f = 0; f < a["positions"].size(); ++f) {
    for (size_t j = 0; j < a["positions"][f].size(); ++j) {
      for (size_t k = 0; k < 3; ++k) {
        stats.Add(std::abs(a["positions"][f][j][k].get<double>() - b["positions"][f][j][k].get<double>()));
      }
    }
  }
  EXPECT_LT(stats.max, 1e-9) << stats.Summary();  // coordinates are below 300 cm
  EXPECT_EQ(RunMocap("validate --strict " + ShellQuote(converted)).code, 0);
}

TEST(CliDemo, WritesOtherFormats) {
  const TempDirGuard dir("demo_formats");
  for (const char* name : {"walk.glb", "walk.gltf", "walk.amc"}) {
    SCOPED_TRACE(name);
    const auto out = dir.path / name;
    const CliRun run = RunMocap("demo " + ShellQuote(out));
    ASSERT_EQ(run.code, 0) << run.err;
    EXPECT_TRUE(std::filesystem::exists(out));
  }
}

}  // namespace
}  // namespace mocap::test
