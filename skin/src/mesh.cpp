// SPDX-License-Identifier: MIT
#include "mocap/skin/mesh.h"

#include <cmath>

namespace mocap::skin {

std::string Mesh::Validate() const {
  if (positions.size() % 3 != 0) return "position count is not a multiple of 3";
  const size_t v = vertex_count();
  if (!normals.empty() && normals.size() != positions.size()) return "normal count differs from position count";
  if (!uvs.empty() && uvs.size() != v * 2) return "uv count differs from vertex count";
  if (triangles.size() % 3 != 0) return "triangle index count is not a multiple of 3";
  for (uint32_t i : triangles) {
    if (i >= v) return "triangle index " + std::to_string(i) + " out of range (" + std::to_string(v) + " vertices)";
  }
  for (float x : positions) {
    if (!std::isfinite(x)) return "non-finite vertex position";
  }
  for (const auto& d : morph_position_deltas) {
    if (d.size() != positions.size()) return "morph target size differs from position count";
  }
  return {};
}

}  // namespace mocap::skin
