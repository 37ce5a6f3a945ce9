// SPDX-License-Identifier: MIT
// The FBX scene of a skeleton, its clips and skinned meshes as a node tree (private to mocap::fbx).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "fbx_node.h"
#include "mocap/base/diagnostics.h"
#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/euler.h"
#include "mocap/skin/skinned_mesh.h"

namespace mocap::formats::fbx {

struct SceneInput {
  const Skeleton* skeleton = nullptr;  // in the coordinates it is written in (valid)
  std::span<const Clip> clips;
  std::span<const skin::SkinnedMesh> meshes;
  std::span<const EulerOrder> orders;  // one per joint
  // Per joint, the channel names to record in the user property "mocap_channels" (BVH names, as
  // SourceInfo::channels); empty (or an empty entry) writes none.
  std::span<const std::vector<std::string>> channels;
  uint32_t version = 7400;  // FBXVersion in the header extension
  bool binary = true;       // FileId is written to binary files only
  std::string creator;
  std::string file;  // for diagnostics
};

// The top-level nodes (FBXHeaderExtension ... Takes); false after an error in `diagnostics`.
bool BuildScene(const SceneInput& input, std::vector<Node>& top, Diagnostics& diagnostics);

}  // namespace mocap::formats::fbx
