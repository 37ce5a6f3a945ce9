// SPDX-License-Identifier: MIT
// Triangle mesh in flat float streams (libigl-style shape notes).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace mocap::skin {

struct Mesh {
  std::string name;
  std::vector<float> positions;   // #V x 3, xyz xyz ..., bind space (file units)
  std::vector<float> normals;     // #V x 3 or empty
  std::vector<float> uvs;         // #V x 2 or empty
  std::vector<uint32_t> triangles;  // #F x 3 vertex indices
  // Morph targets: each is #V x 3 position offsets; weights are the default weights.
  std::vector<std::vector<float>> morph_position_deltas;
  std::vector<float> morph_default_weights;

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return triangles.size() / 3; }
  // Empty string when consistent (sizes, indices in range, values finite), else a message.
  std::string Validate() const;
};

}  // namespace mocap::skin
