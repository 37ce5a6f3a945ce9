// SPDX-License-Identifier: MIT
// mocap retarget MOTION --to TARGET -o OUT [--map FILE] [--root-scale auto|none|F]
//                [--feet lock|none] [--report FILE.json]
// TARGET is any skeleton-bearing file LoadMotion reads (BVH, ASF/AMC, glTF, ...) or a MakeHuman
// .mhskel (read with base.obj and its weights file from the same folder, which give the joint
// positions). The output holds the target skeleton with the retargeted clip, in the format of
// OUT's extension.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_common.h"
#include "command.h"
#include "mocap/formats/makehuman.h"
#include "mocap/retarget/joint_map.h"
#include "mocap/retarget/retarget_job.h"

namespace mocap::cli {
namespace {

struct RetargetArgs {
  std::string in, to, out, map, report;
  std::string root_scale = "auto";
  std::string feet = "none";
  InputOptions input;
  OutputCoordinateOptions output;  // --out-units, --out-up, ... of a BVH or ASF/AMC output
  bool no_skin = false;            // glTF output: the joints as nodes only
};

std::optional<Skeleton> LoadTargetSkeleton(const std::string& path, const InputOptions& input, int& exit_code) {
  if (formats::LowerExtension(path) == ".mhskel") {
    const std::filesystem::path p(path);
    formats::MakeHumanPaths paths = formats::MakeHumanFolderPaths(p.parent_path().string());
    paths.skeleton = path;
    formats::MakeHumanOptions options;
    options.compute_normals = false;
    mocap::ParseResult<formats::MakeHumanBody> body = formats::LoadMakeHuman(paths, options);
    PrintDiagnostics(body.diagnostics);
    if (!body.value) {
      exit_code = body.diagnostics.HasErrors() ? ExitCodeFor(body.diagnostics) : kExitBadInput;
      return std::nullopt;
    }
    return std::move(body.value->skeleton);
  }
  std::optional<formats::LoadedMotion> loaded = LoadForCommand(path, input, exit_code);
  if (!loaded) return std::nullopt;
  return std::move(loaded->motion.skeleton);
}

// --root-scale, --feet and the output format: kExitOk, else the usage error's exit code.
int ParseRetargetOptions(const RetargetArgs& args, retarget::RetargetOptions& options) {
  if (args.root_scale == "auto") {
    options.root_scale.mode = retarget::RootScale::Mode::kAuto;
  } else if (args.root_scale == "none") {
    options.root_scale.mode = retarget::RootScale::Mode::kNone;
  } else {
    char* end = nullptr;
    const double f = std::strtod(args.root_scale.c_str(), &end);
    if (end == args.root_scale.c_str() || *end != '\0' || !(f > 0) || !std::isfinite(f)) {
      return UsageError("retarget", "--root-scale '" + args.root_scale + "' is not auto, none or a positive number");
    }
    options.root_scale.mode = retarget::RootScale::Mode::kFactor;
    options.root_scale.factor = f;
  }
  if (args.feet == "lock") {
    options.feet = retarget::FeetMode::kLock;
  } else if (args.feet != "none") {
    return UsageError("retarget", "--feet '" + args.feet + "' is not lock or none");
  }
  return CheckMotionOutput("retarget", args.out);
}

// Reads and parses --map (when given) into `user`: kExitOk, else the exit code (diagnostics printed).
int LoadUserMap(const RetargetArgs& args, std::optional<retarget::UserMap>& user) {
  if (args.map.empty()) return kExitOk;
  mocap::Diagnostics diagnostics;
  const std::optional<std::string> text = mocap::ReadFileBytes(args.map, 64ull << 20, diagnostics);
  if (text) user = retarget::ParseUserMap(*text, args.map, diagnostics);
  if (user) return kExitOk;
  PrintDiagnostics(diagnostics);
  return text ? kExitBadInput : ExitCodeFor(diagnostics);
}

// Appends the retarget library's diagnostics (which have no location) located at `where`.
void AppendAt(const mocap::Diagnostics& from, const mocap::SourceLocation& where, mocap::Diagnostics& to) {
  for (mocap::Diagnostic d : from.items()) {
    d.where = where;
    to.Report(std::move(d));
  }
}

void PrintRetargetSummary(const RetargetArgs& args, const retarget::JointMap& map,
                          const retarget::RetargetResult& result, const retarget::DirectionStats& directions) {
  std::printf("retarget: %s -> %s: %zu joint pairs (source preset %s, target preset %s), %zu target joints at rest\n",
              args.in.c_str(), args.to.c_str(), map.pairs.size(),
              map.source.preset.empty() ? "none" : map.source.preset.c_str(),
              map.target.preset.empty() ? "none" : map.target.preset.c_str(), map.unmapped_target.size());
  std::printf("root scale %s, ground offset %s; bone directions: mean %.4f deg, max %.4f deg over %lld bones\n",
              FormatDouble(result.root_scale).c_str(), FormatDouble(result.ground_offset).c_str(),
              directions.mean_deg, directions.max_deg, static_cast<long long>(directions.bones));
  std::printf("foot skating (leg lengths/s): source %.5f, target %.5f -> %.5f (feet %s)\n", result.feet.source_skating,
              result.feet.target_skating_before, result.feet.target_skating_after, args.feet.c_str());
}

// --report: the mapping report with the figures of the run.
void WriteRetargetReport(const RetargetArgs& args, const retarget::RetargetOutcome& outcome, mocap::Diagnostics& diagnostics) {
  nlohmann::json report = nlohmann::json::parse(retarget::RetargetReportJson(outcome, args.feet), nullptr, false);
  report["source_file"] = args.in;
  report["target_file"] = args.to;
  mocap::WriteFileBytes(args.report, JsonText(report, 2), diagnostics);
}

int RunRetarget(const RetargetArgs& args) {
  retarget::RetargetOptions options;
  if (int rc = ParseRetargetOptions(args, options); rc != kExitOk) return rc;
  std::optional<retarget::UserMap> user;
  if (int rc = LoadUserMap(args, user); rc != kExitOk) return rc;

  int exit_code = kExitOk;
  std::optional<formats::LoadedMotion> source = LoadForCommand(args.in, args.input, exit_code);
  if (!source) return exit_code;
  InputOptions target_input = args.input;
  target_input.skeleton_path.clear();
  // --units/--up/... describe MOTION; the target keeps what its own file declares.
  target_input.units.clear();
  target_input.up.clear();
  target_input.forward.clear();
  target_input.handedness.clear();
  std::optional<Skeleton> target = LoadTargetSkeleton(args.to, target_input, exit_code);
  if (!target) return exit_code;
  retarget::JointMapOptions map_options;
  map_options.user = user ? &*user : nullptr;
  retarget::RetargetOutcome retargeted = retarget::RetargetMotion(std::move(source->motion), *target, map_options, options);
  mocap::Diagnostics diagnostics;
  const mocap::SourceLocation map_where = mocap::SourceLocation::File(args.map.empty() ? args.to : args.map);
  AppendAt(retargeted.diagnostics, map_where, diagnostics);
  if (!retargeted.ok()) {
    PrintDiagnostics(diagnostics);
    return kExitBadInput;
  }
  const retarget::JointMap& map = retargeted.map;
  const retarget::RetargetResult& result = retargeted.result;
  const retarget::DirectionStats& directions = retargeted.directions;
  Motion& out = retargeted.motion;
  CoordinateReport coordinates;
  if (std::string error;
      !ApplyOutputCoordinateOptions(args.output, formats::FormatFromPath(args.out), args.out, out, coordinates, diagnostics, error)) {
    PrintDiagnostics(diagnostics);
    return UsageError("retarget", error);
  }
  formats::SaveOptions save;
  save.strict = args.input.strict;
  save.gltf_skin = !args.no_skin;
  diagnostics.Append(formats::SaveMotion(args.out, out, save));

  PrintRetargetSummary(args, map, result, directions);
  if (!args.report.empty()) {
    WriteRetargetReport(args, retargeted, diagnostics);
  }
  PrintDiagnostics(diagnostics);
  return ExitCodeFor(diagnostics);
}

void SetupRetarget(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RetargetArgs>();
  CLI::App* cmd = app.add_subcommand("retarget", "Transfer a motion onto another skeleton (names, proportions and "
                                                  "rest poses may differ)");
  cmd->add_option("MOTION", args->in, "Source motion file")->required();
  cmd->add_option("--to", args->to, "Target skeleton: BVH, ASF, glTF/GLB, FBX or MakeHuman .mhskel")->required();
  cmd->add_option("-o,--output", args->out, "Output motion file (format from the extension)")->required();
  cmd->add_option("--map", args->map, "JSON joint map overriding presets and automatic matching");
  cmd->add_option("--root-scale", args->root_scale, "auto (leg length ratio) | none (units only) | a factor")
      ->capture_default_str();
  cmd->add_option("--feet", args->feet, "lock: pin feet during contacts with two-bone IK | none")->capture_default_str();
  cmd->add_option("--report", args->report, "Write the mapping and quality report as JSON");
  cmd->add_flag("--no-skin", args->no_skin, "glTF output: the joints as nodes only (default: also as a skin)");
  args->input.Register(*cmd);
  args->output.Register(*cmd, "the output (BVH, ASF/AMC; glTF and Collada are always metres, +y up)");
  cmd->callback([args, &exit_code] { exit_code = RunRetarget(*args); });
}

MOCAP_REGISTER_COMMAND(70, SetupRetarget);

}  // namespace
}  // namespace mocap::cli
