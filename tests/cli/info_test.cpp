// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include "cli_run.h"

namespace mocap::test {
namespace {

TEST(CliInfo, JsonDescribesHierarchyChannelsAndTiming) {
  const CliRun run = RunMocap("info --json " + ShellQuote(CliData("two_joints_hand_computed.bvh")));
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json j = ParseJson(run.out);
  ASSERT_FALSE(j.is_discarded()) << run.out;
  EXPECT_EQ(j["format"], "bvh");
  EXPECT_EQ(j["joint_count"], 2);
  ASSERT_EQ(j["joints"].size(), 2u);
  EXPECT_EQ(j["joints"][0]["name"], "Root");
  EXPECT_TRUE(j["joints"][0]["parent"].is_null());
  EXPECT_EQ(j["joints"][1]["name"], "Arm");
  EXPECT_EQ(j["joints"][1]["parent"], "Root");
  EXPECT_EQ(j["joints"][1]["depth"], 1);
  EXPECT_EQ(j["joints"][0]["channels"],
            nlohmann::json({"Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"}));
  EXPECT_EQ(j["joints"][1]["channels"], nlohmann::json({"Zrotation", "Xrotation", "Yrotation"}));
  EXPECT_EQ(j["joints"][1]["rest_translation"], nlohmann::json({0.0, 10.0, 0.0}));
  EXPECT_EQ(j["end_site_count"], 1);
  EXPECT_EQ(j["end_sites"][0]["parent"], "Arm");
  EXPECT_EQ(j["end_sites"][0]["offset"], nlohmann::json({5.0, 0.0, 0.0}));
  EXPECT_EQ(j["frame_count"], 4);
  EXPECT_EQ(j["declared_frame_count"], 4);
  EXPECT_EQ(j["frame_time_text"], "0.0333333");
  EXPECT_EQ(j["frame_time"].get<double>(), 0.0333333);
  EXPECT_EQ(j["rate"], "30");
  EXPECT_DOUBLE_EQ(j["duration_s"].get<double>(), 3 * 0.0333333);
  EXPECT_TRUE(j.contains("units"));
}

TEST(CliInfo, TextShowsIndentedTreeWithChannels) {
  const CliRun run = RunMocap("info " + ShellQuote(CliData("two_joints_hand_computed.bvh")));
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("joints:     2"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("frames:     4 (declared 4)"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("frame time: 0.0333333 s"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("rate:       30 fps"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("\n  Root  [Xposition Yposition Zposition Zrotation Xrotation Yrotation]\n"
                         "    Arm  [Zrotation Xrotation Yrotation]\n"
                         "      End Site\n"),
            std::string::npos)
      << run.out;
}

TEST(CliInfo, ReportsDeclaredAndPresentFramesWhenTheyDisagree) {
  const CliRun run = RunMocap("info --json " + ShellQuote(CliData("frames_header_too_small.bvh")));
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.err.find("frames_header_too_small.bvh:12:"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("warning[BVH006]"), std::string::npos) << run.err;
  const nlohmann::json j = ParseJson(run.out);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["frame_count"], 3);  // every row present wins
  EXPECT_EQ(j["declared_frame_count"], 2);
  EXPECT_EQ(j["rate"], "100");
}

TEST(CliInfo, StrictRefusesFrameCountMismatch) {
  const CliRun run = RunMocap("info --strict " + ShellQuote(CliData("frames_header_too_small.bvh")));
  EXPECT_EQ(run.code, 3);
  EXPECT_NE(run.err.find("error[BVH006]"), std::string::npos) << run.err;
}

}  // namespace
}  // namespace mocap::test
