// SPDX-License-Identifier: MIT
// Per-triangle deformation gradients between two meshes of one topology: the 3x3 map that
// carries a rest triangle onto its deformed copy. The common ground of SCAPE (Anguelov et al.
// 2005), deformation transfer (Sumner & Popovic 2004) and registration: each learns, copies or
// regularizes these matrices.
//
// A triangle (v1, v2, v3) spans the frame V = [v2 - v1, v3 - v1, n] with the scaled normal
// n = (v2 - v1) x (v3 - v1) / sqrt(|(v2 - v1) x (v3 - v1)|) (Sumner's fourth vertex, so the
// normal direction scales like an edge). The gradient of the rest -> deformed map is
// T = V_deformed * V_rest^-1: T maps both rest edges exactly onto the deformed edges, and the
// rest normal onto the deformed one.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace mocap::body {

// The frame [e1, e2, n] of triangle t (columns), from flat xyz positions and a flat index list.
// Degenerate triangles (zero area) give a singular frame.
Eigen::Matrix3d TriangleFrame(std::span<const float> positions, std::span<const uint32_t> triangles, size_t t);

struct DeformationGradients {
  std::vector<Eigen::Matrix3d> gradients;  // one per triangle: deformed frame * rest frame^-1
  std::vector<uint32_t> degenerate;        // triangles whose rest frame is singular (identity given)
};

// Gradients of every triangle of `triangles` (#F x 3, indices into both position arrays) from
// `rest` to `deformed` (#V x 3 each, same size). Indices must be in range (callers validate
// meshes first, e.g. skin::Mesh::Validate).
DeformationGradients ComputeDeformationGradients(std::span<const float> rest, std::span<const float> deformed,
                                                 std::span<const uint32_t> triangles);

}  // namespace mocap::body
