// SPDX-License-Identifier: MIT
// mocap convert --fps/--interp/--time/--time-scale/--report, measured with mocap diff.
#include <gtest/gtest.h>

#include "cli_run.h"

namespace mocap::test {
namespace {

std::filesystem::path Cmu() { return SharedData() / "bvh" / "cmu_cgspeed" / "01_01.bvh"; }

TEST(CliResample, ThirtyToHundredTwentyAndBackReturnsTheThirtyFpsKeys) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("resample_up");
  const auto a30 = dir.path / "a30.bvh", a120 = dir.path / "a120.bvh", b30 = dir.path / "b30.bvh";
  ASSERT_EQ(RunMocap("convert " + ShellQuote(Cmu()) + " " + ShellQuote(a30) + " --fps 30").code, 0);
  for (const std::string interp : {"slerp", "cubic"}) {
    ASSERT_EQ(RunMocap("convert " + ShellQuote(a30) + " " + ShellQuote(a120) + " --fps 120 --interp " + interp).code, 0);
    ASSERT_EQ(RunMocap("convert " + ShellQuote(a120) + " " + ShellQuote(b30) + " --fps 30 --interp " + interp).code, 0);
    const CliRun diff = RunMocap("diff " + ShellQuote(a30) + " " + ShellQuote(b30) +
                                 " --json --tolerance 1e-9 --rotation-tolerance 1e-9");
    EXPECT_EQ(diff.code, 0) << interp << "\n" << diff.out;
    const auto j = ParseJson(diff.out);
    ASSERT_FALSE(j.is_discarded());
    EXPECT_EQ(j["frames_compared"].get<int>(), 688);
    EXPECT_LE(j["max"]["position"].get<double>(), 1e-9);
  }
}

TEST(CliResample, DownsamplingReportsItsLossAndStrictRefusesIt) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("resample_down");
  const auto out = dir.path / "a30.bvh", report = dir.path / "report.json";
  const CliRun run = RunMocap("convert " + ShellQuote(Cmu()) + " " + ShellQuote(out) + " --fps 30 --report " + ShellQuote(report));
  ASSERT_EQ(run.code, 0) << run.err;
  const auto j = ParseJson(ReadText(report));
  ASSERT_FALSE(j.is_discarded());
  EXPECT_TRUE(j["lossy"].get<bool>());
  EXPECT_EQ(j["timing"]["source_rate"], "120");
  EXPECT_EQ(j["timing"]["output_rate"], "30");
  EXPECT_EQ(j["timing"]["output_frames"].get<int>(), 688);
  bool resample_listed = false;
  for (const auto& loss : j["losses"]) resample_listed |= loss["message"].get<std::string>().find("resampled") != std::string::npos;
  EXPECT_TRUE(resample_listed);
  // The written file declares the exact rate.
  const CliRun info = RunMocap("info " + ShellQuote(out) + " --json");
  EXPECT_NE(info.out.find("\"30\""), std::string::npos) << info.out;
  // --strict refuses the lossy conversion (exit 1) and leaves no output behind.
  const auto strict_out = dir.path / "strict.bvh";
  EXPECT_EQ(RunMocap("convert " + ShellQuote(Cmu()) + " " + ShellQuote(strict_out) + " --fps 30 --strict").code, 1);
  EXPECT_FALSE(std::filesystem::exists(strict_out));
  // Upsampling by a whole factor keeps every key: not a loss, strict accepts it.
  EXPECT_EQ(RunMocap("convert " + ShellQuote(out) + " " + ShellQuote(dir.path / "up.bvh") + " --fps 60 --strict").code, 0);
}

TEST(CliResample, NtscRateStaysRationalAndTimeOptionsWork) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("resample_ntsc");
  const auto ntsc = dir.path / "ntsc.bvh";
  ASSERT_EQ(RunMocap("convert " + ShellQuote(Cmu()) + " " + ShellQuote(ntsc) + " --fps 24000/1001").code, 0);
  const std::string text = ReadText(ntsc);
  // 1001/24000 written with round-trip precision, re-detected as the exact rational.
  EXPECT_NE(text.find("0.04170833333333333\n"), std::string::npos) << text.substr(text.find("Frame Time"), 40);
  const auto info = ParseJson(RunMocap("info " + ShellQuote(ntsc) + " --json").out);
  ASSERT_FALSE(info.is_discarded());
  EXPECT_EQ(info["rate"], "24000/1001");
  // --time keeps the rows in [1, 2] s (frame time 0.0083333: rows 121..240, row 120 lies at
  // 0.999996 s); --time-scale 2 then halves the rate.
  const auto cut = dir.path / "cut.bvh";
  ASSERT_EQ(RunMocap("convert " + ShellQuote(Cmu()) + " " + ShellQuote(cut) + " --time 1:2 --time-scale 2").code, 0);
  const auto j = ParseJson(RunMocap("info " + ShellQuote(cut) + " --json").out);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["frame_count"].get<int>(), 120);
  EXPECT_EQ(j["rate"], "60");
  EXPECT_EQ(RunMocap("convert " + ShellQuote(Cmu()) + " " + ShellQuote(cut) + " --interp bogus").code, 2);
  EXPECT_EQ(RunMocap("convert " + ShellQuote(Cmu()) + " " + ShellQuote(cut) + " --time 3:1").code, 2);
  EXPECT_EQ(RunMocap("convert " + ShellQuote(Cmu()) + " " + ShellQuote(cut) + " --fps -3").code, 2);
}

}  // namespace
}  // namespace mocap::test

namespace mocap::test {
namespace {

TEST(CliResample, AmcReexpressedInEveryOrderAndAutoKeepsFk) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("amc_orders");
  const auto amc = SharedData() / "asf_amc" / "cmu" / "01_01.amc";
  const auto asf = SharedData() / "asf_amc" / "cmu" / "01.asf";
  for (const std::string order : {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "auto"}) {
    const auto out = dir.path / ("o_" + order + ".amc");
    const auto out_asf = dir.path / ("o_" + order + ".asf");
    ASSERT_EQ(RunMocap("convert " + ShellQuote(amc) + " " + ShellQuote(out) + " --skeleton " + ShellQuote(asf) +
                       " --rotation-order " + order).code, 0) << order;
    const CliRun diff = RunMocap("diff " + ShellQuote(amc) + " " + ShellQuote(out) + " --skeleton " + ShellQuote(asf) +
                                 " --skeleton-b " + ShellQuote(out_asf) + " --json --rotation-tolerance 1e-6");
    EXPECT_EQ(diff.code, 0) << order << "\n" << diff.out.substr(0, 600);
  }
}

}  // namespace
}  // namespace mocap::test
