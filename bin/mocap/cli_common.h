// SPDX-License-Identifier: MIT
// Helpers shared by the `mocap` subcommands: the common input options, diagnostics printing
// and exit-code mapping, frame selections and a progress bar. Only the CLI prints; data goes
// to stdout or files, diagnostics to stderr.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "command.h"
#include "mocap/base/diagnostics.h"
#include "mocap/base/progress.h"
#include "mocap/formats/motion_io.h"
#include "mocap/frontend/coordinates.h"
#include "mocap/frontend/exit_codes.h"
#include "mocap/skeleton/coordinate_system.h"

namespace mocap::cli {

// Options every command that reads a motion accepts (see README "Common options").
struct InputOptions {
  bool strict = false;
  mocap::Limits limits;
  std::string skeleton_path;  // --skeleton: the ASF for an AMC
  std::string fps_text;       // --fps: timing for inputs without one (AMC)
  std::string animation;      // --animation: glTF animation index or name
  std::string units;          // --units m|cm|mm|in|ft|NUMBER|auto: the input's unit
  std::string up, forward;    // --up, --forward x|y|z|-x|-y|-z: the input's axes
  std::string handedness;     // --handedness right|left
  // The unit and axis options describe only inputs whose file declares none (diff: one
  // --units for a BVH beside a glTF); otherwise they override declarations.
  bool coordinates_if_undeclared = false;

  frontend::CoordinateTexts coordinates() const { return {units, up, forward, handedness}; }

  // Registers --strict, --max-joints, --max-depth, --max-frames, --max-bytes, --skeleton,
  // --fps, --animation, --units, --up, --forward and --handedness on `command`. `with_fps` =
  // false leaves --fps to the caller.
  void Register(CLI::App& command, bool with_fps = true);
  // Builds LoadOptions; prints a message and returns nullopt when --fps does not parse.
  std::optional<formats::LoadOptions> ToLoadOptions() const;
};

// --max-output-bytes of the commands that write large outputs (convert, skin).
struct OutputBudget {
  std::optional<uint64_t> max_bytes;  // unset: the destination's free space, at most 64 GiB

  void Register(CLI::App& command);
  // The budget for outputs at `out`: --max-output-bytes, else the free space of its file system
  // (statvfs), at most 64 GiB.
  uint64_t Limit(const std::string& out) const;
  // Refuses (message, kExitBadInput) when `estimate` bytes exceed the limit; else kExitOk. Also
  // makes the limit the current output transaction's, which refuses any write beyond it.
  // `what` says how the estimate was made ("120 frames x 13380 vertices x 12 bytes").
  int Check(const std::string& command, const std::string& out, uint64_t estimate, const std::string& what) const;
};

// An upper estimate of a motion file's size, for the output budget: every joint of every frame
// as up to 20 values of at most 26 characters (a Collada key is a 4x4 matrix and a time), plus
// the hierarchy.
uint64_t EstimateMotionBytes(const Motion& motion);

// Arguments of a command that reads one motion file and may answer in JSON (info, validate).
struct FileReportArgs {
  std::string file;
  bool json = false;
  InputOptions input;

  // Registers FILE (required), --json and the input options on `command`.
  void Register(CLI::App& command, const std::string& file_help, const std::string& json_help) {
    command.add_option("FILE", file, file_help)->required();
    command.add_flag("--json", json, json_help);
    input.Register(command);
  }
};

// Writes every diagnostic in compiler format ("file:line:col: warning[BVH106]: ...") to stderr.
void PrintDiagnostics(const mocap::Diagnostics& diagnostics);

using frontend::ExitCodeFor;

// Prints `message` as "mocap <command>: error: <message>" and returns kExitUsage.
int UsageError(const std::string& command, const std::string& message);

// kExitOk when OUT's extension is a motion format this build writes; else a usage error
// (exit 2) saying why: an unknown extension, or a format refused (formats::WhyNotWritten).
int CheckMotionOutput(const std::string& command, const std::string& out);

// Frame selections. Inclusive ranges "A:B" (0-based, either side may be empty: "10:" = 10 to
// the last frame), lists "i,j,k", "all". Out-of-range indices are an error.
struct FrameSelection {
  std::vector<int64_t> frames;  // sorted as given (lists keep their order)
};
// `text` is the user's string; frame_count the frames available. On error returns nullopt and
// sets `error`.
std::optional<FrameSelection> ParseFrameSelection(const std::string& text, int64_t frame_count, std::string& error);
// Parses an inclusive range "A:B" into [first, last) for frame_count frames.
bool ParseFrameRange(const std::string& text, int64_t frame_count, int64_t& first, int64_t& last, std::string& error);
// The oracle default: every frame when there are at most 12, else the 12 frames
// round(i * (n - 1) / 11), i = 0..11.
std::vector<int64_t> DefaultFkFrames(int64_t frame_count);

// Human-readable "units" string for a loaded motion: the declared units, else the skeleton's
// unit, else empty.
std::string UnitsOf(const formats::LoadedMotion& loaded);

// Shortest text that re-parses to the same double ("0.1", "1e-07"), locale-independent.
std::string FormatDouble(double value);

// JSON text for stdout. Invalid UTF-8 in strings (joint names from Latin-1 files) is replaced
// with U+FFFD instead of throwing. indent < 0: one line.
std::string JsonText(const nlohmann::ordered_json& value, int indent = -1);

// One diagnostic as JSON: {"code", "code_number", "severity", "file", "line", "column",
// "byte_offset"?, "json_pointer"?, "message", "count", "text"} (validate --json, convert --report).
const char* SeverityName(mocap::Severity severity);
nlohmann::ordered_json DiagnosticJson(const mocap::Diagnostic& d);

// Applies --units/--up/--forward/--handedness to a loaded motion: the input's unit and axes when
// its file declares none, or overriding a declaration (a warning says so); `--units auto` infers
// the unit from a humanoid's rest height (a warning gives the height). Warnings go to
// `diagnostics`; returns kExitOk, or prints the problem and returns kExitUsage (an option that
// does not parse) or kExitBadInput (auto cannot tell).
int ApplyInputCoordinates(const InputOptions& input, const std::string& path, Motion& motion,
                          mocap::Diagnostics& diagnostics);

// The coordinates a command writes or reports in: --out-units, --out-up, --out-forward and
// --out-handedness over `base` (the input's own coordinates, usually; see frontend::CoordinateTexts).
struct OutputCoordinateOptions : frontend::CoordinateTexts {
  // `what`: the help text's subject ("the output", "reported positions").
  void Register(CLI::App& command, const std::string& what, bool with_axes = true);
};

using frontend::AxesJson;
using frontend::CoordinateReport;
using frontend::DescribeAxes;
using frontend::DescribeUnit;
using frontend::IsEulerFormat;
using frontend::UnitJson;
inline bool ApplyOutputCoordinateOptions(const OutputCoordinateOptions& options, formats::FileFormat out_format,
                                         const std::string& out_path, Motion& motion, CoordinateReport& report,
                                         mocap::Diagnostics& diagnostics, std::string& error) {
  return frontend::ApplyOutputCoordinates(options, out_format, out_path, motion, report, diagnostics, error);
}

// Loads a motion with the common options (including the coordinate options); prints
// diagnostics. Returns nullopt and sets `exit_code` on failure. `frames`: which frames the
// command needs in the clip (formats::ClipFrames).
std::optional<formats::LoadedMotion> LoadForCommand(const std::string& path, const InputOptions& input, int& exit_code,
                                                    formats::ClipFrames frames = formats::ClipFrames::kAll);

// `mocap --quiet` (or -q, anywhere on the command line): no progress bars and no notes on
// stderr; warnings, errors and what a command prints as its result stay.
bool& QuietOutput();

// Progress bar on stderr, drawn only when stderr is a terminal, the work is long enough
// (total >= min_total) and --quiet is not given. Redraws at most ten times a second; Finish()
// (or the destructor) clears the line.
class ProgressBar {
 public:
  ProgressBar(std::string label, int64_t total, int64_t min_total = 2000);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  void Update(int64_t done);
  void Finish();

 private:
  std::string label_;
  int64_t total_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_draw_;
};

// The library stages' progress (mocap/base/progress.h) as one bar on stderr: drawn only when
// stderr is a terminal and --quiet is not given, once the command has run half a second (short
// commands never draw), at most ten times a second, as "reading [###...]  42%"; the destructor
// clears the line. RunMocap makes one current for every command.
class TerminalProgress : public ProgressSink {
 public:
  TerminalProgress();
  ~TerminalProgress() override;
  void Report(std::string_view stage, int64_t done, int64_t total) override;

 private:
  std::chrono::steady_clock::time_point start_, last_draw_;
  bool enabled_;
  bool drawn_ = false;
};

// Adds subcommand `name` to `app`. Its arguments live as long as the app (the returned pointer
// is for registering options); when the subcommand is chosen, `run` gets them and its result
// becomes the process's exit code.
template <class Args>
std::pair<CLI::App*, Args*> AddSubcommand(CLI::App& app, const char* name, const std::string& about, int& exit_code,
                                          int (*run)(const Args&)) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(name, about);
  cmd->callback([args, run, &exit_code] { exit_code = run(*args); });
  return {cmd, args.get()};
}


}  // namespace mocap::cli
