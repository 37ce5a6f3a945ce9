// SPDX-License-Identifier: MIT
// mocap: command-line front end. Subcommands register themselves (see command.h).
#include <algorithm>
#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <string_view>
#include <utility>

#include "cli_common.h"
#include "batch.h"
#include "command.h"
#include "mocap/base/atomic_output.h"
#include "mocap/skin/skinning_jobs.h"

namespace mocap::cli {
std::vector<CommandEntry>& CommandRegistry() {
  static std::vector<CommandEntry> registry;
  return registry;
}

namespace {
std::vector<std::string>& CommandLineStorage() {
  static std::vector<std::string> args;
  return args;
}
}  // namespace
}  // namespace mocap::cli

namespace {

// One example per command, shown by `mocap COMMAND --help` above the exit codes.
void AddHelpExamples(CLI::App& app) {
  static const std::pair<const char*, const char*> kExamples[] = {
      {"info", "mocap info walk.bvh --json"},
      {"convert", "mocap convert walk.bvh walk.glb --fps 30"},
      {"fk", "mocap fk walk.bvh --frames 0,30,60"},
      {"validate", "mocap validate walk.bvh --strict"},
      {"plot", "mocap plot walk.bvh --joint LeftUpLeg --compare walk60.bvh -o leftupleg.png"},
      {"preview", "mocap preview walk.bvh --view side -o walk_side.png"},
      {"view", "mocap view walk.bvh walk.glb -o compare.html"},
      {"diff", "mocap diff walk.bvh walk.glb --json"},
      {"skin", "mocap skin walk_mh.bvh --mesh makehuman/ --method dqs -o body.pc2"},
      {"retarget", "mocap retarget 01_01.bvh --to makehuman/default.mhskel -o walk_mh.bvh"},
      {"scape", "mocap scape eval body.scape --shape shape.json --pose walk.bvh -o body.glb"},
      {"scape synth", "mocap scape synth --makehuman makehuman/ --poses 100 --shapes 100 --seed 1 --motion 01_01.bvh -o set"},
      {"scape train", "mocap scape train --poses set/poses --shapes set/shapes -o body.scape"},
      {"scape eval", "mocap scape eval body.scape --shape shape.json --pose walk.bvh -o body.pc2"},
      {"scape fit", "mocap scape fit body.scape --mesh scan_registered.obj -o shape.json"},
      {"scape render", "mocap scape render body.scape --shape shape.json --camera front.json -o front.png"},
      {"scape measure", "mocap scape measure body.obj --json"},
      {"scape reshape", "mocap scape reshape body.scape --shape shape.json --shapes set/shapes --set height=+5% -o taller.obj"},
      {"register", "mocap register template.obj scan.ply --markers markers.json -o registered.obj"},
      {"deform-transfer",
       "mocap deform-transfer --source-ref horse-ref.obj --source-posed horse-01.obj --target-ref camel-ref.obj "
       "--markers horse_camel.cons -o camel-01.obj"},
      {"demo", "mocap demo walk.bvh --fps 30 --seconds 4 --character walk_character.glb"},
      {"batch", "mocap batch job.json -j 2 --log job.jsonl"},
      {"completion", "mocap completion bash > ~/.local/share/bash-completion/completions/mocap"},
  };
  for (const auto& [path, example] : kExamples) {
    CLI::App* command = &app;
    for (size_t start = 0; command && start <= std::string_view(path).size();) {
      const std::string_view rest = std::string_view(path).substr(start);
      const std::string name(rest.substr(0, rest.find(' ')));
      try {
        command = command->get_subcommand_ptr(name).get();
      } catch (const CLI::OptionNotFound&) {
        command = nullptr;  // an example of a command this build does not have
      }
      start += name.size() + 1;
    }
    if (command) command->footer(std::string("Example:\n  ") + example + "\n\n" + app.get_footer());
  }
}

}  // namespace

namespace mocap::cli {

const std::vector<std::string>& CommandLine() { return CommandLineStorage(); }

int RunMocap(int argc, char** argv) {
  CommandLineStorage().assign(argv, argv + argc);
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
  AddHelpExamples(app);
  // The top level's example (after the commands' footers, which end with the exit codes).
  app.footer("Example:\n  mocap convert walk.bvh walk.glb && mocap preview walk.glb -o walk.png\n"
             "Run `mocap COMMAND --help` for a command's options and an example.\n\n" + app.get_footer());
  // Every file a command writes joins this transaction and reaches its final name only when
  // the whole command succeeded; on any failure, exception or SIGINT/SIGTERM the temporaries
  // are removed and earlier outputs stay as they were.
  mocap::OutputTransaction outputs;
  mocap::CurrentOutputScope current_outputs(outputs);
  // The libraries' long stages (reading, converting, retargeting, writing) as a progress bar.
  TerminalProgress progress;
  mocap::ProgressScope current_progress(progress);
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

}  // namespace mocap::cli

int main(int argc, char** argv) { return mocap::cli::RunMocap(argc, argv); }
