// SPDX-License-Identifier: MIT
// The checks a triangle mesh passes before registration or deformation transfer uses it. They
// name the triangle (callers that know where it was written, e.g. an OBJ face's line, locate it):
//  - an index out of range (a vertex the mesh does not have): an error;
//  - a degenerate triangle (two corners equal or all three on a line: no frame, so no deformation
//    gradient): an error;
//  - a non-manifold edge (an edge of three or more triangles): a warning. Neither algorithm needs
//    a manifold (the smoothness term runs over edges, gradients are per triangle), and real meshes
//    have such fins: the reference camel of Sumner & Popovic has 26.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace mocap::body {

struct MeshProblem {
  enum class Kind : uint8_t { kIndexOutOfRange, kDegenerateTriangle, kNonManifoldEdge };
  Kind kind = Kind::kIndexOutOfRange;
  uint32_t triangle = 0;  // the offending triangle (a non-manifold edge: its third triangle)
  std::string message;    // "triangle 12: corners 4 and 9 coincide", lower case

  bool is_error() const { return kind != Kind::kNonManifoldEdge; }
};

// A triangle is degenerate when |e1 x e2| <= kDegenerateRatio * (|e1|^2 + |e2|^2): its frame's
// condition number would be beyond what double-precision gradients resolve.
inline constexpr double kDegenerateRatio = 1e-12;

// The problems of `triangles` (#F x 3) over `positions` (#V x 3), in triangle order; at most
// `max_problems` (the first ones).
std::vector<MeshProblem> FindMeshProblems(std::span<const float> positions, std::span<const uint32_t> triangles,
                                          size_t max_problems = 100);

// The first triangle whose corners differ between two meshes of supposedly one topology, or
// min(#F_a, #F_b) when one list is a prefix of the other (then the counts differ), or -1 when
// they are the same.
int64_t FirstTopologyDifference(std::span<const uint32_t> a, std::span<const uint32_t> b);

}  // namespace mocap::body
