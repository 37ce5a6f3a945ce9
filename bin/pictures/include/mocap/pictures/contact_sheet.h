// SPDX-License-Identifier: MIT
// A contact sheet of skeleton poses: a grid of square cells, one per pose, each with the bones
// (lines parent -> child and to end sites), the joints (dots), optionally the joint names, the
// ground and a caption (frame number and time). Every cell shares one projection, scale and
// framing (the extent of all poses), so that motion between cells shows as movement. A skinned
// mesh, when given, is drawn under the bones: its triangles filled in flat grey shades (by how
// squarely each faces the camera), farthest first (painter's order by depth).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/skeleton/conventions.h"

namespace mocap::pictures {

// Projections of points given in glTF's axes (+Y up, +Z the way the character faces, +X its
// left). front: looking at the character's front (screen right = +X, up = +Y); side: from its
// left (screen right = -Z, up = +Y); top: from above (screen right = -X, up = +Z, forward);
// persp: a pinhole camera in front of, left of and above the poses' centre, looking at it.
enum class View { kFront, kSide, kTop, kPersp };
std::optional<View> ParseView(std::string_view name);  // "front", "side", "top", "persp"

struct PoseCell {
  std::vector<Vec3> joints;  // joint origins, one per joint of the sheet's skeleton
  std::vector<Vec3> sites;   // end-site tips, one per SheetSpec::site_parents
  std::vector<Vec3> vertices;  // the skinned mesh's vertices in this pose (empty: no mesh)
  std::string caption;       // under the cell ("frame 12  0.400 s")
};

struct SheetSpec {
  std::vector<int32_t> parents;       // per joint, -1 for roots
  std::vector<int32_t> site_parents;  // per end site, its joint
  std::vector<std::string> names;     // per joint; drawn when `draw_names`
  std::vector<uint32_t> triangles;    // the mesh: 3 indices into PoseCell::vertices per triangle
  std::vector<PoseCell> cells;
  View view = View::kFront;
  int cell_px = 240;                  // every cell is cell_px x cell_px, caption included
  bool draw_names = false;
};

// The grid: ceil(sqrt(n)) columns, as many rows as needed, filled row by row; the picture is
// columns * cell_px wide and rows * cell_px high. The bottom caption_px of each cell hold its
// caption; the poses are drawn above.
struct SheetLayout {
  int columns = 0, rows = 0, cell_px = 0, caption_px = 0;
};
SheetLayout SheetGrid(size_t cell_count, int cell_px);

// Where a point p (glTF axes, as the cells give it) is drawn in cell (column c, row r):
//   u = p . right, v = p . up (orthographic), or, perspective, with d = p - eye:
//   u = d . right / (d . forward), v = d . up / (d . forward);
//   x = c * cell_px + margin + (u - u0) * scale,  y = r * cell_px + margin + (v0 - v) * scale
// in pixels from the picture's top-left corner. Joints are dots of dot_radius pixels.
struct SheetProjection {
  Vec3 right = Vec3::UnitX(), up = Vec3::UnitY(), forward = -Vec3::UnitZ(), eye = Vec3::Zero();
  bool perspective = false;
  double scale = 1, u0 = 0, v0 = 0, margin = 0, dot_radius = 0;
};

// Draws `spec` into `png` (the PNG file's bytes), and tells how points were placed when
// `projection` is given. False with `error` when cairo fails.
bool DrawContactSheet(const SheetSpec& spec, std::string& png, std::string& error,
                      SheetProjection* projection = nullptr);

}  // namespace mocap::pictures
