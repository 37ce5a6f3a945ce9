// SPDX-License-Identifier: MIT
// mocap preview IN -o OUT.png [--frames SEL] [--view front|side|top|persp] [--names] [--size PX]
//               [--json]: a contact sheet of skeleton poses, one cell per selected frame, all cells
// in one projection, scale and framing.
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "cli_common.h"
#include "cli_pictures.h"
#include "command.h"
#include "mocap/pictures/contact_sheet.h"
#include "mocap/skeleton/local_to_model_job.h"

namespace mocap::cli {
namespace {

struct PreviewArgs {
  std::string file, out, frames, view = "front";
  bool names = false, json = false;
  int size = 240;
  InputOptions input;
};

// Cells beyond this make a sheet nobody can read (and a picture of tens of megapixels).
constexpr size_t kMaxCells = 400;

std::string Caption(int64_t frame, double time_s) {
  char text[96];
  std::snprintf(text, sizeof text, "frame %lld  %.3f s", static_cast<long long>(frame), time_s);
  return text;
}

void PrintGrid(const PreviewArgs& args, const pictures::SheetLayout& grid, const std::vector<int64_t>& frames) {
  nlohmann::ordered_json out;
  out["out"] = args.out;
  out["view"] = args.view;
  out["frames"] = frames;
  out["columns"] = grid.columns;
  out["rows"] = grid.rows;
  out["cell_px"] = grid.cell_px;
  out["caption_px"] = grid.caption_px;
  out["width"] = grid.columns * grid.cell_px;
  out["height"] = grid.rows * grid.cell_px;
  std::fputs(JsonText(out).c_str(), stdout);
}

int RunPreview(const PreviewArgs& args) {
  const std::optional<pictures::View> view = pictures::ParseView(args.view);
  if (!view) return UsageError("preview", "--view: expected front, side, top or persp, got '" + args.view + "'");
  if (args.size < 64 || args.size > 2048) return UsageError("preview", "--size: from 64 to 2048 pixels per cell");
  if (const int rc = CheckPngOutput("preview", args.out); rc != kExitOk) return rc;
  int exit_code = kExitOk;
  std::optional<formats::LoadedMotion> loaded = LoadForCommand(args.file, args.input, exit_code);
  if (!loaded) return exit_code;
  Motion& motion = loaded->motion;
  if (motion.clip.frame_count <= 0) {
    std::fprintf(stderr, "mocap preview: error: %s: the motion has no frames\n", args.file.c_str());
    return kExitBadInput;
  }
  std::vector<int64_t> frames = DefaultFkFrames(motion.clip.frame_count);
  if (!args.frames.empty()) {
    std::string error;
    const std::optional<FrameSelection> selection = ParseFrameSelection(args.frames, motion.clip.frame_count, error);
    if (!selection) return UsageError("preview", "--frames: " + error);
    frames = selection->frames;
  }
  if (frames.size() > kMaxCells) {
    return UsageError("preview", "--frames: " + std::to_string(frames.size()) + " frames, at most " +
                                     std::to_string(kMaxCells) + " cells fit a sheet");
  }
  // The views are defined in glTF's axes (up +Y, the character facing +Z); the motion's own
  // coordinate system says which of its axes those are.
  CoordinateSystem view_axes = motion.skeleton.coords;
  view_axes.axes = kGltfAxes;
  ChangeCoordinates(motion, view_axes);

  pictures::SheetSpec spec;
  spec.parents = motion.skeleton.parents;
  for (const EndSite& site : motion.skeleton.end_sites) spec.site_parents.push_back(site.parent);
  spec.names = motion.skeleton.names;
  spec.view = *view;
  spec.cell_px = args.size;
  spec.draw_names = args.names;
  for (int64_t f : frames) {
    pictures::PoseCell cell;
    FramePositions(motion.skeleton, motion.clip, f, cell.joints, cell.sites);
    cell.caption = Caption(f, motion.clip.start_time_s + static_cast<double>(f) * motion.clip.frame_time_s);
    spec.cells.push_back(std::move(cell));
  }
  std::string png, error;
  if (!pictures::DrawContactSheet(spec, png, error)) {
    std::fprintf(stderr, "mocap preview: error: %s: %s\n", args.out.c_str(), error.c_str());
    return kExitFailure;
  }
  if (const int rc = WritePng(args.out, png); rc != kExitOk) return rc;
  if (args.json) PrintGrid(args, pictures::SheetGrid(spec.cells.size(), spec.cell_px), frames);
  return kExitOk;
}

void SetupPreview(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<PreviewArgs>(app, "preview", "PNG contact sheet of skeleton poses", exit_code,
                                                RunPreview);
  cmd->add_option("IN", args->file, "Motion file")->required();
  cmd->add_option("-o,--output", args->out, "OUT.png")->required();
  cmd->add_option("--frames", args->frames,
                  "all | i,j,k | A:B (0-based, inclusive), one cell each; default: all frames when there are at most "
                  "12, else the 12 frames round(i*(n-1)/11)");
  cmd->add_option("--view", args->view,
                  "front (facing the character), side (from its left), top (from above) or persp (from front-left-above)")
      ->capture_default_str();
  cmd->add_flag("--names", args->names, "Write each joint's name beside it");
  cmd->add_option("--size", args->size, "Cell width and height in pixels (caption included)")->capture_default_str();
  cmd->add_flag("--json", args->json, "Print the grid (columns, rows, cell size, frames) as JSON on stdout");
  args->input.Register(*cmd);
}

MOCAP_REGISTER_COMMAND(46, SetupPreview);

}  // namespace
}  // namespace mocap::cli
