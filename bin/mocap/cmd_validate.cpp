// SPDX-License-Identifier: MIT
// mocap validate FILE [--strict] [--json]: parse, canonical conversion and the model checks
// (Skeleton::Validate, Clip::Validate). Exit 0 when valid, 3 with errors, 4 on I/O errors.
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "command.h"

namespace mocap::cli {
namespace {

using ValidateArgs = FileReportArgs;

int RunValidate(const ValidateArgs& args) {
  std::optional<formats::LoadOptions> options = args.input.ToLoadOptions();
  if (!options) return kExitUsage;
  // The checks need the first frame only: a reader still scans every frame for what it reports
  // and converts them all when a later one could fail Clip::Validate (formats::ClipFrames).
  options->clip_frames = formats::ClipFrames::kFirst;
  mocap::ParseResult<formats::LoadedMotion> result = formats::LoadMotion(args.file, *options);
  mocap::Diagnostics& diagnostics = result.diagnostics;
  if (result.value) {
    const mocap::SourceLocation where = mocap::SourceLocation::File(args.file);
    const Motion& motion = result.value->motion;
    if (const std::string problem = motion.skeleton.Validate(); !problem.empty()) {
      diagnostics.Error(mocap::DiagCode::kInvalidModel, where, "skeleton: " + problem);
    }
    if (const std::string problem = motion.clip.Validate(motion.skeleton); !problem.empty()) {
      diagnostics.Error(mocap::DiagCode::kInvalidModel, where, "clip: " + problem);
    }
  } else if (!diagnostics.HasErrors()) {
    diagnostics.Error(mocap::DiagCode::kInvalidModel, mocap::SourceLocation::File(args.file), "reader returned no motion");
  }
  if (args.input.strict) diagnostics.PromoteWarnings();
  PrintDiagnostics(diagnostics);
  const bool valid = !diagnostics.HasErrors();

  if (args.json) {
    nlohmann::ordered_json j;
    j["file"] = args.file;
    j["format"] = formats::FormatName(formats::FormatFromPath(args.file));
    j["valid"] = valid;
    j["strict"] = args.input.strict;
    j["error_count"] = diagnostics.error_count();
    j["warning_count"] = diagnostics.warning_count();
    if (result.value) {
      j["joint_count"] = result.value->motion.skeleton.joint_count();
      j["frame_count"] = result.value->file_frame_count();
    }
    nlohmann::ordered_json items = nlohmann::ordered_json::array();
    for (const mocap::Diagnostic& d : diagnostics.items()) items.push_back(DiagnosticJson(d));
    j["diagnostics"] = std::move(items);
    std::fputs(JsonText(j, 2).c_str(), stdout);
  } else if (valid) {
    std::printf("%s: valid (%d joints, %lld frames, %u warnings)\n", args.file.c_str(),
                result.value->motion.skeleton.joint_count(),
                static_cast<long long>(result.value->file_frame_count()), diagnostics.warning_count());
  } else {
    std::printf("%s: invalid (%u errors, %u warnings)\n", args.file.c_str(), diagnostics.error_count(),
                diagnostics.warning_count());
  }
  if (valid) return kExitOk;
  const int code = ExitCodeFor(diagnostics);
  return code == kExitIo ? kExitIo : kExitBadInput;
}

void SetupValidate(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<ValidateArgs>(app, "validate",
      "Check that a motion file parses and converts cleanly", exit_code, RunValidate);
  args->Register(*cmd, "Motion file", "Print a JSON report on stdout");
}

MOCAP_REGISTER_COMMAND(40, SetupValidate);

}  // namespace
}  // namespace mocap::cli
