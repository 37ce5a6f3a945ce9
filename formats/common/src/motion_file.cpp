// SPDX-License-Identifier: MIT
#include "mocap/formats/motion_file.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace mocap::formats {

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

FileFormat FormatFromPath(const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext == ".bvh") return FileFormat::kBvh;
  if (ext == ".asf") return FileFormat::kAsf;
  if (ext == ".amc") return FileFormat::kAmc;
  if (ext == ".gltf") return FileFormat::kGltf;
  if (ext == ".glb") return FileFormat::kGlb;
  if (ext == ".fbx") return FileFormat::kFbx;
  if (ext == ".dae") return FileFormat::kCollada;
  if (ext == ".x" || ext == ".3ds" || ext == ".ms3d" || ext == ".md5mesh" || ext == ".smd") return FileFormat::kAssimpOther;
  return FileFormat::kUnknown;
}

const char* WhyNotWritten(FileFormat format) {
  if (format != FileFormat::kFbx) return nullptr;
  return "FBX output is refused: Assimp 5.2.5's FBX exporter writes files that Blender, Assimp's own importer and "
         "mocap's reader refuse (write .glb, .gltf or .dae instead)";
}

const char* FormatName(FileFormat format) {
  switch (format) {
    case FileFormat::kBvh: return "bvh";
    case FileFormat::kAsf: return "asf";
    case FileFormat::kAmc: return "amc";
    case FileFormat::kGltf: return "gltf";
    case FileFormat::kGlb: return "glb";
    case FileFormat::kFbx: return "fbx";
    case FileFormat::kCollada: return "collada";
    case FileFormat::kAssimpOther: return "assimp";
    case FileFormat::kUnknown: break;
  }
  return "unknown";
}

}  // namespace mocap::formats
