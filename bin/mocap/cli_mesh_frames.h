// SPDX-License-Identifier: MIT
// What the picture commands (preview, view) draw for --mesh MESH: MESH's rig driven by the
// motion (as `mocap skin --mesh` drives it) and skinned by linear blend skinning at given times,
// with the rig's joints and end sites, in the picture's coordinates.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "cli_common.h"
#include "mocap/skeleton/coordinate_system.h"
#include "mocap/skeleton/skeleton.h"

namespace mocap::cli {

struct MeshFrames {
  Skeleton skeleton;                // the rig's
  std::vector<uint32_t> triangles;  // of its meshes, combined
  size_t vertex_count = 0;
  CoordinateChange to_view;         // the rig's coordinates -> the picture's
};

// One pose: the skinned vertices, the joint origins and the end-site tips, in the picture's
// coordinates.
using MeshFrameFn = std::function<void(size_t index, const std::vector<Vec3>& vertices, const std::vector<Vec3>& joints,
                                       const std::vector<Vec3>& sites)>;

// Loads MESH for `motion` (read from `motion_file`), aligns the motion to the rig, and calls
// `frame` for each of `times`; `view_of` gives the picture's coordinates for the rig's. `check`
// sees the rig's size before anything is skinned (a size limit): its nonzero code is returned.
// Returns kExitOk or the exit code, with the message printed as "mocap COMMAND: error: ...".
int SkinMeshFrames(const char* command, const std::string& mesh, const InputOptions& input, const std::string& motion_file,
                   Motion& motion, const std::vector<double>& times, CoordinateSystem (*view_of)(CoordinateSystem),
                   const std::function<int(const MeshFrames&)>& check, const MeshFrameFn& frame, MeshFrames& out);

}  // namespace mocap::cli
