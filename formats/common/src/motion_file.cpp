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

const char* WhyNotWritten(FileFormat) { return nullptr; }

std::optional<EulerOrder> RotationOrderOfChannels(const std::vector<std::string>& channels) {
  std::vector<int> listed;
  for (const std::string& name : channels) {
    if (name.size() == 9 && name.compare(1, 8, "rotation") == 0 && name[0] >= 'X' && name[0] <= 'Z') {
      const int axis = name[0] - 'X';
      if (std::find(listed.begin(), listed.end(), axis) == listed.end()) listed.push_back(axis);
    }
  }
  if (listed.empty()) return std::nullopt;
  for (int a = 0; a < 3; ++a) {
    if (std::find(listed.begin(), listed.end(), a) == listed.end()) listed.push_back(a);
  }
  // Listed first = applied last: R = R(listed[0]) * R(listed[1]) * R(listed[2]).
  return EulerOrderFromAxes(listed[2], listed[1], listed[0]);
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
