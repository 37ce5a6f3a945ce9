// SPDX-License-Identifier: MIT
// The program's side of the Assimp module (assimp_plugin.h): loading it, the output
// transaction of an export, and the LoadMotion/SaveMotion entry points.
#include "assimp_plugin.h"

#include <algorithm>

#include "mocap/base/atomic_output.h"
#include "mocap/base/sha256.h"

namespace mocap::formats {
namespace {

// The module's table, or nullptr with an error on `path` in `diag`.
const AssimpPluginTable* Table(const std::string& path, Diagnostics& diag) {
  return static_cast<const AssimpPluginTable*>(LoadPluginTable("assimp", kAssimpPluginAbi, "Assimp support", path, diag));
}

}  // namespace

ParseResult<AssimpScene> ImportWithAssimp(const std::string& path, const AssimpImportOptions& options) {
  ParseResult<AssimpScene> result;
  const AssimpPluginTable* table = Table(path, result.diagnostics);
  return table ? table->import(path, options) : result;
}

Diagnostics ExportWithAssimp(const std::string& path, const std::string& format_id, const Skeleton& skeleton,
                             std::span<const Clip> clips, std::span<const skin::SkinnedMesh> skinned_meshes) {
  Diagnostics diag;
  const AssimpPluginTable* table = Table(path, diag);
  if (!table) return diag;
  // Assimp writes by name: it gets the temporary, which becomes `path` when committed.
  OutputGroup outputs;
  const std::optional<std::string> temporary = outputs.transaction().StagePath(path, diag);
  if (!temporary) return diag;
  diag.Append(table->export_to_staged_path(path, *temporary, format_id, skeleton, clips, skinned_meshes));
  if (!diag.HasErrors()) outputs.Commit(diag);
  return diag;
}

ParseResult<LoadedMotion> LoadAssimpFile(const std::string& path, const LoadOptions& options) {
  ParseResult<LoadedMotion> result;
  auto scene = ImportWithAssimp(path, AssimpImportOptions{options.sample_rate, options.limits, options.strict});
  result.diagnostics.Append(scene.diagnostics);
  if (!scene.value) return result;
  LoadedMotion loaded;
  loaded.motion.skeleton = std::move(scene.value->skeleton);
  int32_t index = 0;
  if (!options.animation.empty()) {
    index = -1;
    for (size_t a = 0; a < scene.value->animation_names.size(); ++a) {
      if (scene.value->animation_names[a] == options.animation || std::to_string(a) == options.animation) index = static_cast<int32_t>(a);
    }
    if (index < 0) {
      result.diagnostics.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "animation '" + options.animation + "' not found");
      return result;
    }
  }
  if (static_cast<size_t>(index) < scene.value->clips.size()) {
    loaded.motion.clip = std::move(scene.value->clips[static_cast<size_t>(index)]);
  } else {
    loaded.motion.clip = Clip::AtRest(loaded.motion.skeleton, 1, 1.0 / 30.0);
  }
  loaded.source.format = FormatFromPath(path);
  loaded.source.animations = scene.value->animation_names;
  const auto& recorded = scene.value->channels;
  if (std::any_of(recorded.begin(), recorded.end(), [](const auto& c) { return !c.empty(); })) {
    loaded.source.channels = recorded;  // a file of mocap's FBX writer: the source's layout
  }
  if (options.hash_source) {
    // Assimp reads the file through its own I/O, so the hash takes a read of its own.
    if (const auto bytes = ReadFileBytes(path, options.limits.max_bytes, result.diagnostics)) {
      loaded.source.sha256 = Sha256Hex(*bytes);
    }
  }
  if (!result.diagnostics.HasErrors()) result.value = std::move(loaded);
  return result;
}

Diagnostics SaveAssimpFile(const std::string& path, const Motion& motion, const SaveOptions& options) {
  const FileFormat format = FormatFromPath(path);
  const char* id = format == FileFormat::kCollada ? "collada" : nullptr;
  if (!id) {
    Diagnostics d;
    const char* why = WhyNotWritten(format);
    d.Error(DiagCode::kUnsupported, SourceLocation::File(path), why ? why : "writing this format through Assimp is not supported (use .dae)");
    return d;
  }
  Diagnostics diagnostics = ExportWithAssimp(path, id, motion.skeleton, std::span<const Clip>(&motion.clip, 1), {});
  if (options.strict) diagnostics.PromoteWarningsIfLossy();
  return diagnostics;
}

}  // namespace mocap::formats
