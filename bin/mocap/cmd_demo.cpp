// SPDX-License-Identifier: MIT
// mocap demo OUT [--fps R] [--seconds S] [--character CHAR.glb]: writes the bundled procedural
// walk (21 joints, centimetres, Y up) in the format of OUT's extension, and with --character
// also a simple procedural character skinned to it, playing the walk, as .glb/.gltf.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "cli_common.h"
#include "command.h"
#include "mocap/demo/demo_character.h"
#include "mocap/demo/demo_motion.h"
#include "mocap/formats/gltf.h"

namespace mocap::cli {
namespace {

struct DemoArgs {
  std::string out;
  std::string character;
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
  const std::string character_ext = formats::LowerExtension(args.character);
  if (!args.character.empty() && character_ext != ".glb" && character_ext != ".gltf") {
    return UsageError("demo", "--character '" + args.character + "': the character is written as .glb or .gltf");
  }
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
  if (!diagnostics.HasErrors() && !args.character.empty()) {
    const skin::SkinnedMesh character = demo::MakeDemoCharacter(motion->skeleton);
    formats::GltfWriteOptions gltf_options;
    gltf_options.binary = character_ext == ".glb";
    gltf_options.options_text = "mocap demo --character";
    const std::vector<Clip> clips = {motion->clip};
    diagnostics.Append(formats::WriteGltf(args.character, motion->skeleton, clips,
                                          std::span<const skin::SkinnedMesh>(&character, 1), gltf_options));
    if (!diagnostics.HasErrors() && !QuietOutput()) {
      std::fprintf(stderr, "mocap demo: wrote the walk to %s and the character (%zu vertices, %zu triangles) to %s\n",
                   args.out.c_str(), character.mesh.vertex_count(), character.mesh.triangle_count(),
                   args.character.c_str());
    }
  }
  PrintDiagnostics(diagnostics);
  return ExitCodeFor(diagnostics);
}

void SetupDemo(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<DemoArgs>(app, "demo",
      "Write the bundled procedural walk (21 joints) to OUT", exit_code, RunDemo);
  cmd->add_option("OUT", args->out, "Output file; the format comes from the extension (.bvh, ...)")->required();
  cmd->add_option("--fps", args->fps, "Frame rate, e.g. 30, 120 or 30000/1001")->capture_default_str();
  cmd->add_option("--character", args->character,
                  "Also write a procedural character skinned to the walk and playing it (.glb or .gltf)");
  cmd->add_option("--seconds", args->seconds, "Duration in seconds (frames = round(seconds*fps) + 1)")
      ->capture_default_str();
}

MOCAP_REGISTER_COMMAND(90, SetupDemo);

}  // namespace
}  // namespace mocap::cli
