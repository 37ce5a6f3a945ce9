// SPDX-License-Identifier: MIT
#include "mocap/body/mesh_check.h"

#include <algorithm>
#include <unordered_map>

#include <Eigen/Geometry>

namespace mocap::body {
namespace {

Eigen::Vector3d Corner(std::span<const float> positions, uint32_t v) {
  return Eigen::Vector3d(positions[3 * size_t{v}], positions[3 * size_t{v} + 1], positions[3 * size_t{v} + 2]);
}

std::string TriangleName(size_t t) { return "triangle " + std::to_string(t); }

}  // namespace

std::vector<MeshProblem> FindMeshProblems(std::span<const float> positions, std::span<const uint32_t> triangles,
                                          size_t max_problems) {
  std::vector<MeshProblem> problems;
  const size_t vertices = positions.size() / 3;
  const auto report = [&](MeshProblem::Kind kind, size_t t, std::string message) {
    if (problems.size() < max_problems) problems.push_back({kind, static_cast<uint32_t>(t), std::move(message)});
  };
  std::unordered_map<uint64_t, uint32_t> edge_use;  // (low << 32 | high) -> triangles on the edge
  edge_use.reserve(triangles.size());
  for (size_t t = 0; 3 * t + 2 < triangles.size() && problems.size() < max_problems; ++t) {
    const uint32_t* c = &triangles[3 * t];
    if (const auto* bad = std::find_if(c, c + 3, [&](uint32_t v) { return v >= vertices; }); bad != c + 3) {
      report(MeshProblem::Kind::kIndexOutOfRange, t,
             TriangleName(t) + ": vertex " + std::to_string(*bad) + " out of range (the mesh has " +
                 std::to_string(vertices) + " vertices)");
      continue;
    }
    const Eigen::Vector3d e1 = Corner(positions, c[1]) - Corner(positions, c[0]);
    const Eigen::Vector3d e2 = Corner(positions, c[2]) - Corner(positions, c[0]);
    if (e1.cross(e2).norm() <= kDegenerateRatio * (e1.squaredNorm() + e2.squaredNorm())) {
      report(MeshProblem::Kind::kDegenerateTriangle, t,
             TriangleName(t) + " (vertices " + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " +
                 std::to_string(c[2]) + ") is degenerate: zero area");
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = std::min(c[k], c[(k + 1) % 3]), b = std::max(c[k], c[(k + 1) % 3]);
      if (++edge_use[(uint64_t{a} << 32) | b] == 3) {
        report(MeshProblem::Kind::kNonManifoldEdge, t,
               TriangleName(t) + ": edge " + std::to_string(a) + "-" + std::to_string(b) +
                   " is non-manifold (a third triangle on it)");
      }
    }
  }
  return problems;
}

int64_t FirstTopologyDifference(std::span<const uint32_t> a, std::span<const uint32_t> b) {
  const size_t common = std::min(a.size(), b.size()) / 3;
  for (size_t t = 0; t < common; ++t) {
    if (!std::equal(a.begin() + 3 * t, a.begin() + 3 * t + 3, b.begin() + 3 * t)) return static_cast<int64_t>(t);
  }
  return a.size() == b.size() ? -1 : static_cast<int64_t>(common);
}

}  // namespace mocap::body
