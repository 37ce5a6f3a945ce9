// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include "cli_run.h"

namespace mocap::test {
namespace {

TEST(CliValidate, ValidFileExitsZero) {
  const CliRun run = RunMocap("validate " + ShellQuote(CliData("two_joints_hand_computed.bvh")));
  EXPECT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("valid"), std::string::npos);
  // Every frame is counted although only the first is converted (ClipFrames::kFirst).
  EXPECT_NE(run.out.find("(2 joints, 4 frames, 0 warnings)"), std::string::npos) << run.out;
}

TEST(CliValidate, JsonListsLocatedDiagnostics) {
  const CliRun run = RunMocap("validate --json " + ShellQuote(CliData("frames_header_too_small.bvh")));
  EXPECT_EQ(run.code, 0) << run.err;  // a warning only: the file is usable
  const nlohmann::json j = ParseJson(run.out);
  ASSERT_FALSE(j.is_discarded()) << run.out;
  EXPECT_EQ(j["valid"], true);
  EXPECT_EQ(j["error_count"], 0);
  EXPECT_GE(j["warning_count"].get<int>(), 1);
  bool found = false;
  for (const nlohmann::json& d : j["diagnostics"]) {
    for (const char* key : {"code", "severity", "file", "line", "column", "message"}) {
      EXPECT_TRUE(d.contains(key)) << key << " in " << d;
    }
    if (d["code"] == "BVH006") {
      found = true;
      EXPECT_EQ(d["severity"], "warning");
      EXPECT_EQ(d["line"], 12);
      EXPECT_GT(d["column"].get<int>(), 0);
      EXPECT_NE(d["file"].get<std::string>().find("frames_header_too_small.bvh"), std::string::npos);
    }
  }
  EXPECT_TRUE(found) << run.out;
}

TEST(CliValidate, StrictTurnsWarningsIntoErrors) {
  const CliRun run = RunMocap("validate --strict --json " + ShellQuote(CliData("frames_header_too_small.bvh")));
  EXPECT_EQ(run.code, 3) << run.err;
  const nlohmann::json j = ParseJson(run.out);
  ASSERT_FALSE(j.is_discarded()) << run.out;
  EXPECT_EQ(j["valid"], false);
  EXPECT_GE(j["error_count"].get<int>(), 1);
  EXPECT_NE(run.err.find("error[BVH006]"), std::string::npos) << run.err;
}

TEST(CliValidate, MalformedFileExitsThreeWithLocation) {
  const CliRun run = RunMocap("validate --json " + ShellQuote(CliData("bad_number.bvh")));
  EXPECT_EQ(run.code, 3);
  const nlohmann::json j = ParseJson(run.out);
  ASSERT_FALSE(j.is_discarded()) << run.out;
  EXPECT_EQ(j["valid"], false);
  ASSERT_FALSE(j["diagnostics"].empty());
  const nlohmann::json& d = j["diagnostics"][0];
  EXPECT_EQ(d["code"], "BVH003");
  EXPECT_EQ(d["severity"], "error");
  EXPECT_EQ(d["line"], 15);
  EXPECT_EQ(d["column"], 9);
}

TEST(CliValidate, MissingFileExitsFour) {
  const TempDirGuard dir("validate_missing");
  const CliRun run = RunMocap("validate --json " + ShellQuote(dir.path / "none.bvh"));
  EXPECT_EQ(run.code, 4);
  const nlohmann::json j = ParseJson(run.out);
  ASSERT_FALSE(j.is_discarded()) << run.out;
  EXPECT_EQ(j["diagnostics"][0]["code"], "GEN001");
}

}  // namespace
}  // namespace mocap::test
