// SPDX-License-Identifier: MIT
// A skeleton and the meshes bound to it, loaded for skinning the way `mocap skin --mesh` and
// mocapkit.read_mesh / mocapkit.skin load them, and the steps every skinning front end takes:
// the motion moved into the rig's coordinates, one Skinner per mesh, each frame skinned into
// one combined vertex stream (meshes in order).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/base/limits.h"
#include "mocap/formats/gltf.h"
#include "mocap/skeleton/clip.h"
#include "mocap/skin/skinned_mesh.h"
#include "mocap/skin/skinner.h"

namespace mocap::frontend {

struct MeshRig {
  Skeleton skeleton;
  std::vector<skin::SkinnedMesh> meshes;  // in output vertex order
  std::vector<float> corner_uvs;  // a MakeHuman body's uvs per triangle corner (#F x 3 x 2), or empty
  std::string description;        // for people: "MakeHuman body, 13380 vertices"
  size_t vertex_count() const;
  // The meshes as one, in output vertex order ("rest"): positions, triangles, and uvs and
  // normals when every mesh has them.
  skin::Mesh Combined() const;
};

struct MeshRigOptions {
  bool strict = false;
  Limits limits;
  bool include_helpers = false;         // MakeHuman: also the helper geometry
  std::string auto_weights = "smooth";  // OBJ: "smooth" or "rigid" automatic weights
  int auto_influences = 4;              // OBJ, smooth: joints per vertex
  int threads = 0;                      // OBJ, smooth: 0 = all cores
};

// A glTF's own animation, for a skinned glTF driven by itself (evaluated exactly through its
// samplers at any time with formats::SampleNodeWorld).
struct GltfOwnAnimation {
  formats::GltfAsset asset;
  int32_t animation = -1;               // -1: the file has none (the rest pose)
  std::vector<int32_t> node_of_joint;
  Motion motion;                        // the rig's skeleton with the animation's uniform clip
};

// Every skinned primitive of a glTF, in node/primitive order. With `own`, also the animation
// named or numbered by `animation` (empty: the first) as `own`. Returns kExitOk, else the exit
// code with the file's diagnostics in `diagnostics` or a message in `error`.
int LoadGltfRig(const std::string& path, const MeshRigOptions& options, MeshRig& rig, GltfOwnAnimation* own,
                const std::string& animation, Diagnostics& diagnostics, std::string& error);

// A mesh for skinning: a MakeHuman folder (base.obj + default.mhskel + default_weights.mhw) or
// its .mhskel, an OBJ (automatic weights on `motion_skeleton` at rest: required for OBJ), a
// skinned glTF, or an FBX/Collada file with a skinned mesh (through Assimp). Returns kExitOk,
// else the exit code with the diagnostics in `diagnostics` or a message in `error`.
int LoadMeshRig(const std::string& path, const MeshRigOptions& options, const Skeleton* motion_skeleton, MeshRig& rig,
                Diagnostics& diagnostics, std::string& error);

// The motion in the rig's unit and axes, so that root translations move the mesh the right
// distance; a motion or rig whose unit is unknown is taken to be in the other's. Returns what
// was assumed or changed, for a note ("" when nothing).
std::string AlignMotionToRig(const std::string& motion_name, const MeshRig& rig, Motion& motion);

// One Skinner per mesh of `rig` with `options`. Under `strict`, weights that lose influences
// are refused. Returns kExitOk, else kExitBadInput with `error`; `notes` gets what the weights
// conversion changed.
int MakeSkinners(const MeshRig& rig, const skin::SkinnerOptions& options, bool strict, std::vector<skin::Skinner>& skinners,
                 bool& with_normals, std::vector<std::string>& notes, std::string& error);

// The times a motion is skinned at: `fps` > 0 gives a uniform rate over the clip's duration
// (frame f at start + f / fps), else the clip's own frames (one at rest for an empty clip).
std::vector<double> SkinSampleTimes(const Clip& clip, double fps);

// Skins every mesh at `model` (model_from_joint of the rig's skeleton) into the combined
// streams (vertex_count() x 3 floats each; normals empty or as large). False with the failing
// mesh's index.
bool SkinAll(std::vector<skin::Skinner>& skinners, const MeshRig& rig, std::span<const Mat4> model,
             std::span<float> positions, std::span<float> normals, size_t& failed_mesh);

// What the skinners' precision choice did over the frames they skinned, in one line for a note
// ("2752 frames in float, error bound 3.2e-06 (1.4e-07 of the extent 23.1); 0 in double"), or
// a warning-worthy line when dqs/blend frames exceeded the tolerance (`over_bound` set).
std::string PrecisionSummary(const std::vector<skin::Skinner>& skinners, bool& over_bound);

}  // namespace mocap::frontend
