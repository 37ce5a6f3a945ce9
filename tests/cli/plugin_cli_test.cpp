// SPDX-License-Identifier: MIT
// The modules (base/plugin.h) as the program uses them: the program itself does not load
// Assimp, cairo or OpenEXR; commands that do not need a module run without one; a command that
// needs a missing module fails with an error that names it, and writes nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli_run.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

// `mocap ARGS` with MOCAP_PLUGIN_DIR naming `plugins` (the only folder then searched).
CliRun RunWithPluginDir(const fs::path& plugins, const std::string& args) {
  CliRun run;
  const fs::path err = plugins.parent_path() / "stderr.txt";
  run.code = RunCommand("MOCAP_PLUGIN_DIR=" + ShellQuote(plugins) + " " + ShellQuote(CliPath()) + " " + args +
                            " </dev/null 2>" + ShellQuote(err),
                        &run.out);
  run.err = ReadText(err);
  return run;
}

TEST(CliPlugins, ProgramLoadsNoModuleLibraryAtStart) {
  std::string trace;  // what the dynamic loader would load, as ldd prints it
  ASSERT_EQ(RunCommand("LD_TRACE_LOADED_OBJECTS=1 " + ShellQuote(CliPath()), &trace), 0);
  ASSERT_NE(trace.find("libstdc++"), std::string::npos) << trace;
  for (const char* lib : {"libassimp", "libcairo", "libOpenEXR", "libX11", "libdraco"}) {
    EXPECT_EQ(trace.find(lib), std::string::npos) << lib << " is loaded at start:\n" << trace;
  }
}

TEST(CliPlugins, CommandsWithoutModulesRunWithNone) {
  const TempDirGuard dir("plugins_none");
  const fs::path none = dir.path / "no_modules";
  fs::create_directories(none);
  const std::string walk = (dir.path / "walk.bvh").string();
  ASSERT_EQ(RunWithPluginDir(none, "demo " + ShellQuote(walk) + " --seconds 2").code, 0);
  // FBX is the suite's own writer, not Assimp's.
  for (const char* out : {"w.glb", "w.fbx", "w.amc"}) {
    const std::string target = (dir.path / out).string();
    const CliRun run = RunWithPluginDir(none, "convert " + ShellQuote(walk) + " " + ShellQuote(target));
    EXPECT_EQ(run.code, 0) << out << ": " << run.err;
    EXPECT_TRUE(fs::exists(target)) << out;
  }
  const CliRun info = RunWithPluginDir(none, "info " + ShellQuote(walk));
  EXPECT_EQ(info.code, 0) << info.err;
  EXPECT_NE(info.out.find("joints:"), std::string::npos) << info.out;
}

TEST(CliPlugins, MissingModuleFailsNamingItAndWritesNothing) {
  MOCAP_REQUIRE_SHARED();
  const TempDirGuard dir("plugins_missing");
  const fs::path none = dir.path / "no_modules";
  fs::create_directories(none);
  const std::string walk = (dir.path / "walk.bvh").string();
  ASSERT_EQ(RunMocap("demo " + ShellQuote(walk) + " --seconds 2").code, 0);
  struct Case {
    std::string args, output, says, module;
    int code;
  };
  const std::string motion = (SharedData() / "bvh" / "makehuman" / "face-poseunits.bvh").string();
  const std::string mesh = (SharedData() / "body_models" / "makehuman").string();
  std::vector<Case> cases = {
      {"convert " + ShellQuote(walk) + " " + ShellQuote(dir.path / "w.dae"), "w.dae", "Assimp support is not available",
       "mocap_assimp.so", 4},
      {"plot " + ShellQuote(walk) + " --joint LeftArm -o " + ShellQuote(dir.path / "p.png"), "p.png",
       "drawing (cairo) is not available", "mocap_pictures.so", 1},
      {"preview " + ShellQuote(walk) + " -o " + ShellQuote(dir.path / "s.png"), "s.png", "drawing (cairo) is not available",
       "mocap_pictures.so", 1},
  };
#ifdef MOCAP_HAVE_OPENEXR
  cases.push_back({"skin " + ShellQuote(motion) + " --mesh " + ShellQuote(mesh) + " -o " + ShellQuote(dir.path / "s.exr") +
                       " --fps 4",
                   "s.exr", "OpenEXR support is not available", "mocap_exr.so", 4});
#endif
  for (const Case& c : cases) {
    const CliRun run = RunWithPluginDir(none, c.args);
    EXPECT_EQ(run.code, c.code) << c.args << "\n" << run.err;
    EXPECT_NE(run.err.find(c.says), std::string::npos) << run.err;
    EXPECT_NE(run.err.find((none / c.module).string() + ": not there"), std::string::npos) << run.err;
    EXPECT_FALSE(fs::exists(dir.path / c.output)) << c.output;
    // With the build tree's modules the same command succeeds.
    const CliRun ok = RunMocap(c.args);
    EXPECT_EQ(ok.code, 0) << c.args << "\n" << ok.err;
    EXPECT_TRUE(fs::exists(dir.path / c.output)) << c.output;
  }
  size_t files = 0;
  for (const auto& entry : fs::directory_iterator(dir.path)) files += entry.is_regular_file();
  EXPECT_GE(files, cases.size() + 1);
}

}  // namespace
}  // namespace mocap::test
