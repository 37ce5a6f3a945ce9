// SPDX-License-Identifier: MIT
#include "mocap/formats/motion_io.h"

#include <type_traits>

#include "mocap/formats/asf_amc.h"
#include "mocap/formats/bvh.h"
#include "mocap/formats/fbx.h"
#include "mocap/formats/gltf.h"
#ifdef MOCAP_HAVE_ASSIMP
#include "mocap/formats/assimp_io.h"
#endif

namespace mocap::formats {
namespace {

template <class Result>
Result NotBuilt(const std::string& path) {
  Diagnostics diagnostics;
  diagnostics.Error(DiagCode::kUnsupported, SourceLocation::File(path),
                    "this build has no Assimp interchange (configure with -DMOCAP_WITH_ASSIMP=ON)");
  if constexpr (std::is_same_v<Result, Diagnostics>) {
    return diagnostics;
  } else {
    Result result;
    result.diagnostics = std::move(diagnostics);
    return result;
  }
}

}  // namespace

ParseResult<LoadedMotion> LoadMotion(const std::string& path, const LoadOptions& options) {
  switch (FormatFromPath(path)) {
    case FileFormat::kBvh: return LoadBvhFile(path, options);
    case FileFormat::kAsf:
    case FileFormat::kAmc: return LoadAsfAmcFile(path, options);
    case FileFormat::kGltf:
    case FileFormat::kGlb: return LoadGltfFile(path, options);
    case FileFormat::kFbx:
    case FileFormat::kCollada:
    case FileFormat::kAssimpOther:
#ifdef MOCAP_HAVE_ASSIMP
      return LoadAssimpFile(path, options);
#else
      return NotBuilt<ParseResult<LoadedMotion>>(path);
#endif
    case FileFormat::kUnknown: break;
  }
  ParseResult<LoadedMotion> result;
  result.diagnostics.Error(DiagCode::kUnsupported, SourceLocation::File(path),
                           "unknown file extension; expected .bvh, .asf, .amc, .gltf, .glb, .fbx or .dae");
  return result;
}

Diagnostics SaveMotionInPlace(const std::string& path, Motion& motion, const SaveOptions& options) {
  const FileFormat format = FormatFromPath(path);
  if (format == FileFormat::kGltf || format == FileFormat::kGlb) return SaveGltfFileInPlace(path, motion, options);
  return SaveMotion(path, motion, options);
}

Diagnostics SaveMotion(const std::string& path, const Motion& motion, const SaveOptions& options) {
  switch (FormatFromPath(path)) {
    case FileFormat::kBvh: return SaveBvhFile(path, motion, options);
    case FileFormat::kAsf:
    case FileFormat::kAmc: return SaveAsfAmcFile(path, motion, options);
    case FileFormat::kGltf:
    case FileFormat::kGlb: return SaveGltfFile(path, motion, options);
    case FileFormat::kFbx: return SaveFbxFile(path, motion, options);  // our writer (mocap/formats/fbx.h)
    case FileFormat::kCollada:
#ifdef MOCAP_HAVE_ASSIMP
      return SaveAssimpFile(path, motion, options);
#else
      return NotBuilt<Diagnostics>(path);
#endif
    case FileFormat::kAssimpOther:
    case FileFormat::kUnknown: break;
  }
  Diagnostics diagnostics;
  diagnostics.Error(DiagCode::kUnsupported, SourceLocation::File(path),
                    "cannot write this file extension; expected .bvh, .amc, .asf, .gltf, .glb, .fbx or .dae");
  return diagnostics;
}

}  // namespace mocap::formats
