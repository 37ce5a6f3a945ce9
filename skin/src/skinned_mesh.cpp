// SPDX-License-Identifier: MIT
#include "mocap/skin/skinned_mesh.h"

#include <utility>

namespace mocap::skin {
namespace {

void ChangeTriples(std::vector<float>& xyz, const Mat3& m) {
  for (size_t i = 0; i + 2 < xyz.size(); i += 3) {
    const Vec3 v = m * Vec3(xyz[i], xyz[i + 1], xyz[i + 2]);
    for (int k = 0; k < 3; ++k) xyz[i + static_cast<size_t>(k)] = static_cast<float>(v[k]);
  }
}

}  // namespace

void ChangeCoordinates(Mesh& mesh, const CoordinateChange& change) {
  if (change.is_identity()) return;
  const Mat3 scaled = change.scale * change.axes;
  ChangeTriples(mesh.positions, scaled);
  for (std::vector<float>& deltas : mesh.morph_position_deltas) ChangeTriples(deltas, scaled);
  ChangeTriples(mesh.normals, change.axes);
  if (change.mirrors()) {
    for (size_t t = 0; t + 2 < mesh.triangles.size(); t += 3) std::swap(mesh.triangles[t + 1], mesh.triangles[t + 2]);
  }
}

void ChangeCoordinates(SkinnedMesh& mesh, const CoordinateChange& change) {
  if (change.is_identity()) return;
  ChangeCoordinates(mesh.mesh, change);
  for (Eigen::Matrix4d& m : mesh.binding.inverse_bind) m = change.Apply(m);
  mesh.bind_from_mesh = change.Apply(mesh.bind_from_mesh);
}

}  // namespace mocap::skin
