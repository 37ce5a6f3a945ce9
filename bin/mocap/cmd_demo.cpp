// SPDX-License-Identifier: MIT
// mocap demo OUT [--fps R] [--seconds S]: writes the bundled procedural walk (21 joints,
// centimetres, Y up) in the format of OUT's extension.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "cli_common.h"
#include "command.h"
#include "mocap/demo/demo_motion.h"

namespace mocap::cli {
namespace {

struct DemoArgs {
  std::string out;
  std::string fps = "30";
  double seconds = 2.0;
};

int RunDemo(const DemoArgs& args) {
  demo::DemoWalkOptions options;
  const std::optional<FrameRate> rate = ParseFrameRate(args.fps);
  if (!rate) return UsageError("demo", "--fps '" + args.fps + "' is not a frame rate (examples: 30, 30000/1001)");
  options.rate = *rate;
  options.seconds = args.seconds;
  if (demo::DemoWalkFrameCount(options) < 0) {
    return UsageError("demo", "--seconds must be finite and >= 0, and the walk at most 1e6 frames");
  }
  if (int rc = CheckMotionOutput("demo", args.out); rc != kExitOk) return rc;
  mocap::Diagnostics diagnostics;
  std::optional<Motion> motion = demo::GenerateDemoWalk(options, diagnostics);
  if (!motion) {
    PrintDiagnostics(diagnostics);
    return kExitUsage;
  }
  const formats::SourceInfo layout = demo::DemoWalkSourceInfo();
  formats::SaveOptions save;
  save.source = &layout;
  diagnostics.Append(formats::SaveMotion(args.out, *motion, save));
  PrintDiagnostics(diagnostics);
  return ExitCodeFor(diagnostics);
}

void SetupDemo(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<DemoArgs>(app, "demo",
      "Write the bundled procedural walk (21 joints) to OUT", exit_code, RunDemo);
  cmd->add_option("OUT", args->out, "Output file; the format comes from the extension (.bvh, ...)")->required();
  cmd->add_option("--fps", args->fps, "Frame rate, e.g. 30, 120 or 30000/1001")->capture_default_str();
  cmd->add_option("--seconds", args->seconds, "Duration in seconds (frames = round(seconds*fps) + 1)")
      ->capture_default_str();
}

MOCAP_REGISTER_COMMAND(90, SetupDemo);

}  // namespace
}  // namespace mocap::cli
