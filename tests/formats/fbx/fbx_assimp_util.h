// SPDX-License-Identifier: MIT
// An FBX file as Assimp's own importer reads it: the common AssimpScene (assimp_scene.h) with
// the importer set up for the files our writer writes.
#pragma once

#include <filesystem>

#include "assimp_scene.h"

namespace mocap::test {

class AssimpFbxScene : public AssimpScene {
 public:
  explicit AssimpFbxScene(const std::filesystem::path& path, unsigned flags = 0)
      : AssimpScene(path, flags, [](Assimp::Importer& importer) {
          // The writer writes no pivots; this keeps Assimp from adding helper nodes for any it imagines.
          importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS, false);
        }) {}
};

}  // namespace mocap::test
