// SPDX-License-Identifier: MIT
// mocap convert IN OUT [--rotation-order ORDER|keep|auto] [--frames A:B] [--strict] ...
// Formats come from the extensions. BVH -> BVH with the kept rotation orders works on the
// document itself (ParseBvh, KeepFrames, WriteBvh), so every value is carried over exactly.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cli_common.h"
#include "command.h"
#include "mocap/formats/bvh.h"

namespace mocap::cli {
namespace {

struct ConvertArgs {
  std::string in;
  std::string out;
  std::string rotation_order = "keep";
  std::string frames;
  InputOptions input;
};

struct OrderChoice {
  std::optional<EulerOrder> order;  // empty: keep (or auto)
  bool automatic = false;
};

bool IsEulerFormat(formats::FileFormat format) {
  return format == formats::FileFormat::kBvh || format == formats::FileFormat::kAmc ||
         format == formats::FileFormat::kAsf;
}

// Under --strict a lossy conversion fails: every kLossy warning becomes an error.
void ApplyStrictLoss(formats::Diagnostics& diagnostics, bool strict) {
  if (!strict) return;
  bool lossy = false;
  for (const formats::Diagnostic& d : diagnostics.items()) {
    lossy = lossy || (d.code == formats::DiagCode::kLossy && d.severity == formats::Severity::kWarning);
  }
  if (lossy) diagnostics.PromoteWarnings();
}

int ConvertBvhDocument(const ConvertArgs& args, const formats::LoadOptions& load, const OrderChoice& order) {
  formats::Diagnostics diagnostics;
  const std::optional<std::string> bytes = formats::ReadFileBytes(args.in, load.limits.max_bytes, diagnostics);
  if (!bytes) {
    PrintDiagnostics(diagnostics);
    return ExitCodeFor(diagnostics);
  }
  formats::BvhParseOptions parse_options;
  parse_options.strict = load.strict;
  parse_options.limits = load.limits;
  formats::ParseResult<formats::BvhDocument> parsed = formats::ParseBvh(*bytes, args.in, parse_options);
  diagnostics.Append(parsed.diagnostics);
  if (!parsed.ok()) {
    PrintDiagnostics(diagnostics);
    return diagnostics.HasErrors() ? ExitCodeFor(diagnostics) : kExitBadInput;
  }
  formats::BvhDocument& document = *parsed.value;
  if (!args.frames.empty()) {
    int64_t first = 0, last = 0;
    std::string error;
    if (!ParseFrameRange(args.frames, document.frame_count, first, last, error)) {
      PrintDiagnostics(diagnostics);
      return UsageError("convert", "--frames: " + error);
    }
    formats::KeepFrames(document, first, last);
  }
  // The canonical conversion validates the document even when the order is kept.
  formats::ParseResult<Motion> canonical = formats::ToCanonical(document, args.in);
  diagnostics.Append(canonical.diagnostics);
  if (!canonical.ok()) {
    PrintDiagnostics(diagnostics);
    return diagnostics.HasErrors() ? ExitCodeFor(diagnostics) : kExitBadInput;
  }

  std::string text;
  if (!order.order && !order.automatic) {
    text = formats::WriteBvh(document);
  } else {
    formats::BvhFromCanonicalOptions options;
    options.layout = &document;
    options.rotation_order = order.order;
    options.rotation_order_auto = order.automatic;
    formats::Diagnostics write_diagnostics;
    const formats::BvhDocument reordered = formats::FromCanonical(*canonical.value, options, write_diagnostics);
    for (const formats::Diagnostic& d : write_diagnostics.items()) {
      formats::Diagnostic copy = d;
      if (copy.where.file.empty()) copy.where.file = args.out;
      diagnostics.Report(std::move(copy));
    }
    text = formats::WriteBvh(reordered);
  }
  ApplyStrictLoss(diagnostics, load.strict);
  if (!diagnostics.HasErrors()) formats::WriteFileBytes(args.out, text, diagnostics);
  PrintDiagnostics(diagnostics);
  return ExitCodeFor(diagnostics);
}

int ConvertMotion(const ConvertArgs& args, const formats::LoadOptions& load, const OrderChoice& order) {
  formats::ParseResult<formats::LoadedMotion> loaded = formats::LoadMotion(args.in, load);
  formats::Diagnostics diagnostics = loaded.diagnostics;
  if (!loaded.ok()) {
    PrintDiagnostics(diagnostics);
    return diagnostics.HasErrors() ? ExitCodeFor(diagnostics) : kExitBadInput;
  }
  Motion& motion = loaded.value->motion;
  if (!args.frames.empty()) {
    int64_t first = 0, last = 0;
    std::string error;
    if (!ParseFrameRange(args.frames, motion.clip.frame_count, first, last, error)) {
      PrintDiagnostics(diagnostics);
      return UsageError("convert", "--frames: " + error);
    }
    motion.clip.KeepFrames(first, last);
    // Frames are re-based: the first kept frame is time 0 of the output.
    motion.clip.start_time_s = 0.0;
  }
  const formats::FileFormat out_format = formats::FormatFromPath(args.out);
  if ((order.order || order.automatic) && !IsEulerFormat(out_format)) {
    formats::SourceLocation where;
    where.file = args.out;
    diagnostics.Note(formats::DiagCode::kInvalidArgument, where,
                     std::string("--rotation-order has no effect: ") + formats::FormatName(out_format) +
                         " stores quaternions");
  }
  formats::SaveOptions save;
  save.strict = load.strict;
  save.rotation_order = order.order;
  save.rotation_order_auto = order.automatic;
  save.source = &loaded.value->source;
  diagnostics.Append(formats::SaveMotion(args.out, motion, save));
  ApplyStrictLoss(diagnostics, load.strict);
  PrintDiagnostics(diagnostics);
  const int code = ExitCodeFor(diagnostics);
  if (code == kExitFailure) {
    // A refused lossy conversion leaves no output behind for a pipeline to pick up.
    std::error_code ec;
    std::filesystem::remove(args.out, ec);
  }
  return code;
}

int RunConvert(const ConvertArgs& args) {
  OrderChoice order;
  if (args.rotation_order == "auto") {
    order.automatic = true;
  } else if (args.rotation_order != "keep") {
    order.order = ParseEulerOrder(args.rotation_order);
    if (!order.order) {
      return UsageError("convert", "--rotation-order '" + args.rotation_order +
                                       "' is not keep, auto or one of XYZ XZY YXZ YZX ZXY ZYX");
    }
  }
  const formats::FileFormat in_format = formats::FormatFromPath(args.in);
  const formats::FileFormat out_format = formats::FormatFromPath(args.out);
  if (out_format == formats::FileFormat::kUnknown || out_format == formats::FileFormat::kAssimpOther) {
    return UsageError("convert", "cannot write '" + args.out + "': use .bvh, .amc, .gltf, .glb, .fbx or .dae");
  }
  if (!args.input.fps_text.empty() && in_format == formats::FileFormat::kBvh) {
    return UsageError("convert", "--fps: a BVH file carries its own frame time; resampling is not supported yet");
  }
  const std::optional<formats::LoadOptions> load = args.input.ToLoadOptions();
  if (!load) return kExitUsage;
  if (in_format == formats::FileFormat::kBvh && out_format == formats::FileFormat::kBvh) {
    return ConvertBvhDocument(args, *load, order);
  }
  return ConvertMotion(args, *load, order);
}

void SetupConvert(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<ConvertArgs>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert between motion formats (chosen by the file extensions)");
  cmd->add_option("IN", args->in, "Input motion file")->required();
  cmd->add_option("OUT", args->out, "Output motion file")->required();
  cmd->add_option("--rotation-order", args->rotation_order,
                  "keep (default) | auto | XYZ XZY YXZ YZX ZXY ZYX (application order: XYZ = Rz*Ry*Rx, "
                  "written as Zrotation Yrotation Xrotation)")
      ->capture_default_str();
  cmd->add_option("--frames", args->frames, "Keep frames A:B only (0-based, inclusive; A: or :B open-ended)");
  args->input.Register(*cmd);
  cmd->callback([args, &exit_code] { exit_code = RunConvert(*args); });
}

MOCAP_REGISTER_COMMAND(20, SetupConvert);

}  // namespace
}  // namespace mocap::cli
