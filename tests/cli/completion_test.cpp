// SPDX-License-Identifier: MIT
// `mocap completion bash` (issue 18): a script bash accepts, generated from the CLI definition,
// that completes every command, nested command and option; and every command's --help ends with
// an example of itself.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "cli_run.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

// The commands `mocap [PATH] --help` lists under "Subcommands:".
std::vector<std::string> ListedCommands(const std::string& path) {
  const CliRun run = RunMocap(path + " --help");
  EXPECT_EQ(run.code, 0) << run.err;
  std::vector<std::string> names;
  std::istringstream lines(run.out.substr(std::min(run.out.size(), run.out.find("Subcommands:"))));
  const std::regex entry(R"(^  ([a-z][a-z-]*) )");
  std::smatch m;
  std::string line;
  std::getline(lines, line);  // "Subcommands:"
  while (std::getline(lines, line) && !line.empty()) {
    if (std::regex_search(line, m, entry)) names.push_back(m[1]);
  }
  return names;
}

struct Completion {
  TempDirGuard dir{"completion"};
  fs::path script = dir.path / "mocap.bash";
  Completion() {
    const CliRun run = RunMocap("completion bash");
    EXPECT_EQ(run.code, 0) << run.err;
    std::ofstream(script) << run.out;
  }
  // What bash offers for the words (the last one being completed), one per line.
  std::string Complete(const std::string& words) {
    std::string out;
    const std::string command = "cd " + ShellQuote(dir.path) + " && bash -c 'source " + ShellQuote(script) +
                                "; COMP_WORDS=(" + words + "); COMP_CWORD=$((${#COMP_WORDS[@]} - 1)); " +
                                "_mocap; printf \"%s\\n\" \"${COMPREPLY[@]}\"'";
    EXPECT_EQ(RunCommand(command, &out), 0) << command << "\n" << out;
    return out;
  }
};

TEST(CliCompletion, BashCompletesEveryCommandNestedCommandAndOption) {
  Completion c;
  std::string out;
  ASSERT_EQ(RunCommand("bash -n " + ShellQuote(c.script) + " 2>&1", &out), 0) << out;
  const std::vector<std::string> commands = ListedCommands("");
  ASSERT_GE(commands.size(), 10u);
  for (const std::string& name : commands) {
    EXPECT_NE(c.Complete("mocap " + name.substr(0, 2)).find(name + "\n"), std::string::npos) << name;
  }
  const std::vector<std::string> nested = ListedCommands("scape");
  ASSERT_GE(nested.size(), 5u);
  for (const std::string& name : nested) {
    EXPECT_NE(c.Complete("mocap scape " + name.substr(0, 2)).find(name + "\n"), std::string::npos) << name;
    // Options after a global one and after values.
    EXPECT_NE(c.Complete("mocap -q scape " + name + " x.obj --he").find("--help\n"), std::string::npos) << name;
  }
  EXPECT_EQ(c.Complete("mocap convert walk.bvh --no-s"), "--no-skin\n");
  EXPECT_EQ(c.Complete("mocap scape synth --random-p"), "--random-poses\n");
  // Values of a command that takes files are file names.
  std::ofstream(c.dir.path / "walk.bvh") << "";
  EXPECT_EQ(c.Complete("mocap info wa"), "walk.bvh\n");
}

TEST(CliCompletion, EveryCommandsHelpEndsWithAnExampleOfItself) {
  std::vector<std::string> paths = ListedCommands("");
  for (const std::string& name : ListedCommands("scape")) paths.push_back("scape " + name);
  for (const std::string& path : paths) {
    const CliRun run = RunMocap(path + " --help");
    EXPECT_EQ(run.code, 0) << path;
    EXPECT_NE(run.out.find("Example:\n  mocap " + path + " "), std::string::npos) << path << "\n" << run.out;
  }
  // The top level too, and it points to the commands' help.
  const CliRun top = RunMocap("--help");
  EXPECT_EQ(top.code, 0);
  EXPECT_NE(top.out.find("Example:\n  mocap convert "), std::string::npos) << top.out;
  EXPECT_NE(top.out.find("mocap COMMAND --help"), std::string::npos) << top.out;
}

}  // namespace
}  // namespace mocap::test
