// SPDX-License-Identifier: MIT
// mocap convert IN OUT [--rotation-order ORDER|keep|auto] [--frames A:B | --time T0:T1]
//                      [--fps RATE] [--interp slerp|cubic|nearest] [--no-filter]
//                      [--time-scale S] [--report FILE.json] [--strict] ...
// Formats come from the extensions. BVH -> BVH with the kept rotation orders and no change of
// timing works on the document itself (formats::ConvertBvhFile), so every value is carried
// over exactly. Everything else goes through the canonical model.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <glob.h>

#include <map>

#include "batch.h"
#include "cli_common.h"
#include "command.h"
#include "mocap/base/atomic_output.h"
#include "mocap/base/file_io.h"
#include "mocap/formats/bvh.h"
#include "mocap/formats/fbx.h"
#include "mocap/skeleton/resample.h"

namespace mocap::cli {
namespace {

struct ConvertArgs {
  std::string in;
  std::string out;
  std::string rotation_order = "keep";
  std::string frames;
  std::string time_range;     // --time T0:T1 (seconds, inclusive)
  std::string fps;            // --fps: output rate (inputs without timing: their rate)
  std::string source_fps;     // --source-fps: rate of an input without timing (AMC)
  std::string interp = "slerp";
  bool no_filter = false;
  double time_scale = 1.0;
  std::string report;         // --report FILE.json
  OutputBudget budget;        // --max-output-bytes
  InputOptions input;
  OutputCoordinateOptions output;  // --out-units, --out-up, ... (formats that carry any unit)
  bool keep_units_node = false;    // glTF: a root node converts instead of the values
  bool no_skin = false;            // glTF: the joints as nodes only, no skin
  std::optional<uint32_t> fbx_version;  // --fbx-version 7400|7500
  bool fbx_ascii = false;               // --fbx-ascii
  // --batch PATTERN... --out-dir DIR [--to EXT] [-j N] [--log LOG]: many inputs, one task each.
  std::vector<std::string> batch;
  std::string out_dir;
  std::string to = "glb";
  int jobs = 0;
  std::string log;
};

// What the timing options ask for, parsed once.
struct TimingChoice {
  std::optional<FrameRate> rate;  // resample to this rate
  ResampleOptions resample;
  double time_scale = 1.0;
  bool crop = false;
  double t0 = 0, t1 = 0;
  bool changes_timing() const { return rate.has_value() || time_scale != 1.0 || crop; }
};

// What the report says of a clip's timing: kept instead of a copy of the clip, whose tracks
// (128 MB for a 56 MB BVH) the report does not need.
struct ClipTiming {
  FrameRate rate;
  double frame_time_s = 0.0;
  int64_t frame_count = 0;
  explicit ClipTiming(const Clip& clip) : rate(clip.rate), frame_time_s(clip.frame_time_s), frame_count(clip.frame_count) {}
};

// The loss report written by --report: what was approximated or dropped, machine-readable.
void WriteReport(const ConvertArgs& args, const TimingChoice& timing, const mocap::Diagnostics& diagnostics,
                 const std::optional<ClipTiming>& before, const std::optional<ClipTiming>& after, int exit_code,
                 const std::optional<CoordinateReport>& coordinates = std::nullopt) {
  if (args.report.empty()) return;
  nlohmann::ordered_json out;
  out["input"] = args.in;
  out["output"] = args.out;
  out["exit_code"] = exit_code;
  out["strict"] = args.input.strict;
  nlohmann::ordered_json losses = nlohmann::ordered_json::array();
  nlohmann::ordered_json items = nlohmann::ordered_json::array();
  for (const mocap::Diagnostic& d : diagnostics.items()) {
    nlohmann::ordered_json item = DiagnosticJson(d);
    if (d.code == mocap::DiagCode::kLossy) losses.push_back(item);
    items.push_back(std::move(item));
  }
  out["lossy"] = !losses.empty();
  out["losses"] = std::move(losses);
  if (before && after) {
    nlohmann::ordered_json t;
    t["source_rate"] = before->rate.ToString();
    t["source_frame_time"] = before->frame_time_s;
    t["source_frames"] = before->frame_count;
    t["output_rate"] = after->rate.ToString();
    t["output_frame_time"] = after->frame_time_s;
    t["output_frames"] = after->frame_count;
    t["resampled"] = timing.rate.has_value();
    t["interpolation"] = args.interp;
    t["low_pass_filter"] = !args.no_filter;
    t["time_scale"] = timing.time_scale;
    if (timing.crop) t["time_range"] = {timing.t0, timing.t1};
    out["timing"] = std::move(t);
  }
  if (coordinates) {
    nlohmann::ordered_json c;
    c["input"] = {{"unit", UnitJson(coordinates->input)}, {"axes", AxesJson(coordinates->input)}};
    c["output"] = {{"unit", UnitJson(coordinates->output)}, {"axes", AxesJson(coordinates->output)}};
    c["scale"] = coordinates->change.scale;
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (int r = 0; r < 3; ++r) {
      rows.push_back({coordinates->change.axes(r, 0), coordinates->change.axes(r, 1), coordinates->change.axes(r, 2)});
    }
    c["axis_change"] = std::move(rows);  // output = scale * axis_change * input
    out["coordinates"] = std::move(c);
  }
  out["diagnostics"] = std::move(items);
  mocap::Diagnostics io;
  const std::string text = JsonText(out, 2) + "\n";
  if (exit_code == kExitOk) {
    // Joins the command's outputs: the report appears with the converted file.
    if (!mocap::WriteFileBytes(args.report, text, io)) PrintDiagnostics(io);
    return;
  }
  // A failed command commits nothing of its own; the report of the failure is written by itself.
  mocap::OutputTransaction alone;
  mocap::CurrentOutputScope scope(alone);
  if (!mocap::WriteFileBytes(args.report, text, io) || !alone.Commit(io)) PrintDiagnostics(io);
}

// True when every source key lands on an output frame (upsampling by a whole factor).
bool KeepsEveryKey(const Clip& source, const FrameRate& rate) {
  if (!source.rate.is_rational() || !rate.is_rational()) return false;
  // Output frames per source frame = (rate.num * source.den) / (rate.den * source.num) must be whole.
  __extension__ typedef __int128 Int128;
  const Int128 num = static_cast<Int128>(rate.num) * source.rate.den;
  const Int128 den = static_cast<Int128>(rate.den) * source.rate.num;
  return num % den == 0;
}

// Applies --time/--time-scale/--fps to a loaded clip; reports what it changed.
void ApplyTiming(const ConvertArgs& args, const TimingChoice& timing, Clip& clip, mocap::Diagnostics& diagnostics) {
  const mocap::SourceLocation where = mocap::SourceLocation::File(args.in);
  if (timing.crop) {
    CropTime(clip, timing.t0, timing.t1);
    clip.start_time_s = 0.0;
  }
  if (timing.time_scale != 1.0) {
    ScaleTime(clip, timing.time_scale);
    diagnostics.Note(mocap::DiagCode::kLossy, where,
                     "time scaled by " + FormatDouble(timing.time_scale) + ": frame time " + FormatDouble(clip.frame_time_s) + " s");
  }
  if (!timing.rate) return;
  const Clip source = std::move(clip);
  clip = ResampleClip(source, *timing.rate, timing.resample);
  const std::string what = "resampled from " + source.rate.ToString() + " to " + timing.rate->ToString() + " fps (" +
                           args.interp + (args.no_filter ? ", no filter" : "") + "): " + std::to_string(source.frame_count) +
                           " -> " + std::to_string(clip.frame_count) + " frames";
  if (KeepsEveryKey(source, *timing.rate)) {
    diagnostics.Note(mocap::DiagCode::kLossy, where, what + "; every source key kept exactly");
  } else {
    diagnostics.Warning(mocap::DiagCode::kLossy, where, what + "; source keys between output frames are approximated");
  }
}

struct OrderChoice {
  std::optional<EulerOrder> order;  // empty: keep (or auto)
  bool automatic = false;
};

// --keep-units-node needs a glTF output; the rest is the common output-coordinate rule.
bool ApplyOutputCoordinates(const ConvertArgs& args, formats::FileFormat out_format, Motion& motion,
                            CoordinateReport& report, mocap::Diagnostics& diagnostics, std::string& error) {
  if (args.keep_units_node && out_format != formats::FileFormat::kGltf && out_format != formats::FileFormat::kGlb) {
    error = "--keep-units-node applies to glTF output only";
    return false;
  }
  return ApplyOutputCoordinateOptions(args.output, out_format, args.out, motion, report, diagnostics, error);
}

// Under --strict a lossy conversion fails (see Diagnostics::PromoteWarningsIfLossy).
void ApplyStrictLoss(mocap::Diagnostics& diagnostics, bool strict) {
  if (strict) diagnostics.PromoteWarningsIfLossy();
}

int ConvertBvhDocument(const ConvertArgs& args, const formats::LoadOptions& load, const OrderChoice& order) {
  formats::BvhConvertOptions options;
  options.load = load;
  options.rotation_order = order.order;
  options.rotation_order_auto = order.automatic;
  std::string frames_error;
  if (!args.frames.empty()) {
    options.frames = [&](int64_t frame_count, int64_t& first, int64_t& last) {
      return ParseFrameRange(args.frames, frame_count, first, last, frames_error);
    };
  }
  const mocap::ParseResult<std::string> written = formats::ConvertBvhFile(args.in, args.out, options);
  PrintDiagnostics(written.diagnostics);
  if (!frames_error.empty()) return UsageError("convert", "--frames: " + frames_error);
  if (!written.value && !written.diagnostics.HasErrors()) return kExitBadInput;
  return ExitCodeFor(written.diagnostics);
}

int ConvertMotion(const ConvertArgs& args, const formats::LoadOptions& load, const OrderChoice& order,
                  const TimingChoice& timing) {
  const formats::FileFormat out_format = formats::FormatFromPath(args.out);
  formats::LoadOptions load_options = load;
  // glTF output records the source's SHA-256 (asset.extras), hashed from the bytes read once.
  load_options.hash_source = out_format == formats::FileFormat::kGltf || out_format == formats::FileFormat::kGlb;
  mocap::ParseResult<formats::LoadedMotion> loaded = formats::LoadMotion(args.in, load_options);
  mocap::Diagnostics diagnostics = loaded.diagnostics;
  if (!loaded.ok()) {
    PrintDiagnostics(diagnostics);
    const int code = diagnostics.HasErrors() ? ExitCodeFor(diagnostics) : kExitBadInput;
    WriteReport(args, timing, diagnostics, std::nullopt, std::nullopt, code);
    return code;
  }
  Motion& motion = loaded.value->motion;
  if (const int code = ApplyInputCoordinates(args.input, args.in, motion, diagnostics); code != kExitOk) {
    PrintDiagnostics(diagnostics);
    return code;
  }
  CoordinateReport coordinates;
  if (std::string error; !ApplyOutputCoordinates(args, out_format, motion, coordinates, diagnostics, error)) {
    PrintDiagnostics(diagnostics);
    return UsageError("convert", error);
  }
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
  const ClipTiming before(motion.clip);
  ApplyTiming(args, timing, motion.clip, diagnostics);
  if ((order.order || order.automatic) && !IsEulerFormat(out_format) && out_format != formats::FileFormat::kFbx) {
    diagnostics.Note(mocap::DiagCode::kInvalidArgument, mocap::SourceLocation::File(args.out),
                     std::string("--rotation-order has no effect: ") + formats::FormatName(out_format) +
                         " stores quaternions");
  }
  const uint64_t estimate = out_format == formats::FileFormat::kFbx ? formats::EstimateFbxBytes(motion, args.fbx_ascii)
                                                                    : EstimateMotionBytes(motion);
  if (int rc = args.budget.Check("convert", args.out, estimate,
                                 "upper estimate for " + std::to_string(motion.clip.frame_count) + " frames x " +
                                     std::to_string(motion.skeleton.joint_count()) + " joints");
      rc != kExitOk) {
    WriteReport(args, timing, diagnostics, before, ClipTiming(motion.clip), rc);
    return rc;
  }
  formats::SaveOptions save;
  save.strict = load.strict;
  save.rotation_order = order.order;
  save.rotation_order_auto = order.automatic;
  save.source = &loaded.value->source;
  save.source_path = args.in;
  save.keep_units_node = args.keep_units_node;
  save.gltf_skin = !args.no_skin;
  save.fbx_version = args.fbx_version;
  save.fbx_ascii = args.fbx_ascii;
  save.options_text = "mocap convert --rotation-order " + args.rotation_order +
                      (args.frames.empty() ? "" : " --frames " + args.frames) +
                      (args.time_range.empty() ? "" : " --time " + args.time_range) +
                      (args.fps.empty() ? "" : " --fps " + args.fps + " --interp " + args.interp) +
                      (args.no_filter ? " --no-filter" : "") +
                      (args.time_scale != 1.0 ? " --time-scale " + FormatDouble(args.time_scale) : "");
  // Only the clip's timing is read afterwards: the writer may convert the motion in place.
  diagnostics.Append(formats::SaveMotionInPlace(args.out, motion, save));
  ApplyStrictLoss(diagnostics, load.strict);
  PrintDiagnostics(diagnostics);
  // A failed conversion (a refused lossy one included) leaves no new output for a pipeline to
  // pick up: the command's outputs are committed only on success (main.cpp).
  const int code = ExitCodeFor(diagnostics);
  WriteReport(args, timing, diagnostics, before, ClipTiming(motion.clip), code, coordinates);
  return code;
}

// Splits "A:B" into two doubles; false on bad syntax.
bool ParseTimeRange(const std::string& text, double& t0, double& t1) {
  const size_t colon = text.find(':');
  if (colon == std::string::npos) return false;
  try {
    size_t used = 0;
    const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
    t0 = a.empty() ? 0.0 : std::stod(a, &used);
    if (!a.empty() && used != a.size()) return false;
    t1 = b.empty() ? 1e300 : std::stod(b, &used);
    if (!b.empty() && used != b.size()) return false;
  } catch (const std::exception&) {
    return false;
  }
  return std::isfinite(t0) && t0 >= 0 && t1 >= t0;
}

// The options given to `convert --batch` that every task gets: the command line after
// "convert" without the batch's own options and the batch patterns.
std::vector<std::string> PassedOnOptions() {
  const std::vector<std::string>& line = CommandLine();
  auto it = std::find(line.begin(), line.end(), "convert");
  std::vector<std::string> out;
  if (it == line.end()) return out;
  const auto IsBatchOption = [](const std::string& a, const char* name) {
    return a == name || a.rfind(std::string(name) + "=", 0) == 0;
  };
  for (++it; it != line.end(); ++it) {
    const std::string& a = *it;
    if (a == "--batch") {
      while (std::next(it) != line.end() && !std::next(it)->starts_with("-")) ++it;  // the patterns
      continue;
    }
    bool own = a == "-q" || a == "--quiet" || a.rfind("--batch=", 0) == 0;
    for (const char* name : {"--out-dir", "--to", "-j", "--jobs", "--log"}) {
      if (IsBatchOption(a, name)) {
        own = true;
        if (a == name && std::next(it) != line.end()) ++it;  // its value
      }
    }
    if (!own) out.push_back(a);
  }
  return out;
}

// convert --batch: each file the patterns match (the tool expands them itself, so a pattern may
// match more files than a shell could pass) becomes OUT_DIR/<stem>.<to>.
int RunConvertBatch(const ConvertArgs& args) {
  if (!args.in.empty() || !args.out.empty()) {
    return UsageError("convert", "--batch takes its inputs from the patterns: give no IN or OUT");
  }
  if (args.out_dir.empty()) return UsageError("convert", "--batch needs --out-dir DIR");
  const std::string ext = "." + (args.to.starts_with(".") ? args.to.substr(1) : args.to);
  if (int rc = CheckMotionOutput("convert", "out" + ext); rc != kExitOk) return rc;
  std::vector<std::string> inputs;
  for (const std::string& pattern : args.batch) {
    glob_t found = {};
    const int rc = ::glob(pattern.c_str(), GLOB_NOSORT, nullptr, &found);
    if (rc != 0) {
      ::globfree(&found);
      return UsageError("convert", "--batch '" + pattern + "' matches no file");
    }
    for (size_t i = 0; i < found.gl_pathc; ++i) inputs.emplace_back(found.gl_pathv[i]);
    ::globfree(&found);
  }
  std::sort(inputs.begin(), inputs.end());
  inputs.erase(std::unique(inputs.begin(), inputs.end()), inputs.end());
  const std::vector<std::string> options = PassedOnOptions();
  std::vector<BatchTask> tasks;
  std::map<std::string, std::string> source_of_output;
  for (const std::string& in : inputs) {
    const std::string out = (std::filesystem::path(args.out_dir) / (std::filesystem::path(in).stem().string() + ext)).string();
    if (auto [it, fresh] = source_of_output.emplace(out, in); !fresh) {
      return UsageError("convert", "--batch: " + it->second + " and " + in + " would both write " + out);
    }
    BatchTask task;
    task.args = {"convert", in, out};
    task.args.insert(task.args.end(), options.begin(), options.end());
    task.inputs = {in};
    task.outputs = {out};
    tasks.push_back(std::move(task));
  }
  std::error_code ec;
  std::filesystem::create_directories(args.out_dir, ec);
  BatchOptions batch;
  batch.jobs = args.jobs;
  batch.log_path = args.log;
  batch.label = "convert --batch";
  return RunBatch(tasks, batch);
}

int RunConvert(const ConvertArgs& args) {
  if (!args.batch.empty()) return RunConvertBatch(args);
  if (args.in.empty() || args.out.empty()) return UsageError("convert", "IN and OUT are required (or --batch PATTERN...)");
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
  if (int rc = CheckMotionOutput("convert", args.out); rc != kExitOk) return rc;
  if ((args.fbx_version || args.fbx_ascii) && out_format != formats::FileFormat::kFbx) {
    return UsageError("convert", "--fbx-version and --fbx-ascii apply to .fbx output only");
  }
  if (args.fbx_version && *args.fbx_version != 7400 && *args.fbx_version != 7500) {
    return UsageError("convert", "--fbx-version " + std::to_string(*args.fbx_version) + " is not 7400 or 7500");
  }
  TimingChoice timing;
  if (args.interp == "slerp") {
    timing.resample.rotation = RotationInterp::kSlerp;
    timing.resample.translation = TranslationInterp::kLinear;
  } else if (args.interp == "cubic") {
    timing.resample.rotation = RotationInterp::kCubic;
    timing.resample.translation = TranslationInterp::kCubic;
  } else if (args.interp == "nearest") {
    timing.resample.rotation = RotationInterp::kNearest;
    timing.resample.translation = TranslationInterp::kNearest;
  } else {
    return UsageError("convert", "--interp '" + args.interp + "' is not slerp, cubic or nearest");
  }
  timing.resample.filter = !args.no_filter;
  if (!(args.time_scale > 0) || !std::isfinite(args.time_scale)) {
    return UsageError("convert", "--time-scale must be a positive number");
  }
  timing.time_scale = args.time_scale;
  if (!args.time_range.empty()) {
    if (!args.frames.empty()) return UsageError("convert", "--time and --frames cannot be combined");
    if (!ParseTimeRange(args.time_range, timing.t0, timing.t1)) {
      return UsageError("convert", "--time '" + args.time_range + "' is not T0:T1 in seconds (T0 <= T1, either may be empty)");
    }
    timing.crop = true;
  }
  // --fps is the output rate. An input without timing (AMC) takes it as its own rate unless
  // --source-fps gives that, in which case --fps resamples.
  ConvertArgs effective = args;
  const bool untimed_input = in_format == formats::FileFormat::kAmc;
  std::string output_fps = args.fps;
  if (untimed_input) {
    effective.input.fps_text = !args.source_fps.empty() ? args.source_fps : args.fps;
    if (args.source_fps.empty()) output_fps.clear();
  } else if (!args.source_fps.empty()) {
    return UsageError("convert", "--source-fps applies to inputs without timing (AMC) only");
  }
  if (!output_fps.empty()) {
    timing.rate = ParseFrameRate(output_fps);
    if (!timing.rate) return UsageError("convert", "--fps '" + output_fps + "' is not a frame rate (examples: 30, 29.97, 30000/1001)");
  }
  const std::optional<formats::LoadOptions> load = effective.input.ToLoadOptions();
  if (!load) return kExitUsage;
  const bool coordinate_options = args.output.given() || !args.input.units.empty() || !args.input.up.empty() ||
                                  !args.input.forward.empty() || !args.input.handedness.empty();
  if (in_format == formats::FileFormat::kBvh && out_format == formats::FileFormat::kBvh && !timing.changes_timing() &&
      args.report.empty() && !coordinate_options) {
    // The document is written from memory: the budget, checked before any byte is written,
    // applies to its exact size.
    (void)args.budget.Check("convert", args.out, 0, "");
    return ConvertBvhDocument(args, *load, order);
  }
  return ConvertMotion(effective, *load, order, timing);
}

void SetupConvert(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<ConvertArgs>(app, "convert",
      "Convert between motion formats (chosen by the file extensions)", exit_code, RunConvert);
  cmd->add_option("IN", args->in, "Input motion file");
  cmd->add_option("OUT", args->out, "Output motion file");
  cmd->add_option("--batch", args->batch,
                  "Convert every file these patterns match (quoted: the tool expands them), each in a process "
                  "of its own, into --out-dir")->expected(1, -1);
  cmd->add_option("--out-dir", args->out_dir, "--batch: the folder of the outputs (<input stem>.<--to>)");
  cmd->add_option("--to", args->to, "--batch: the output extension (default glb)");
  cmd->add_option("-j,--jobs", args->jobs, "--batch: conversions at once (default 0: one per core)");
  cmd->add_option("--log", args->log, "--batch: JSON-lines log; conversions already done as logged are skipped");
  cmd->add_option("--rotation-order", args->rotation_order,
                  "keep (default) | auto | XYZ XZY YXZ YZX ZXY ZYX (application order: XYZ = Rz*Ry*Rx, "
                  "written as Zrotation Yrotation Xrotation)")
      ->capture_default_str();
  cmd->add_option("--frames", args->frames, "Keep frames A:B only (0-based, inclusive; A: or :B open-ended)");
  cmd->add_option("--time", args->time_range, "Keep the frames whose time lies in T0:T1 seconds (inclusive)");
  cmd->add_option("--fps", args->fps,
                  "Output frame rate, e.g. 30, 29.97, 30000/1001 (resamples; for an AMC input without "
                  "--source-fps: the AMC's own rate, default 120)");
  cmd->add_option("--source-fps", args->source_fps, "Frame rate of an input without timing (AMC), when --fps resamples");
  cmd->add_option("--interp", args->interp, "Resampling interpolation: slerp (default), cubic or nearest")->capture_default_str();
  cmd->add_flag("--no-filter", args->no_filter, "Do not low-pass filter before downsampling");
  cmd->add_option("--time-scale", args->time_scale, "Multiply all times by S (S > 1 plays slower)");
  cmd->add_option("--report", args->report, "Write a JSON loss report: what was approximated or dropped");
  args->budget.Register(*cmd);
  args->input.Register(*cmd, /*with_fps=*/false);
  args->output.Register(*cmd, "the output (BVH, ASF/AMC, FBX; glTF and Collada are always metres, +y up)");
  cmd->add_option("--fbx-version", args->fbx_version,
                  "FBX output: 7400 (default; 7500 when the file passes 4 GiB) or 7500 (64-bit offsets)");
  cmd->add_flag("--fbx-ascii", args->fbx_ascii, "FBX output: the ASCII form (for diffing; Blender reads binary only)");
  cmd->add_flag("--keep-units-node", args->keep_units_node,
                "glTF: keep the values in the input's unit and axes under a root node 'mocap_units' that "
                "converts them (default: every value converted)");
  cmd->add_flag("--no-skin", args->no_skin,
                "glTF: write the joints as nodes only (default: also as a skin, which importers such as "
                "Blender's turn into an armature)");
}

MOCAP_REGISTER_COMMAND(20, SetupConvert);

}  // namespace
}  // namespace mocap::cli
