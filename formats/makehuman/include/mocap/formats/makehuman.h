// SPDX-License-Identifier: MIT
// MakeHuman body model import (CC0 assets): base.obj (the hm08 base mesh), a skeleton file
// (.mhskel, JSON) and a weights file (.mhw, JSON).
//
// File formats as read here:
//  - .mhskel: {"bones": {name: {"head": joint, "tail": joint, "parent": name|null,
//    "rotation_plane": plane, "reference": ...}}, "joints": {joint: [vertex indices]},
//    "planes": {plane: [3 joints]}, "weights_file": name, ...}. A joint's position is the
//    mean of its listed base-mesh vertices (the helper "joint-*" cubes of base.obj).
//  - .mhw: {"weights": {bone: [[vertex, weight], ...]}, ...}.
//  - base.obj: Y up, 1 unit = 1 decimetre; group "body" is the skin, the other groups
//    ("helper-*" tights/skirt/hair/teeth/tongue/eyes/eyelashes/genitals, "joint-*" cubes)
//    are helper geometry.
//
// Result: Skeleton with one joint per bone, parents before children (depth first from the
// root, children in file order); joint frames are world-aligned (rest rotation identity,
// translation = head - parent head; the root's = its head), leaf bones get an end site at
// their tail. The bind pose equals the rest pose (inverse bind = inverse rest model transform).
// Rotation planes/roll are not used (world-aligned frames need none).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/skeleton/skeleton.h"
#include "mocap/skin/skin_weights.h"
#include "mocap/skin/skinned_mesh.h"

namespace mocap::formats {

struct MakeHumanOptions {
  bool include_helpers = false;   // keep helper geometry faces and all vertices
  bool compute_normals = true;    // area-weighted vertex normals when the OBJ has none
  uint64_t max_bytes = 1ull << 30;
};

struct MakeHumanBody {
  Skeleton skeleton;
  skin::SkinnedMesh skinned;               // binding.joints[k] = k (every skeleton joint)
  std::vector<uint32_t> source_vertex;     // kept vertex -> base.obj vertex index (ascending)
  size_t obj_vertex_count = 0;
  std::vector<std::string> bones_without_weights;  // skeleton bones the .mhw does not mention
  skin::WeightReport weight_report;        // of the kept vertices' weights as read (sums, gaps)
  uint32_t max_influences = 0;             // largest influence count of a kept vertex
  // Per kept triangle corner (u, v), #F x 3 x 2, when base.obj's uvs have seams (skinned.mesh.uvs
  // is then empty; MakeHuman's do): what a rest mesh written beside a cache carries.
  std::vector<float> corner_uvs;
};

struct MakeHumanPaths {
  std::string obj, skeleton, weights;
};

// The three files as bytes, with the names their diagnostics are located in.
struct MakeHumanTexts {
  std::string_view obj, skeleton, weights;
  std::string obj_name = "base.obj", skeleton_name = "default.mhskel", weights_name = "default_weights.mhw";
};

// Paths inside a folder: base.obj, default.mhskel, and the weights file the skeleton names
// (default_weights.mhw when it names none).
MakeHumanPaths MakeHumanFolderPaths(const std::string& folder);

// Reads the three files (the weights file from `paths.weights`, else the one the skeleton names
// beside it) and parses them with ParseMakeHuman.
ParseResult<MakeHumanBody> LoadMakeHuman(const MakeHumanPaths& paths, const MakeHumanOptions& options);
// The same from bytes. Errors are located: base.obj by line:col, the JSON files by the JSON
// pointer of the offending member (a syntax error by its byte offset). Refused: a joint vertex
// or weight vertex out of range, a bone whose head/tail joint or parent is missing, a bone
// hierarchy with a cycle, a weight that is not a finite number >= 0, a kept vertex whose
// weights sum to zero. Weights of a bone the skeleton lacks are dropped with a warning.
ParseResult<MakeHumanBody> ParseMakeHuman(const MakeHumanTexts& texts, const MakeHumanOptions& options);

// A MakeHuman target (.target): a morph of base.obj as lines "vertex dx dy dz" (the vertex's
// 0-based index in base.obj, its offset in base.obj's units), '#' comments and blank lines.
// Bodies are made by adding weighted targets to base.obj's positions.
struct MakeHumanTarget {
  std::vector<uint32_t> vertices;  // in file order, each once
  std::vector<float> offsets;      // 3 per listed vertex
};

// Refused with MH002 at line:col: a line that is not an index and three numbers, an index at or
// past `vertex_count` (base.obj's) or listed twice, an offset that is not finite in float32.
ParseResult<MakeHumanTarget> ParseMakeHumanTarget(std::string_view text, std::string_view file_name, size_t vertex_count);
ParseResult<MakeHumanTarget> ReadMakeHumanTarget(const std::string& path, size_t vertex_count,
                                                 uint64_t max_bytes = 1ull << 28);
// positions[3 v + c] += weight * offset for every listed vertex v; `positions` holds base.obj's
// vertices (3 floats each; MakeHumanBody::source_vertex maps kept vertices to them).
void ApplyMakeHumanTarget(const MakeHumanTarget& target, double weight, std::span<float> positions);

}  // namespace mocap::formats
