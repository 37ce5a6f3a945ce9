// SPDX-License-Identifier: MIT
// mocap: command-line front end. Subcommands register themselves (see command.h).
#include <algorithm>
#include <cstdio>

#include "command.h"

namespace mocap::cli {
std::vector<CommandEntry>& CommandRegistry() {
  static std::vector<CommandEntry> registry;
  return registry;
}
}  // namespace mocap::cli

int main(int argc, char** argv) {
  using namespace mocap::cli;
  CLI::App app{"mocap: motion-capture conversion, inspection, skinning and retargeting"};
  app.require_subcommand(1);
  int exit_code = kExitOk;
  auto& registry = CommandRegistry();
  std::sort(registry.begin(), registry.end(), [](const CommandEntry& a, const CommandEntry& b) { return a.order < b.order; });
  for (const CommandEntry& entry : registry) entry.setup(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }
  return exit_code;
}
