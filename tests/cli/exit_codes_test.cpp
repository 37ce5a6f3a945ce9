// SPDX-License-Identifier: MIT
// Stable exit codes of the mocap CLI: 0 ok, 1 conformance failure, 2 usage, 3 bad input, 4 I/O.
#include <gtest/gtest.h>

#include <fstream>

#include "cli_run.h"

namespace mocap::test {
namespace {

TEST(CliExitCodes, NoSubcommandIsUsageError) {
  const CliRun run = RunMocap("");
  EXPECT_EQ(run.code, 2) << run.err;
}

TEST(CliExitCodes, UnknownSubcommandIsUsageError) {
  EXPECT_EQ(RunMocap("frobnicate x.bvh").code, 2);
}

TEST(CliExitCodes, UnknownOptionIsUsageError) {
  EXPECT_EQ(RunMocap("info " + ShellQuote(CliData("two_joints_hand_computed.bvh")) + " --no-such-option").code, 2);
}

TEST(CliExitCodes, MissingPositionalIsUsageError) {
  EXPECT_EQ(RunMocap("info").code, 2);
  EXPECT_EQ(RunMocap("convert " + ShellQuote(CliData("two_joints_hand_computed.bvh"))).code, 2);
}

TEST(CliExitCodes, HelpIsOk) {
  const CliRun run = RunMocap("--help");
  EXPECT_EQ(run.code, 0);
  for (const char* command : {"info", "convert", "fk", "validate", "demo"}) {
    EXPECT_NE(run.out.find(command), std::string::npos) << command << " missing from --help:\n" << run.out;
  }
}

TEST(CliExitCodes, VersionIsOk) {
  const CliRun run = RunMocap("--version");
  EXPECT_EQ(run.code, 0);
  EXPECT_NE(run.out.find("mocapkit"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("skinning kernels: "), std::string::npos) << run.out;
}

TEST(CliExitCodes, MissingFileIsIoError) {
  const TempDirGuard dir("exit_missing");
  for (const char* command : {"info", "fk", "validate"}) {
    const CliRun run = RunMocap(std::string(command) + " " + ShellQuote(dir.path / "absent.bvh"));
    EXPECT_EQ(run.code, 4) << command << ": " << run.err;
    EXPECT_NE(run.err.find("error[GEN001]"), std::string::npos) << run.err;
  }
  EXPECT_EQ(RunMocap("convert " + ShellQuote(dir.path / "absent.bvh") + " " + ShellQuote(dir.path / "out.bvh")).code, 4);
}

TEST(CliExitCodes, UnwritableOutputIsIoError) {
  const TempDirGuard dir("exit_unwritable");
  const CliRun run = RunMocap("convert " + ShellQuote(CliData("two_joints_hand_computed.bvh")) + " " +
                              ShellQuote(dir.path / "no_such_dir" / "out.bvh"));
  EXPECT_EQ(run.code, 4) << run.err;
}

TEST(CliExitCodes, MalformedInputIsBadInputWithLocation) {
  const CliRun run = RunMocap("info " + ShellQuote(CliData("bad_number.bvh")));
  EXPECT_EQ(run.code, 3);
  // Compiler format: file:line:col: error[CODE]: message
  EXPECT_NE(run.err.find("bad_number.bvh:15:9: error[BVH003]"), std::string::npos) << run.err;
  EXPECT_TRUE(run.out.empty()) << "no data on stdout for bad input: " << run.out;
}

TEST(CliExitCodes, TruncatedInputIsBadInput) {
  const TempDirGuard dir("exit_truncated");
  const std::string text = ReadText(CliData("two_joints_hand_computed.bvh"));
  const auto path = dir.path / "truncated.bvh";
  std::ofstream(path, std::ios::binary) << text.substr(0, text.find("End Site"));
  EXPECT_EQ(RunMocap("fk " + ShellQuote(path)).code, 3);
}

TEST(CliExitCodes, UnknownExtensionIsBadInput) {
  const TempDirGuard dir("exit_extension");
  const auto path = dir.path / "motion.txt";
  std::ofstream(path) << "HIERARCHY\n";
  const CliRun run = RunMocap("info " + ShellQuote(path));
  EXPECT_EQ(run.code, 3);
  EXPECT_NE(run.err.find("GEN003"), std::string::npos) << run.err;
}

TEST(CliExitCodes, ValidInputIsOk) {
  for (const char* command : {"info", "fk", "validate"}) {
    const CliRun run = RunMocap(std::string(command) + " " + ShellQuote(CliData("two_joints_hand_computed.bvh")));
    EXPECT_EQ(run.code, 0) << command << ": " << run.err;
    EXPECT_FALSE(run.out.empty()) << command;
  }
}

TEST(CliExitCodes, BadOptionValuesAreUsageErrors) {
  const std::string in = ShellQuote(CliData("two_joints_hand_computed.bvh"));
  const TempDirGuard dir("exit_values");
  const std::string out = ShellQuote(dir.path / "out.bvh");
  EXPECT_EQ(RunMocap("convert " + in + " " + out + " --rotation-order QXZ").code, 2);
  EXPECT_EQ(RunMocap("convert " + in + " " + out + " --frames 3:1").code, 2);
  EXPECT_EQ(RunMocap("convert " + in + " " + out + " --frames 0:99").code, 2);
  EXPECT_EQ(RunMocap("convert " + in + " " + ShellQuote(dir.path / "out.xyz")).code, 2);
  EXPECT_EQ(RunMocap("fk " + in + " --frames 1,x").code, 2);
  EXPECT_EQ(RunMocap("fk " + in + " --frames 4").code, 2);
  EXPECT_EQ(RunMocap("fk " + in + " --max-joints many").code, 2);
  EXPECT_EQ(RunMocap("demo " + out + " --fps -3").code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir.path / "out.bvh"));
}

TEST(CliExitCodes, LimitsAreOptions) {
  const std::string in = ShellQuote(CliData("two_joints_hand_computed.bvh"));
  const CliRun joints = RunMocap("info " + in + " --max-joints 1");
  EXPECT_EQ(joints.code, 3);
  EXPECT_NE(joints.err.find("error["), std::string::npos) << joints.err;
  EXPECT_EQ(RunMocap("info " + in + " --max-frames 2").code, 3);
  EXPECT_EQ(RunMocap("info " + in + " --max-bytes 100").code, 3);
  // Three levels (Root > Arm > End Site): a limit of two refuses the file, three accept it.
  EXPECT_EQ(RunMocap("info " + in + " --max-depth 2").code, 3);
  EXPECT_EQ(RunMocap("info " + in + " --max-depth 3").code, 0);
  EXPECT_EQ(RunMocap("info " + in + " --max-joints 2 --max-frames 4").code, 0);
}

// --quiet (-q), before or after the subcommand: the notes go, warnings stay, the result and the
// exit code do not change; an option that is no option is still a usage error.
TEST(CliExitCodes, QuietDropsNotesButNotWarnings) {
  TempDirGuard dir("cli_quiet");
  const std::string walk = ShellQuote(dir.path / "walk.bvh");
  ASSERT_EQ(RunMocap("demo " + walk).code, 0);
  const std::string out = ShellQuote(dir.path / "walk.glb"), bvh = ShellQuote(dir.path / "walk_xyz.bvh");
  // BVH -> BVH notes its reconstruction error; BVH -> glTF warns that the unit is unknown.
  const CliRun noted = RunMocap("convert " + walk + " " + bvh + " --rotation-order XYZ");
  ASSERT_EQ(noted.code, 0) << noted.err;
  EXPECT_NE(noted.err.find("note["), std::string::npos) << noted.err;
  for (const std::string& quiet : {"--quiet convert " + walk + " " + bvh + " --rotation-order XYZ",
                                   "convert " + walk + " " + bvh + " --rotation-order XYZ -q"}) {
    const CliRun run = RunMocap(quiet);
    EXPECT_EQ(run.code, 0) << quiet << "\n" << run.err;
    EXPECT_EQ(run.err.find("note["), std::string::npos) << quiet << "\n" << run.err;
    EXPECT_EQ(run.out, noted.out) << quiet;
  }
  const CliRun warned = RunMocap("convert " + walk + " " + out + " --quiet");
  EXPECT_EQ(warned.code, 0) << warned.err;
  EXPECT_NE(warned.err.find("warning[GEN007]"), std::string::npos) << warned.err;
  EXPECT_EQ(RunMocap("convert " + walk + " " + out + " --quiett").code, 2);
}

// Under --quiet a clean run of the commands that talk most (skin and its rig summary, notes and
// "wrote" lines; demo, preview, plot, diff, batch) prints nothing on stderr, and the same run
// without it does.
TEST(CliExitCodes, QuietSilencesEveryCommandsNotes) {
  TempDirGuard dir("cli_quiet_all");
  const std::string walk = ShellQuote(dir.path / "walk.bvh"), glb = ShellQuote(dir.path / "walk.glb");
  const std::string job = (dir.path / "job.json").string();
  std::ofstream(job) << R"({"tasks": [{"command": "convert", "input": "walk.bvh", "output": "again.bvh"}]})";
  const std::vector<std::string> commands = {
      "demo " + walk + " --character " + glb,
      "skin " + glb + " --mesh " + glb + " -o " + ShellQuote(dir.path / "walk.pc2"),
      "preview " + walk + " -o " + ShellQuote(dir.path / "sheet.png"),
      "plot " + walk + " --joint LeftUpLeg -o " + ShellQuote(dir.path / "plot.png"),
      "diff " + walk + " " + walk,
      "batch " + ShellQuote(job),
  };
  for (const std::string& command : commands) {
    const CliRun loud = RunMocap(command);
    ASSERT_EQ(loud.code, 0) << command << "\n" << loud.err;
    if (command.rfind("diff", 0) != 0) {  // diff prints on stdout only
      EXPECT_FALSE(loud.err.empty()) << command;
    }
    const CliRun quiet = RunMocap("-q " + command);
    EXPECT_EQ(quiet.code, 0) << command << "\n" << quiet.err;
    EXPECT_EQ(quiet.err, "") << command;
  }
}

}  // namespace
}  // namespace mocap::test
