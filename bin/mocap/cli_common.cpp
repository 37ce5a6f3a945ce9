// SPDX-License-Identifier: MIT
#include "cli_common.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "mocap/base/atomic_output.h"
#include "mocap/base/number_text.h"
#include "mocap/skeleton/frame_rate.h"

namespace mocap::cli {

void InputOptions::Register(CLI::App& command, bool with_fps) {
  command.add_flag("--strict", strict, "Turn warnings into errors (e.g. a Frames: count that disagrees)");
  command.add_option("--max-joints", limits.max_joints, "Refuse files with more joints")->capture_default_str();
  command.add_option("--max-depth", limits.max_depth, "Refuse deeper hierarchies")->capture_default_str();
  command.add_option("--max-frames", limits.max_frames, "Refuse files with more frames")->capture_default_str();
  command.add_option("--max-bytes", limits.max_bytes, "Refuse larger files")->capture_default_str();
  command.add_option("--skeleton", skeleton_path, "ASF skeleton for an AMC motion");
  if (with_fps) {
    command.add_option("--fps", fps_text, "Frame rate of inputs without timing (AMC), e.g. 120 or 30000/1001");
  }
  command.add_option("--animation", animation, "glTF animation to read: index or name (default: the first)");
  command.add_option("--units", units,
                     "Unit of the input: m, cm, mm, in, ft, a number (metres per unit, e.g. 0.0254) or auto (from "
                     "a humanoid's height); overrides what the file declares");
  command.add_option("--up", up, "Up axis of the input: x, y, z, -x, -y or -z (default: declared, else y)");
  command.add_option("--forward", forward,
                     "Forward axis of the input (the way the character faces; default: declared, else z for y "
                     "up and -y for z up)");
  command.add_option("--handedness", handedness, "Handedness of the input's axes: right (default) or left");
}

std::optional<formats::LoadOptions> InputOptions::ToLoadOptions() const {
  formats::LoadOptions options;
  options.strict = strict;
  options.limits = limits;
  options.skeleton_path = skeleton_path;
  options.animation = animation;
  if (!fps_text.empty()) {
    options.fps = ParseFrameRate(fps_text);
    if (!options.fps) {
      std::fprintf(stderr, "mocap: error: --fps '%s' is not a frame rate (examples: 30, 29.97, 30000/1001)\n",
                   fps_text.c_str());
      return std::nullopt;
    }
    // AMC takes it as its timing, keyed formats (glTF, Assimp) as their sampling rate.
    options.sample_rate = options.fps;
  }
  return options;
}

bool& QuietOutput() {
  static bool quiet = false;
  return quiet;
}

void PrintDiagnostics(const mocap::Diagnostics& diagnostics) {
  for (const mocap::Diagnostic& d : diagnostics.items()) {
    if (d.severity == mocap::Severity::kNote && QuietOutput()) continue;
    std::fputs((d.Format() + "\n").c_str(), stderr);
  }
  const uint32_t shown_errors = [&] {
    uint32_t n = 0;
    for (const mocap::Diagnostic& d : diagnostics.items()) n += d.severity == mocap::Severity::kError ? 1 : 0;
    return n;
  }();
  if (diagnostics.error_count() > shown_errors) {
    std::fprintf(stderr, "mocap: %u more errors not shown\n", diagnostics.error_count() - shown_errors);
  }
}

int UsageError(const std::string& command, const std::string& message) {
  std::fprintf(stderr, "mocap %s: error: %s\n", command.c_str(), message.c_str());
  return kExitUsage;
}

void OutputBudget::Register(CLI::App& command) {
  command.add_option("--max-output-bytes", max_bytes,
                     "Refuse (exit 3) to write outputs larger than N bytes (default: the free space of the "
                     "destination's file system, at most 64 GiB)");
}

uint64_t OutputBudget::Limit(const std::string& out) const {
  if (max_bytes) return *max_bytes;
  constexpr uint64_t kCeiling = 64ull << 30;
  return std::min(kCeiling, mocap::FreeBytesFor(out).value_or(kCeiling));
}

int OutputBudget::Check(const std::string& command, const std::string& out, uint64_t estimate,
                        const std::string& what) const {
  const uint64_t limit = Limit(out);
  if (mocap::OutputTransaction* outputs = mocap::OutputTransaction::Current()) outputs->set_max_bytes(limit);
  if (estimate <= limit) return kExitOk;
  std::fprintf(stderr, "mocap %s: error: %s: the output would take %llu bytes (%s), over the output budget of %llu bytes (%s)\n",
               command.c_str(), out.c_str(), static_cast<unsigned long long>(estimate), what.c_str(),
               static_cast<unsigned long long>(limit),
               max_bytes ? "--max-output-bytes" : "the destination's free space, at most 64 GiB; see --max-output-bytes");
  return kExitBadInput;
}

uint64_t EstimateMotionBytes(const Motion& motion) {
  const auto joints = static_cast<uint64_t>(motion.skeleton.joint_count());
  const auto frames = static_cast<uint64_t>(std::max<int64_t>(motion.clip.frame_count, 1));
  uint64_t names = 0;
  for (const std::string& name : motion.skeleton.names) names += name.size();
  return 65536 + joints * 512 + names * 4 + frames * (32 + names + joints * 20 * 26);
}

int CheckMotionOutput(const std::string& command, const std::string& out) {
  const formats::FileFormat format = formats::FormatFromPath(out);
  if (format == formats::FileFormat::kUnknown || format == formats::FileFormat::kAssimpOther) {
    return UsageError(command, "cannot write '" + out + "': use .bvh, .amc, .asf, .gltf, .glb, .fbx or .dae");
  }
  if (const char* why = formats::WhyNotWritten(format)) return UsageError(command, "cannot write '" + out + "': " + why);
  return kExitOk;
}

namespace {

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return {};
  const size_t e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

bool ParseIndex(const std::string& text, int64_t& value) {
  const std::string t = Trim(text);
  if (t.empty()) return false;
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  return ec == std::errc() && p == t.data() + t.size() && value >= 0;
}

}  // namespace

bool ParseFrameRange(const std::string& text, int64_t frame_count, int64_t& first, int64_t& last, std::string& error) {
  const size_t colon = text.find(':');
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos) {
    error = "'" + text + "' is not a frame range A:B";
    return false;
  }
  const std::string a = Trim(text.substr(0, colon)), b = Trim(text.substr(colon + 1));
  int64_t lo = 0, hi = frame_count - 1;
  if (!a.empty() && !ParseIndex(a, lo)) {
    error = "'" + a + "' is not a frame index (0-based, non-negative)";
    return false;
  }
  if (!b.empty() && !ParseIndex(b, hi)) {
    error = "'" + b + "' is not a frame index (0-based, non-negative)";
    return false;
  }
  if (frame_count <= 0) {
    error = "the motion has no frames";
    return false;
  }
  if (lo > hi) {
    error = "frame range " + text + " is empty (A:B is inclusive and needs A <= B)";
    return false;
  }
  if (hi >= frame_count) {
    error = "frame " + std::to_string(hi) + " is out of range: the motion has " + std::to_string(frame_count) +
            " frames (0 to " + std::to_string(frame_count - 1) + ")";
    return false;
  }
  first = lo;
  last = hi + 1;
  return true;
}

std::optional<FrameSelection> ParseFrameSelection(const std::string& text, int64_t frame_count, std::string& error) {
  FrameSelection selection;
  const std::string t = Trim(text);
  if (t == "all") {
    for (int64_t f = 0; f < frame_count; ++f) selection.frames.push_back(f);
    return selection;
  }
  if (t.find(':') != std::string::npos) {
    int64_t first = 0, last = 0;
    if (!ParseFrameRange(t, frame_count, first, last, error)) return std::nullopt;
    for (int64_t f = first; f < last; ++f) selection.frames.push_back(f);
    return selection;
  }
  size_t start = 0;
  while (start <= t.size()) {
    const size_t comma = t.find(',', start);
    const std::string item = t.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    int64_t index = 0;
    if (!ParseIndex(item, index)) {
      error = "'" + Trim(item) + "' is not a frame index (0-based, non-negative); use all, i,j,k or A:B";
      return std::nullopt;
    }
    if (index >= frame_count) {
      error = "frame " + std::to_string(index) + " is out of range: the motion has " + std::to_string(frame_count) +
              " frames";
      return std::nullopt;
    }
    selection.frames.push_back(index);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return selection;
}

std::vector<int64_t> DefaultFkFrames(int64_t frame_count) {
  std::vector<int64_t> frames;
  if (frame_count <= 12) {
    for (int64_t f = 0; f < frame_count; ++f) frames.push_back(f);
    return frames;
  }
  for (int64_t i = 0; i < 12; ++i) {
    frames.push_back(static_cast<int64_t>(std::llround(static_cast<double>(i) * static_cast<double>(frame_count - 1) / 11.0)));
  }
  return frames;
}

std::string UnitsOf(const formats::LoadedMotion& loaded) {
  if (!loaded.source.units.empty()) return loaded.source.units;
  if (loaded.motion.skeleton.coords.unit_known()) return UnitName(loaded.motion.skeleton.coords.meters_per_unit);
  return {};
}

std::string FormatDouble(double value) { return ShortestText(value); }

std::string JsonText(const nlohmann::ordered_json& value, int indent) {
  return value.dump(indent, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

std::optional<formats::LoadedMotion> LoadForCommand(const std::string& path, const InputOptions& input, int& exit_code,
                                                    formats::ClipFrames frames) {
  std::optional<formats::LoadOptions> options = input.ToLoadOptions();
  if (!options) {
    exit_code = kExitUsage;
    return std::nullopt;
  }
  options->clip_frames = frames;
  if (options->fps && formats::FormatFromPath(path) == formats::FileFormat::kBvh) {
    std::fprintf(stderr, "mocap: warning: --fps is ignored for BVH input, which has its own frame time\n");
  }
  frontend::LoadOutcome result =
      frontend::LoadMotionWithCoordinates(path, *options, input.coordinates(), input.coordinates_if_undeclared);
  PrintDiagnostics(result.diagnostics);
  if (result.exit_code == kExitUsage) std::fprintf(stderr, "mocap: error: %s\n", result.usage_error.c_str());
  exit_code = result.exit_code;
  return std::move(result.loaded);
}

namespace {

// One bar on stderr's current line, over what was there: "label [#####.....]  42%".
void DrawBar(std::string_view label, int64_t done, int64_t total) {
  constexpr int kWidth = 30;
  const double fraction = total > 0 ? std::min(1.0, static_cast<double>(done) / static_cast<double>(total)) : 1.0;
  const int filled = static_cast<int>(fraction * kWidth);
  char bar[kWidth + 1];
  for (int i = 0; i < kWidth; ++i) bar[i] = i < filled ? '#' : '.';
  bar[kWidth] = '\0';
  std::fprintf(stderr, "\r\033[K%.*s [%s] %3d%%", static_cast<int>(label.size()), label.data(), bar,
               static_cast<int>(fraction * 100.0));
  std::fflush(stderr);
}

}  // namespace

ProgressBar::ProgressBar(std::string label, int64_t total, int64_t min_total)
    : label_(std::move(label)),
      total_(total),
      enabled_(total >= min_total && !QuietOutput() && ::isatty(STDERR_FILENO) == 1) {}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Update(int64_t done) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (drawn_ && now - last_draw_ < std::chrono::milliseconds(100) && done < total_) return;
  last_draw_ = now;
  drawn_ = true;
  DrawBar(label_, done, total_);
}

void ProgressBar::Finish() {
  if (!enabled_ || !drawn_) return;
  std::fprintf(stderr, "\r\033[K");
  std::fflush(stderr);
  drawn_ = false;
  enabled_ = false;
}

TerminalProgress::TerminalProgress()
    : start_(std::chrono::steady_clock::now()), enabled_(!QuietOutput() && ::isatty(STDERR_FILENO) == 1) {}

TerminalProgress::~TerminalProgress() {
  if (drawn_) {
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
  }
}

void TerminalProgress::Report(std::string_view stage, int64_t done, int64_t total) {
  if (!enabled_ || QuietOutput()) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - start_ < std::chrono::milliseconds(500)) return;
  if (drawn_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  drawn_ = true;
  DrawBar(stage, done, total);
}

const char* SeverityName(mocap::Severity severity) {
  switch (severity) {
    case mocap::Severity::kError: return "error";
    case mocap::Severity::kWarning: return "warning";
    case mocap::Severity::kNote: break;
  }
  return "note";
}

nlohmann::ordered_json DiagnosticJson(const mocap::Diagnostic& d) {
  nlohmann::ordered_json j;
  j["code"] = mocap::CodeTag(d.code);
  j["code_number"] = static_cast<unsigned>(d.code);
  j["severity"] = SeverityName(d.severity);
  j["file"] = d.where.file;
  j["line"] = d.where.line;
  j["column"] = d.where.column;
  if (d.where.has_byte_offset) j["byte_offset"] = d.where.byte_offset;
  if (!d.where.json_pointer.empty()) j["json_pointer"] = d.where.json_pointer;
  j["message"] = d.message;
  j["count"] = d.count;
  j["text"] = d.Format();
  return j;
}

}  // namespace mocap::cli
