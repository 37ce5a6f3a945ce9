// SPDX-License-Identifier: MIT
#include "mocap/skin/mesh_normals.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mocap::skin {

void ComputeVertexNormals(Mesh& mesh) {
  const size_t n = mesh.vertex_count();
  std::vector<double> acc(n * 3, 0.0);
  const auto p = [&](uint32_t v) {
    return Eigen::Vector3d(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
  };
  for (size_t f = 0; f + 2 < mesh.triangles.size(); f += 3) {
    const uint32_t a = mesh.triangles[f], b = mesh.triangles[f + 1], c = mesh.triangles[f + 2];
    const Eigen::Vector3d nf = (p(b) - p(a)).cross(p(c) - p(a));
    for (uint32_t v : {a, b, c}) {
      for (int k = 0; k < 3; ++k) acc[3 * v + static_cast<size_t>(k)] += nf[k];
    }
  }
  mesh.normals.assign(n * 3, 0.f);
  for (size_t v = 0; v < n; ++v) {
    const Eigen::Vector3d s(acc[3 * v], acc[3 * v + 1], acc[3 * v + 2]);
    const double len = s.norm();
    if (len <= 0) continue;
    for (int k = 0; k < 3; ++k) mesh.normals[3 * v + static_cast<size_t>(k)] = static_cast<float>(s[k] / len);
  }
}

}  // namespace mocap::skin
