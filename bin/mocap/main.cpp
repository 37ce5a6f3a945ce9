// SPDX-License-Identifier: MIT
// mocap: command-line front end. Subcommands register themselves (see command.h).
#include <algorithm>
#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include "cli_common.h"
#include "command.h"
#include "mocap/base/atomic_output.h"
#include "mocap/skin/skinning_jobs.h"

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
  // The version line also says which skinning kernels this machine runs (for bug reports).
  app.set_version_flag("--version", std::string("mocap (mocapkit) 0.1.0; skinning kernels: ") +
                                        std::string(mocap::skin::ActiveSkinningKernels()));
  app.footer("Exit codes: 0 ok, 1 validation/conformance failure, 2 usage error, 3 bad input, 4 I/O error.");
  app.add_flag("-q,--quiet", QuietOutput(), "No progress bars and no notes (warnings and errors still print)");
  // Subcommands hand options they do not know to this app, so --quiet may follow them too.
  app.fallthrough();
  int exit_code = kExitOk;
  auto& registry = CommandRegistry();
  std::sort(registry.begin(), registry.end(), [](const CommandEntry& a, const CommandEntry& b) { return a.order < b.order; });
  for (const CommandEntry& entry : registry) entry.setup(app, exit_code);
  // Every file a command writes joins this transaction and reaches its final name only when
  // the whole command succeeded; on any failure, exception or SIGINT/SIGTERM the temporaries
  // are removed and earlier outputs stay as they were.
  mocap::OutputTransaction outputs;
  mocap::CurrentOutputScope current_outputs(outputs);
  mocap::InstallOutputSignalHandlers();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  } catch (const std::bad_alloc&) {
    // Limits keep readers far from this; a huge --frames all selection can still get here.
    std::fputs("mocap: error: out of memory\n", stderr);
    return kExitIo;
  } catch (const std::exception& e) {
    // Library code reports through diagnostics; this only guards third-party throws.
    std::fprintf(stderr, "mocap: error: %s\n", e.what());
    return kExitBadInput;
  }
  if (exit_code != kExitOk) return exit_code;  // `outputs` removes what was staged
  mocap::Diagnostics commit;
  if (!outputs.Commit(commit)) {
    PrintDiagnostics(commit);
    return ExitCodeFor(commit);
  }
  return exit_code;
}
