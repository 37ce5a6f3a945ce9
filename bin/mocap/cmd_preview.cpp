// SPDX-License-Identifier: MIT
// mocap preview IN -o OUT.png [--frames SEL] [--view front|side|top|persp] [--names] [--size PX]
//               [--mesh MESH] [--json]: a contact sheet of skeleton poses, one cell per selected
// frame, all cells in one projection, scale and framing; with --mesh, the mesh skinned by the
// motion (as `mocap skin --mesh` drives it) under the rig's bones.
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "cli_common.h"
#include "cli_mesh_frames.h"
#include "cli_pictures.h"
#include "command.h"
#include "mocap/pictures/contact_sheet.h"
#include "mocap/skeleton/local_to_model_job.h"

namespace mocap::cli {
namespace {

struct PreviewArgs {
  std::string file, out, frames, view = "front", mesh;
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

// The view's coordinates: glTF's axes, in `coords`' unit.
CoordinateSystem ViewAxes(CoordinateSystem coords) {
  coords.axes = kGltfAxes;
  return coords;
}

// The skeleton's cells: joint origins and end-site tips at each frame. Returns the change from
// the motion's coordinates to the view's.
CoordinateChange SkeletonCells(Motion& motion, const std::vector<int64_t>& frames, pictures::SheetSpec& spec) {
  const CoordinateChange to_view = ChangeCoordinates(motion, ViewAxes(motion.skeleton.coords));
  spec.parents = motion.skeleton.parents;
  for (const EndSite& site : motion.skeleton.end_sites) spec.site_parents.push_back(site.parent);
  spec.names = motion.skeleton.names;
  for (size_t i = 0; i < frames.size(); ++i) {
    FramePositions(motion.skeleton, motion.clip, frames[i], spec.cells[i].joints, spec.cells[i].sites);
  }
  return to_view;
}

// The mesh's cells: MESH's rig driven by the motion at each frame's time and skinned (linear
// blend skinning), the rig's bones over it; `to_view` becomes the change from the mesh's
// coordinates to the view's. Returns kExitOk or the exit code, with a message.
int MeshCells(const PreviewArgs& args, Motion& motion, const std::vector<int64_t>& frames, pictures::SheetSpec& spec,
              CoordinateChange& to_view) {
  std::vector<double> times;
  for (int64_t f : frames) times.push_back(motion.clip.start_time_s + static_cast<double>(f) * motion.clip.frame_time_s);
  MeshFrames rig;
  const int rc = SkinMeshFrames(
      "preview", args.mesh, args.input, args.file, motion, times, ViewAxes, nullptr,
      [&](size_t i, const std::vector<Vec3>& vertices, const std::vector<Vec3>& joints, const std::vector<Vec3>& sites) {
        spec.cells[i].vertices = vertices;
        spec.cells[i].joints = joints;
        spec.cells[i].sites = sites;
      },
      rig);
  if (rc != kExitOk) return rc;
  to_view = rig.to_view;
  spec.parents = rig.skeleton.parents;
  for (const EndSite& site : rig.skeleton.end_sites) spec.site_parents.push_back(site.parent);
  spec.names = rig.skeleton.names;
  spec.triangles = rig.triangles;
  return kExitOk;
}

nlohmann::ordered_json VectorJson(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

// The sheet's layout and its projection (pictures::SheetProjection), so that a reader can place
// any point of the input in the picture: `to_view` (3 x 3, row-major) takes the drawn input's
// coordinates (the motion's, or the mesh's with --mesh) to the view's, glTF's axes.
void PrintGrid(const PreviewArgs& args, const pictures::SheetLayout& grid, const std::vector<int64_t>& frames,
               const pictures::SheetProjection& projection, const CoordinateChange& to_view) {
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
  nlohmann::ordered_json p;
  const Mat3 m = to_view.scale * to_view.axes;
  p["to_view"] = {m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1), m(2, 2)};
  p["perspective"] = projection.perspective;
  p["right"] = VectorJson(projection.right);
  p["up"] = VectorJson(projection.up);
  p["forward"] = VectorJson(projection.forward);
  if (projection.perspective) p["eye"] = VectorJson(projection.eye);
  p["scale"] = projection.scale;
  p["u0"] = projection.u0;
  p["v0"] = projection.v0;
  p["margin"] = projection.margin;
  p["dot_radius"] = projection.dot_radius;
  out["projection"] = p;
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
  // coordinate system (or the mesh's) says which of its axes those are.
  pictures::SheetSpec spec;
  spec.view = *view;
  spec.cell_px = args.size;
  spec.draw_names = args.names;
  spec.cells.resize(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    const double t = motion.clip.start_time_s + static_cast<double>(frames[i]) * motion.clip.frame_time_s;
    spec.cells[i].caption = Caption(frames[i], t);
  }
  CoordinateChange to_view;
  if (args.mesh.empty()) {
    to_view = SkeletonCells(motion, frames, spec);
  } else if (const int rc = MeshCells(args, motion, frames, spec, to_view); rc != kExitOk) {
    return rc;
  }
  std::string png, error;
  pictures::SheetProjection projection;
  if (!pictures::DrawContactSheet(spec, png, error, &projection)) {
    std::fprintf(stderr, "mocap preview: error: %s: %s\n", args.out.c_str(), error.c_str());
    return kExitFailure;
  }
  if (const int rc = WritePng("preview", args.out, png); rc != kExitOk) return rc;
  if (args.json) PrintGrid(args, pictures::SheetGrid(spec.cells.size(), spec.cell_px), frames, projection, to_view);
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
  cmd->add_option("--mesh", args->mesh,
                  "Draw this mesh skinned by the motion under the bones (as `mocap skin --mesh`: a MakeHuman folder or "
                  ".mhskel, an OBJ with automatic weights, a skinned glTF, FBX or Collada)");
  cmd->add_flag("--json", args->json, "Print the grid (columns, rows, cell size, frames) as JSON on stdout");
  args->input.Register(*cmd);
}

MOCAP_REGISTER_COMMAND(46, SetupPreview);

}  // namespace
}  // namespace mocap::cli
