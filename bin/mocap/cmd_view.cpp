// SPDX-License-Identifier: MIT
// mocap view IN [OTHER] -o OUT.html [--frames SEL] [--mesh MESH] [--max-data-bytes N]: one
// self-contained HTML page (three.js inside it) that plays the motion, or MESH skinned by it,
// with play/pause, a frame scrubber, the frame number and time and joint names on hover; with
// OTHER, both side by side (the original and a conversion of it, say), frame for frame by time.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cli_common.h"
#include "cli_mesh_frames.h"
#include "command.h"
#include "mocap/base/file_io.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/view/viewer_page.h"

namespace mocap::cli {
namespace {

struct ViewArgs {
  std::string file, other, out, frames, mesh;
  uint64_t max_data_bytes = uint64_t{48} << 20;
  InputOptions input;
};

int CheckHtmlOutput(const std::string& out) {
  const std::string ext = formats::LowerExtension(out);
  if (ext != ".html" && ext != ".htm") return UsageError("view", "cannot write '" + out + "': the page is HTML (use OUT.html)");
  return kExitOk;
}

// The page's coordinates for a motion or rig in `coords`: glTF's axes, in metres when the unit
// is known (else as written).
CoordinateSystem ViewCoordinates(CoordinateSystem coords) {
  coords.axes = kGltfAxes;
  if (coords.unit_known()) coords.meters_per_unit = 1.0;
  return coords;
}

void Append(std::vector<float>& out, const Vec3& p) {
  out.push_back(static_cast<float>(p.x()));
  out.push_back(static_cast<float>(p.y()));
  out.push_back(static_cast<float>(p.z()));
}

// Refuses (kExitBadInput) when `frames` shown frames of `per_frame_floats` floats (and
// `fixed_floats` more) exceed --max-data-bytes; says how many frames would fit.
int CheckDataSize(const ViewArgs& args, size_t frames, uint64_t per_frame_floats, uint64_t fixed_floats) {
  const uint64_t bytes = 4 * (per_frame_floats * frames + fixed_floats);
  if (bytes <= args.max_data_bytes) return kExitOk;
  const uint64_t room = args.max_data_bytes > 4 * fixed_floats ? args.max_data_bytes - 4 * fixed_floats : 0;
  std::fprintf(stderr,
               "mocap view: error: %s: the page's data would be %llu bytes (%zu frames x %llu values x 4 bytes), over "
               "--max-data-bytes %llu; at most %llu frames fit: choose them with --frames\n",
               args.out.c_str(), static_cast<unsigned long long>(bytes), frames,
               static_cast<unsigned long long>(per_frame_floats), static_cast<unsigned long long>(args.max_data_bytes),
               static_cast<unsigned long long>(room / std::max<uint64_t>(4 * per_frame_floats, 1)));
  return kExitBadInput;
}

// The skeleton's joints and end sites at `frames`, in the page's coordinates.
int SkeletonFrames(const ViewArgs& args, Motion& motion, const std::vector<int64_t>& frames, view::ViewMotion& out,
                   bool& unit_known) {
  unit_known = motion.skeleton.coords.unit_known();
  ChangeCoordinates(motion, ViewCoordinates(motion.skeleton.coords));
  const Skeleton& skeleton = motion.skeleton;
  const uint64_t per_frame = 3 * (skeleton.names.size() + skeleton.end_sites.size());
  if (const int rc = CheckDataSize(args, frames.size(), per_frame, 0); rc != kExitOk) return rc;
  out.names = skeleton.names;
  out.parents.assign(skeleton.parents.begin(), skeleton.parents.end());
  for (const EndSite& site : skeleton.end_sites) out.site_parents.push_back(site.parent);
  std::vector<Vec3> joints, sites;
  for (const int64_t f : frames) {
    FramePositions(skeleton, motion.clip, f, joints, sites);
    for (const Vec3& p : joints) Append(out.joints, p);
    for (const Vec3& p : sites) Append(out.sites, p);
  }
  return kExitOk;
}

// MESH's rig driven by the motion at each frame's time and skinned (linear blend skinning, as
// `mocap skin --mesh`), with the rig's joints and end sites, in the page's coordinates.
int MeshPageFrames(const ViewArgs& args, const std::string& motion_file, Motion& motion, const std::vector<int64_t>& frames,
                   view::ViewMotion& out, bool& unit_known) {
  std::vector<double> times;
  for (const int64_t f : frames) times.push_back(motion.clip.start_time_s + static_cast<double>(f) * motion.clip.frame_time_s);
  const auto check = [&](const MeshFrames& rig) {
    const uint64_t per_frame = 3 * (rig.vertex_count + rig.skeleton.names.size() + rig.skeleton.end_sites.size());
    return CheckDataSize(args, frames.size(), per_frame, rig.triangles.size());
  };
  MeshFrames rig;
  const int rc = SkinMeshFrames(
      "view", args.mesh, args.input, motion_file, motion, times, ViewCoordinates, check,
      [&](size_t, const std::vector<Vec3>& vertices, const std::vector<Vec3>& joints, const std::vector<Vec3>& sites) {
        for (const Vec3& p : vertices) Append(out.vertices, p);
        for (const Vec3& p : joints) Append(out.joints, p);
        for (const Vec3& p : sites) Append(out.sites, p);
      },
      rig);
  if (rc != kExitOk) return rc;
  unit_known = rig.skeleton.coords.unit_known();
  out.names = rig.skeleton.names;
  out.parents.assign(rig.skeleton.parents.begin(), rig.skeleton.parents.end());
  for (const EndSite& site : rig.skeleton.end_sites) out.site_parents.push_back(site.parent);
  out.triangles = rig.triangles;
  return kExitOk;
}

// One motion of the page at `frames` of its clip; `unit_known`: whether its positions are in
// metres (else as written).
int PageMotion(const ViewArgs& args, const std::string& file, Motion& motion, const std::vector<int64_t>& frames,
               view::ViewMotion& out, bool& unit_known) {
  out.label = std::filesystem::path(file).filename().string();
  out.frames = frames;
  for (const int64_t f : frames) out.times_s.push_back(motion.clip.start_time_s + static_cast<double>(f) * motion.clip.frame_time_s);
  return args.mesh.empty() ? SkeletonFrames(args, motion, frames, out, unit_known)
                           : MeshPageFrames(args, file, motion, frames, out, unit_known);
}

// OTHER's frames nearest the times of the first's shown frames (clamped to its clip).
std::vector<int64_t> FramesAtTimes(const Clip& clip, const std::vector<double>& times) {
  std::vector<int64_t> frames;
  for (const double t : times) {
    const double at = clip.frame_time_s > 0 ? std::round((t - clip.start_time_s) / clip.frame_time_s) : 0.0;
    frames.push_back(static_cast<int64_t>(std::clamp(at, 0.0, static_cast<double>(clip.frame_count - 1))));
  }
  return frames;
}

std::optional<formats::LoadedMotion> LoadWithFrames(const std::string& file, const InputOptions& input, int& exit_code) {
  std::optional<formats::LoadedMotion> loaded = LoadForCommand(file, input, exit_code);
  if (loaded && loaded->motion.clip.frame_count <= 0) {
    std::fprintf(stderr, "mocap view: error: %s: the motion has no frames\n", file.c_str());
    exit_code = kExitBadInput;
    return std::nullopt;
  }
  return loaded;
}

// OTHER beside the first motion (already spec.motions[0]), at the frames nearest its times.
int AddOther(const ViewArgs& args, Motion& other, bool first_in_metres, view::ViewSpec& spec) {
  bool metres = false;
  const std::vector<int64_t> frames = FramesAtTimes(other.clip, spec.motions[0].times_s);
  if (const int rc = PageMotion(args, args.other, other, frames, spec.motions[1], metres); rc != kExitOk) return rc;
  if (metres != first_in_metres && !QuietOutput()) {
    std::fprintf(stderr, "mocap view: note: one motion's unit is unknown: each is shown as its file gives it\n");
  }
  if (const uint64_t bytes = view::DataBytes(spec); bytes > args.max_data_bytes) {
    std::fprintf(stderr,
                 "mocap view: error: %s: the page's data for both motions would be %llu bytes, over --max-data-bytes "
                 "%llu: choose fewer frames with --frames\n",
                 args.out.c_str(), static_cast<unsigned long long>(bytes),
                 static_cast<unsigned long long>(args.max_data_bytes));
    return kExitBadInput;
  }
  return kExitOk;
}

int RunView(const ViewArgs& args) {
  if (const int rc = CheckHtmlOutput(args.out); rc != kExitOk) return rc;
  if (!view::HasThreeJs()) {
    return UsageError("view", "three.js was not installed at build time, so this build cannot write pages: run "
                              "scripts/install-deps.sh, then configure and build again");
  }
  int exit_code = kExitOk;
  std::optional<formats::LoadedMotion> first = LoadWithFrames(args.file, args.input, exit_code);
  if (!first) return exit_code;
  const Clip& clip = first->motion.clip;
  std::vector<int64_t> frames(static_cast<size_t>(clip.frame_count));
  for (size_t i = 0; i < frames.size(); ++i) frames[i] = static_cast<int64_t>(i);
  if (!args.frames.empty()) {
    std::string error;
    const std::optional<FrameSelection> selection = ParseFrameSelection(args.frames, clip.frame_count, error);
    if (!selection) return UsageError("view", "--frames: " + error);
    frames = selection->frames;
  }
  std::optional<formats::LoadedMotion> second;
  if (!args.other.empty()) {
    second = LoadWithFrames(args.other, args.input, exit_code);
    if (!second) return exit_code;
  }
  view::ViewSpec spec;
  spec.title = std::filesystem::path(args.file).filename().string() +
               (second ? " and " + std::filesystem::path(args.other).filename().string() : "");
  // The first's shown frames play at its rate; a selection plays as if consecutive.
  spec.frame_time_s = clip.frame_time_s > 0 ? clip.frame_time_s : 1.0 / 30;
  spec.motions.resize(second ? 2 : 1);
  bool metres = false;
  if (const int rc = PageMotion(args, args.file, first->motion, frames, spec.motions[0], metres); rc != kExitOk) return rc;
  spec.unit = metres ? "m" : "as written in the file (its unit is unknown)";
  if (second) {
    if (const int rc = AddOther(args, second->motion, metres, spec); rc != kExitOk) return rc;
  }
  std::string html, error;
  if (!view::ViewerPage(spec, html, error)) {
    std::fprintf(stderr, "mocap view: error: %s: %s\n", args.out.c_str(), error.c_str());
    return kExitFailure;
  }
  mocap::Diagnostics diagnostics;
  if (!mocap::WriteFileBytes(args.out, html, diagnostics)) {
    PrintDiagnostics(diagnostics);
    return ExitCodeFor(diagnostics);
  }
  // As preview and plot say which picture they wrote.
  if (!QuietOutput()) {
    std::fprintf(stderr, "mocap view: wrote %s (%zu bytes, %zu frames)\n", args.out.c_str(), html.size(), frames.size());
  }
  return kExitOk;
}

void SetupView(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<ViewArgs>(app, "view", "Self-contained HTML page that plays motions with three.js",
                                             exit_code, RunView);
  cmd->add_option("IN", args->file, "Motion file")->required();
  cmd->add_option("OTHER", args->other,
                  "A second motion shown beside the first (a conversion of it, say), at the frames nearest the first's "
                  "times");
  cmd->add_option("-o,--output", args->out, "OUT.html")->required();
  cmd->add_option("--frames", args->frames, "all | i,j,k | A:B (0-based, inclusive) of IN; default: all frames");
  cmd->add_option("--mesh", args->mesh,
                  "Show this mesh skinned by the motion(s) (as `mocap skin --mesh`: a MakeHuman folder or .mhskel, an "
                  "OBJ with automatic weights, a skinned glTF, FBX or Collada)");
  cmd->add_option("--max-data-bytes", args->max_data_bytes,
                  "Refuse (exit 3) when the page's frame data (joints, end sites, mesh vertices, 4 bytes a value) "
                  "would exceed this")
      ->capture_default_str();
  args->input.Register(*cmd);
}

MOCAP_REGISTER_COMMAND(47, SetupView);

}  // namespace
}  // namespace mocap::cli
