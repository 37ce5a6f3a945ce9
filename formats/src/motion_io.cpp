// SPDX-License-Identifier: MIT
#include "mocap/formats/motion_io.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "internal/format_registry.h"

namespace mocap::formats {
namespace {

SourceLocation FileOnly(const std::string& path) {
  SourceLocation where;
  where.file = path;
  return where;
}

}  // namespace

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

ParseResult<LoadedMotion> LoadMotion(const std::string& path, const LoadOptions& options) {
  switch (FormatFromPath(path)) {
    case FileFormat::kBvh: return internal::LoadBvhFile(path, options);
    case FileFormat::kAsf:
    case FileFormat::kAmc: return internal::LoadAsfAmcFile(path, options);
    case FileFormat::kGltf:
    case FileFormat::kGlb: return internal::LoadGltfFile(path, options);
    case FileFormat::kFbx:
    case FileFormat::kCollada:
    case FileFormat::kAssimpOther: return internal::LoadAssimpFile(path, options);
    case FileFormat::kUnknown: break;
  }
  ParseResult<LoadedMotion> result;
  result.diagnostics.Error(DiagCode::kUnsupported, FileOnly(path),
                           "unknown file extension; expected .bvh, .asf, .amc, .gltf, .glb, .fbx or .dae");
  return result;
}

Diagnostics SaveMotion(const std::string& path, const Motion& motion, const SaveOptions& options) {
  switch (FormatFromPath(path)) {
    case FileFormat::kBvh: return internal::SaveBvhFile(path, motion, options);
    case FileFormat::kAsf:
    case FileFormat::kAmc: return internal::SaveAsfAmcFile(path, motion, options);
    case FileFormat::kGltf:
    case FileFormat::kGlb: return internal::SaveGltfFile(path, motion, options);
    case FileFormat::kFbx:
    case FileFormat::kCollada: return internal::SaveAssimpFile(path, motion, options);
    case FileFormat::kAssimpOther:
    case FileFormat::kUnknown: break;
  }
  Diagnostics diagnostics;
  diagnostics.Error(DiagCode::kUnsupported, FileOnly(path),
                    "cannot write this file extension; expected .bvh, .amc, .asf, .gltf, .glb, .fbx or .dae");
  return diagnostics;
}

std::optional<std::string> ReadFileBytes(const std::string& path, uint64_t max_bytes, Diagnostics& diagnostics) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    diagnostics.Error(DiagCode::kIo, FileOnly(path), "is a directory, not a file");
    return std::nullopt;
  }
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    diagnostics.Error(DiagCode::kIo, FileOnly(path), std::string("cannot open: ") + std::strerror(errno));
    return std::nullopt;
  }
  std::string bytes;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec) {
    if (size > max_bytes) {
      std::fclose(f);
      diagnostics.Error(DiagCode::kLimitExceeded, FileOnly(path),
                        "file is " + std::to_string(size) + " bytes, over the limit of " + std::to_string(max_bytes));
      return std::nullopt;
    }
    bytes.reserve(static_cast<size_t>(size));
  }
  char buffer[1 << 16];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0) {
    if (bytes.size() + n > max_bytes) {
      std::fclose(f);
      diagnostics.Error(DiagCode::kLimitExceeded, FileOnly(path), "file exceeds the byte limit of " + std::to_string(max_bytes));
      return std::nullopt;
    }
    bytes.append(buffer, n);
  }
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) {
    diagnostics.Error(DiagCode::kIo, FileOnly(path), "read error");
    return std::nullopt;
  }
  return bytes;
}

bool WriteFileBytes(const std::string& path, std::string_view bytes, Diagnostics& diagnostics) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    diagnostics.Error(DiagCode::kIo, FileOnly(path), std::string("cannot create: ") + std::strerror(errno));
    return false;
  }
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    diagnostics.Error(DiagCode::kIo, FileOnly(path), "write failed");
    return false;
  }
  return true;
}

}  // namespace mocap::formats
