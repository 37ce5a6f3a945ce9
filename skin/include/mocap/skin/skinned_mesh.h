// SPDX-License-Identifier: MIT
// A mesh bound to a skeleton: which joints it uses and its bind pose, kept separate from the
// skeleton's rest pose (glTF inverseBindMatrices; MakeHuman/FBX bind poses).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/skeleton/skeleton.h"
#include "mocap/skin/mesh.h"
#include "mocap/skin/skin_weights.h"

namespace mocap::skin {

struct SkinBinding {
  std::vector<int32_t> joints;              // skin joint k -> skeleton joint index
  std::vector<Eigen::Matrix4d> inverse_bind;  // per skin joint: joint_from_bind (bind space -> joint)
  VariableInfluences influences;            // indices refer to skin joints (0..joints.size())
};

struct SkinnedMesh {
  Mesh mesh;
  SkinBinding binding;
  // bind_from_mesh: transform applied to mesh positions before skinning (glTF: identity per
  // spec; the mesh node's own transform is ignored for skinned meshes).
  Eigen::Matrix4d bind_from_mesh = Eigen::Matrix4d::Identity();
};

// Re-expresses a mesh and its binding in other coordinates (see mocap/skeleton/
// coordinate_system.h): positions and morph offsets scaled and turned, normals turned, inverse
// bind and bind_from_mesh conjugated; a mirroring change also reverses each triangle's winding
// so that faces keep facing out.
void ChangeCoordinates(Mesh& mesh, const CoordinateChange& change);
void ChangeCoordinates(SkinnedMesh& mesh, const CoordinateChange& change);

}  // namespace mocap::skin
