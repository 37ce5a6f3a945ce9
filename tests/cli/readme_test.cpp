// SPDX-License-Identifier: MIT
// The README's two commands are the project's contract: CI must run command (2) verbatim.
#include <gtest/gtest.h>

#include "test_data.h"

namespace mocap::test {
namespace {

// The first two fenced ```sh blocks' single lines.
std::vector<std::string> ReadmeCommands(const std::string& readme) {
  std::vector<std::string> commands;
  size_t pos = 0;
  while (commands.size() < 2) {
    const size_t fence = readme.find("```sh\n", pos);
    if (fence == std::string::npos) break;
    const size_t start = fence + 6;
    const size_t end = readme.find("\n```", start);
    if (end == std::string::npos) break;
    commands.push_back(readme.substr(start, end - start));
    pos = end + 4;
  }
  return commands;
}

TEST(Readme, StartsWithTwoOneLineCommands) {
  const std::string readme = ReadText(std::filesystem::path(MOCAP_SOURCE_DIR) / "README.md");
  const std::vector<std::string> commands = ReadmeCommands(readme);
  ASSERT_EQ(commands.size(), 2u);
  for (const std::string& c : commands) {
    EXPECT_EQ(c.find('\n'), std::string::npos) << "not a single line: " << c;
    EXPECT_NE(c.find("scripts/install-deps.sh"), std::string::npos) << c;
    EXPECT_NE(c.find("cmake --build build"), std::string::npos) << c;
  }
  for (const char* step : {"mocap demo", "mocap info", "mocap fk", "mocap convert", "--rotation-order"}) {
    EXPECT_NE(commands[0].find(step), std::string::npos) << step;
  }
  EXPECT_NE(commands[1].find("ctest --test-dir build --output-on-failure"), std::string::npos);
  // Nothing but a title line and a sentence before the first command.
  EXPECT_LT(readme.find("```sh\n"), 400u);
}

TEST(Readme, CiRunsCommandTwoVerbatim) {
  const std::filesystem::path root = MOCAP_SOURCE_DIR;
  const std::vector<std::string> commands = ReadmeCommands(ReadText(root / "README.md"));
  ASSERT_EQ(commands.size(), 2u);
  const std::string ci = ReadText(root / ".ci" / "run");
  EXPECT_NE(ci.find("\n" + commands[1] + "\n"), std::string::npos) << "README command (2) not in .ci/run:\n"
                                                                    << commands[1];
  // Command (1) runs too, after (2), so the main job cannot rot.
  EXPECT_GT(ci.find("\n" + commands[0] + "\n"), ci.find("\n" + commands[1] + "\n"));
  EXPECT_NE(ci.find("\n" + commands[0] + "\n"), std::string::npos);
}

}  // namespace
}  // namespace mocap::test
