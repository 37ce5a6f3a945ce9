// SPDX-License-Identifier: MIT
// Area-weighted vertex normals of a triangle mesh (for meshes read without normals).
#pragma once

#include "mocap/skin/mesh.h"

namespace mocap::skin {

// Fills mesh.normals (#V x 3) with normalized sums of the incident triangles' cross products;
// vertices on no triangle get (0, 0, 0). Requires mesh.Validate() to pass.
void ComputeVertexNormals(Mesh& mesh);

}  // namespace mocap::skin
