// SPDX-License-Identifier: MIT
// What `mocap register` and `mocap deform-transfer` share: meshes read and checked with located
// diagnostics (mesh_check.h's problems at the line of the offending face), and vertex pairs from
// a JSON file {"pairs": [[a, b], ...]} or Sumner's .cons (the count, then "a, b" per line).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/body/body_files.h"
#include "mocap/skin/mesh.h"

namespace mocap::cli {

struct CheckedMesh {
  std::string path;
  skin::Mesh mesh;
  std::vector<uint32_t> triangle_line;  // of each triangle's face in the file

  SourceLocation TriangleLocation(size_t t) const {
    return t < triangle_line.size() ? SourceLocation::Text(path, triangle_line[t], 1) : SourceLocation::File(path);
  }
};

// Reads an OBJ or a PLY and reports mesh_check.h's problems (errors; non-manifold edges as warnings, errors
// under `strict`). nullopt when it cannot be used; everything goes to `diagnostics`.
std::optional<CheckedMesh> ReadCheckedMesh(const std::string& path, bool strict, uint64_t max_bytes,
                                           Diagnostics& diagnostics);

// An error at `posed` when it does not have `reference`'s vertex count and triangles (located at
// the first face that differs). True when they match.
bool CheckSameTopology(const CheckedMesh& reference, const CheckedMesh& posed, Diagnostics& diagnostics);

using body::VertexPairs;

// .cons by extension, else JSON (body_files.h). Errors located at line:col or at the JSON pointer.
std::optional<VertexPairs> ReadVertexPairs(const std::string& path, uint64_t max_bytes, Diagnostics& diagnostics);

// An error at the pair when pairs[i][side] >= count (`what`: "template vertex", ...).
bool CheckPairRange(const VertexPairs& pairs, int side, size_t count, const std::string& what, Diagnostics& diagnostics);

}  // namespace mocap::cli
