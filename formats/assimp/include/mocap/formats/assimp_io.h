// SPDX-License-Identifier: MIT
// Interchange through Assimp 5.2 (FBX, Collada and the other formats Assimp reads): import into
// the canonical model (Skeleton + Clips + skinned meshes) and export skeleton + animation
// (+ skinned meshes) to FBX / Collada / glTF. No Assimp type appears here.
//
// Import conventions (the one place Assimp's scene becomes ours):
//  - every aiNode is a joint (depth-first, parents first) except leaves that mocap's FBX writer
//    marks as End Sites (user property "mocap_end_site"), named by its node name; empty or
//    duplicate names become "node_<k>" with a warning; rest_local = the node transformation
//    decomposed into TRS (shear is lost, with a warning);
//  - animations are sampled uniformly (ticks converted with mTicksPerSecond, 25 when the file
//    gives 0, as Assimp documents) with linear keys and slerp for rotations, clamped at the ends;
//  - files the importer opens by name (OBJ's mtllib, references) resolve inside the input's
//    folder only: "..", absolute paths and symbolic links out of it are refused (a warning,
//    "refused to open"; an error with strict), as glTF URIs are;
//  - meshes with bones become SkinnedMesh: bone offset matrices are the inverse bind matrices,
//    bone weights the influences (mesh vertices as Assimp delivers them: triangulated, identical
//    vertices joined).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mocap/formats/motion_file.h"
#include "mocap/skeleton/clip.h"
#include "mocap/skin/skinned_mesh.h"

namespace mocap::formats {

struct AssimpScene {
  Skeleton skeleton;
  std::vector<Clip> clips;                    // one per animation, in file order
  std::vector<std::string> animation_names;
  std::vector<skin::SkinnedMesh> skinned_meshes;  // binding.joints are skeleton joint indices
  // Per joint, the channel names mocap's FBX writer records (user property "mocap_channels");
  // empty for other files' nodes.
  std::vector<std::vector<std::string>> channels;
};

struct AssimpImportOptions {
  // Default: each animation's own key grid when all its keys lie on one within float32
  // precision (as the glTF reader, DefaultGltfSampleGrid), else 30 fps.
  std::optional<FrameRate> sample_rate;
  Limits limits;
  bool strict = false;  // warnings become errors (then no scene)
};

ParseResult<AssimpScene> ImportWithAssimp(const std::string& path, const AssimpImportOptions& options);

// Export format ids are Assimp's: "fbx" (binary FBX), "fbxa", "collada", "glb2", "gltf2".
// The scene root is a node "mocap_root" above the skeleton's roots and the mesh nodes (Assimp's
// Collada exporter ignores the scene root's own transform). End sites become leaf nodes.
// Key times are written in seconds (1 tick per second). Note: Assimp 5.2 cannot re-import the
// binary FBX its own exporter writes ("fbx"); its ASCII FBX ("fbxa") and Collada round-trip.
Diagnostics ExportWithAssimp(const std::string& path, const std::string& format_id, const Skeleton& skeleton,
                             std::span<const Clip> clips, std::span<const skin::SkinnedMesh> skinned_meshes);

// The .fbx/.dae and the other Assimp formats entry points behind LoadMotion / SaveMotion (mocap/formats/motion_io.h).
ParseResult<LoadedMotion> LoadAssimpFile(const std::string& path, const LoadOptions& options);
Diagnostics SaveAssimpFile(const std::string& path, const Motion& motion, const SaveOptions& options);

}  // namespace mocap::formats
