// SPDX-License-Identifier: MIT
// Vertex animation textures in OpenEXR with a JSON sidecar. The images are read and written by
// the OpenEXR module (exr_plugin.h), loaded on first use; its errors become diagnostics here.
#include "exr_plugin.h"
#include "mocap/base/json_document.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "mocap/base/atomic_output.h"
#include "mocap/base/file_io.h"
#include "mocap/formats/vat.h"

namespace mocap::formats {
namespace {

constexpr const char* kVatFormatName = "mocapkit-vat";

struct Layout {
  uint32_t width = 0, rows_per_frame = 0, height = 0;
};
Layout MakeLayout(uint32_t vertices, uint32_t frames, uint32_t max_width) {
  Layout l;
  l.width = std::max<uint32_t>(1, std::min(vertices, std::max<uint32_t>(1, max_width)));
  l.rows_per_frame = vertices == 0 ? 1 : (vertices + l.width - 1) / l.width;
  l.height = std::max<uint32_t>(1, l.rows_per_frame * frames);
  return l;
}

// The OpenEXR module's table, or nullptr with an error on `path` in `d`.
const ExrPluginTable* Exr(const std::string& path, Diagnostics& d) {
  return static_cast<const ExrPluginTable*>(LoadPluginTable("exr", kExrPluginAbi, "OpenEXR support", path, d));
}

// Writes `values` (frames * vertices * 3, frame-major) into an RGB EXR; "" or the error.
std::string WriteTexture(const ExrPluginTable& exr, const std::string& path, const std::vector<float>& values,
                         uint32_t vertices, uint32_t frames, const Layout& l, bool half_type) {
  std::vector<float> texels(static_cast<size_t>(l.width) * l.height * 3, 0.f);
  for (uint32_t f = 0; f < frames; ++f) {
    for (uint32_t v = 0; v < vertices; ++v) {
      const size_t texel = (static_cast<size_t>(f) * l.rows_per_frame + v / l.width) * l.width + v % l.width;
      const size_t src = (static_cast<size_t>(f) * vertices + v) * 3;
      for (size_t c = 0; c < 3; ++c) texels[texel * 3 + c] = values[src + c];
    }
  }
  return exr.write_rgb(path, texels, l.width, l.height, half_type);
}

// Reads an RGB EXR as float into values (frames * vertices * 3). Returns an error message or "".
std::string ReadTexture(const ExrPluginTable& exr, const std::string& path, uint32_t vertices, uint32_t frames,
                        const Layout& l, std::vector<float>& values) {
  std::vector<float> texels;
  if (std::string e = exr.read_rgb(path, l.width, l.height, texels); !e.empty()) return e;
  values.assign(static_cast<size_t>(frames) * vertices * 3, 0.f);
  for (uint32_t f = 0; f < frames; ++f) {
    for (uint32_t v = 0; v < vertices; ++v) {
      const size_t texel = (static_cast<size_t>(f) * l.rows_per_frame + v / l.width) * l.width + v % l.width;
      const size_t dst = (static_cast<size_t>(f) * vertices + v) * 3;
      for (size_t c = 0; c < 3; ++c) values[dst + c] = texels[texel * 3 + c];
    }
  }
  return {};
}

std::string SiblingName(const std::string& exr_path, const std::string& suffix, const std::string& ext) {
  const std::filesystem::path p(exr_path);
  return p.stem().string() + suffix + ext;
}

}  // namespace

std::string VatSidecarPath(const std::string& exr_path) {
  std::filesystem::path p(exr_path);
  p.replace_extension(".json");
  return p.string();
}

Diagnostics WriteVat(const std::string& path, const VertexCache& cache, std::span<const float> rest,
                     const VatOptions& options) {
  Diagnostics d;
  const uint32_t nv = cache.vertex_count;
  const size_t frames = cache.frame_count();
  if (cache.positions.size() != frames * nv * 3 || frames > std::numeric_limits<int32_t>::max()) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "inconsistent vertex cache");
    return d;
  }
  if (options.offsets_from_rest && rest.size() != static_cast<size_t>(nv) * 3) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "offsets from rest need the rest positions of every vertex");
    return d;
  }
  if (options.write_normals && cache.normals.size() != cache.positions.size()) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "normals texture requested but the cache has no normals");
    return d;
  }
  const Layout l = MakeLayout(nv, static_cast<uint32_t>(frames), options.max_width);
  if (static_cast<uint64_t>(l.rows_per_frame) * frames > static_cast<uint64_t>(std::numeric_limits<int32_t>::max())) {
    d.Error(DiagCode::kLimitExceeded, SourceLocation::File(path), "texture too tall");
    return d;
  }
  std::vector<float> values = cache.positions;
  if (options.offsets_from_rest) {
    for (size_t i = 0; i < values.size(); ++i) values[i] -= rest[i % rest.size()];
  }
  std::vector<double> lo(3, std::numeric_limits<double>::infinity()), hi(3, -std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < values.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], static_cast<double>(values[i]));
    hi[i % 3] = std::max(hi[i % 3], static_cast<double>(values[i]));
  }
  if (values.empty()) lo = hi = {0, 0, 0};
  const std::string normals_name = options.write_normals ? SiblingName(path, "_normals", ".exr") : "";
  // OpenEXR writes by name: it gets temporaries, which appear with the sidecar (written last,
  // the manifest of the set) when committed.
  const ExrPluginTable* exr = Exr(path, d);
  if (!exr) return d;
  OutputGroup outputs;
  const std::optional<std::string> texture = outputs.transaction().StagePath(path, d);
  if (!texture) return d;
  if (const std::string e = WriteTexture(*exr, *texture, values, nv, static_cast<uint32_t>(frames), l, options.half);
      !e.empty()) {
    d.Error(DiagCode::kIo, SourceLocation::File(path), e);
    return d;
  }
  if (options.write_normals) {
    const std::string np = (std::filesystem::path(path).parent_path() / normals_name).string();
    const std::optional<std::string> normals = outputs.transaction().StagePath(np, d);
    if (!normals) return d;
    if (const std::string e = WriteTexture(*exr, *normals, cache.normals, nv, static_cast<uint32_t>(frames), l, options.half);
        !e.empty()) {
      d.Error(DiagCode::kIo, SourceLocation::File(path), e);
      return d;
    }
  }
  nlohmann::json j;
  j["format"] = kVatFormatName;
  j["version"] = 1;
  j["vertex_count"] = nv;
  j["frame_count"] = frames;
  j["fps"] = options.fps;
  j["width"] = l.width;
  j["height"] = l.height;
  j["rows_per_frame"] = l.rows_per_frame;
  j["layout"] = "texel (x = v % width, y = frame * rows_per_frame + v / width), scanline 0 at the top; RGB = xyz";
  j["content"] = options.offsets_from_rest ? "offset_from_rest" : "absolute";
  j["pixel_type"] = options.half ? "half" : "float";
  j["bounds_min"] = lo;
  j["bounds_max"] = hi;
  j["positions_texture"] = std::filesystem::path(path).filename().string();
  j["normals_texture"] = options.write_normals ? nlohmann::json(normals_name) : nlohmann::json(nullptr);
  j["times_s"] = cache.times_s;
  if (WriteFileBytes(VatSidecarPath(path), j.dump(2) + "\n", d)) outputs.Commit(d);
  return d;
}

namespace {

// The sidecar's format name, sizes and layout, checked against the limits.
bool ReadSidecarLayout(const JsonDocument& j, const std::string& sidecar, const CacheReadOptions& options, VatInfo& info,
                       Diagnostics& d) {
  const auto get_uint = [&](const char* key, uint32_t& out) {
    if (!j.contains(key) || !j[key].is_number_unsigned() || j[key].get<uint64_t>() > std::numeric_limits<int32_t>::max()) {
      d.Error(DiagCode::kCacheFormat, SourceLocation::Json(sidecar, std::string("/") + key), std::string("missing or bad '") + key + "'");
      return false;
    }
    out = static_cast<uint32_t>(j[key].get<uint64_t>());
    return true;
  };
  if (!j.contains("format") || j["format"] != kVatFormatName) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Json(sidecar, "/format"), "not a mocapkit VAT sidecar");
    return false;
  }
  if (!get_uint("vertex_count", info.vertex_count) || !get_uint("frame_count", info.frame_count) ||
      !get_uint("width", info.width) || !get_uint("height", info.height) ||
      !get_uint("rows_per_frame", info.rows_per_frame)) {
    return false;
  }
  if (info.vertex_count > options.max_vertices || info.frame_count > options.max_frames) {
    d.Error(DiagCode::kLimitExceeded, SourceLocation::Json(sidecar, "/vertex_count"), "VAT exceeds the limits");
    return false;
  }
  const Layout expect = MakeLayout(info.vertex_count, info.frame_count, info.width);
  if (info.width == 0 || expect.width != info.width || expect.rows_per_frame != info.rows_per_frame ||
      expect.height != info.height) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Json(sidecar, "/width"), "width, height and rows_per_frame are inconsistent");
    return false;
  }
  if (static_cast<uint64_t>(info.width) * info.height * 12 > options.max_bytes) {
    d.Error(DiagCode::kLimitExceeded, SourceLocation::Json(sidecar, "/height"), "texture would exceed the memory limit");
    return false;
  }
  return true;
}

// An optional member of `j` of the wanted JSON type: false (with an error at its pointer) when
// present with another type.
bool Optional(const JsonDocument& j, const char* key, JsonDocument::value_t type, const std::string& sidecar, Diagnostics& d) {
  if (!j.contains(key)) return true;
  const JsonDocument::value_t have = j[key].type();
  const bool number = type == JsonDocument::value_t::number_float &&
                      (have == JsonDocument::value_t::number_integer || have == JsonDocument::value_t::number_unsigned);
  if (have == type || number || have == JsonDocument::value_t::null) return true;
  d.Error(DiagCode::kCacheFormat, SourceLocation::Json(sidecar, JsonPointerAppend("", key)), std::string("'") + key + "' has the wrong type");
  return false;
}

// `count` finite numbers under `key` (absent, null or []: none), else an error at the bad element.
bool ReadNumbers(const JsonDocument& j, const char* key, size_t count, const std::string& sidecar, std::vector<double>& out,
                 Diagnostics& d) {
  if (!j.contains(key) || j[key].is_null() || (j[key].is_array() && j[key].empty())) return true;
  const std::string pointer = JsonPointerAppend("", key);
  if (!j[key].is_array() || j[key].size() != count) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Json(sidecar, pointer), std::string("'") + key + "' must be an array of " + std::to_string(count) + " numbers");
    return false;
  }
  for (size_t i = 0; i < count; ++i) {
    const JsonDocument& x = j[key][i];
    if (!x.is_number() || !std::isfinite(x.get<double>())) {
      d.Error(DiagCode::kCacheFormat, SourceLocation::Json(sidecar, pointer + "/" + std::to_string(i)), "not a finite number");
      return false;
    }
    out.push_back(x.get<double>());
  }
  return true;
}

}  // namespace

bool ParseVatSidecar(std::string_view text, const std::string& sidecar, const CacheReadOptions& options, VatInfo& info,
                     Diagnostics& d) {
  const std::optional<JsonDocument> parsed = ParseJsonObject(text, sidecar, DiagCode::kCacheFormat, d);
  if (!parsed) return false;
  const JsonDocument& j = *parsed;
  using Type = JsonDocument::value_t;
  if (!ReadSidecarLayout(j, sidecar, options, info, d) || !Optional(j, "content", Type::string, sidecar, d) ||
      !Optional(j, "pixel_type", Type::string, sidecar, d) || !Optional(j, "fps", Type::number_float, sidecar, d) ||
      !Optional(j, "normals_texture", Type::string, sidecar, d)) {
    return false;
  }
  const std::string content = j.contains("content") && j["content"].is_string() ? j["content"].get<std::string>() : "";
  if (content != "absolute" && content != "offset_from_rest") {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Json(sidecar, "/content"), "content must be absolute or offset_from_rest");
    return false;
  }
  info.offsets_from_rest = content == "offset_from_rest";
  const std::string pixel = j.contains("pixel_type") && j["pixel_type"].is_string() ? j["pixel_type"].get<std::string>() : "float";
  if (pixel != "half" && pixel != "float") {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Json(sidecar, "/pixel_type"), "pixel_type must be half or float");
    return false;
  }
  info.half = pixel == "half";
  info.fps = j.contains("fps") && j["fps"].is_number() ? j["fps"].get<double>() : 0.0;
  if (!std::isfinite(info.fps) || info.fps < 0) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Json(sidecar, "/fps"), "fps must be a finite number >= 0");
    return false;
  }
  if (!ReadNumbers(j, "bounds_min", 3, sidecar, info.bounds_min, d) || !ReadNumbers(j, "bounds_max", 3, sidecar, info.bounds_max, d) ||
      !ReadNumbers(j, "times_s", info.frame_count, sidecar, info.times_s, d)) {
    return false;
  }
  if (j.contains("normals_texture") && j["normals_texture"].is_string()) {
    info.normals_file = j["normals_texture"].get<std::string>();
    info.has_normals = true;
    if (info.normals_file.empty() || info.normals_file.find('/') != std::string::npos ||
        info.normals_file.find('\\') != std::string::npos || info.normals_file == "." || info.normals_file == "..") {
      d.Error(DiagCode::kCacheFormat, SourceLocation::Json(sidecar, "/normals_texture"), "normals texture must be a plain file name");
      return false;
    }
  }
  return true;
}

namespace {

// The positions texture and, when the sidecar names one, the normals texture.
bool ReadTextures(const std::string& path, const VatInfo& info, VertexCache& c, Diagnostics& d) {
  const Layout l{info.width, info.rows_per_frame, info.height};
  const ExrPluginTable* exr = Exr(path, d);
  if (!exr) return false;
  if (const std::string e = ReadTexture(*exr, path, info.vertex_count, info.frame_count, l, c.positions); !e.empty()) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::File(path), e);
    return false;
  }
  if (info.has_normals) {
    const std::string np = (std::filesystem::path(path).parent_path() / info.normals_file).string();
    if (const std::string e = ReadTexture(*exr, np, info.vertex_count, info.frame_count, l, c.normals); !e.empty()) {
      d.Error(DiagCode::kCacheFormat, SourceLocation::File(np), e);
      return false;
    }
  }
  return true;
}

}  // namespace

ParseResult<VertexCache> ReadVat(const std::string& path, std::span<const float> rest, VatInfo* info_out,
                                 const CacheReadOptions& options) {
  ParseResult<VertexCache> r;
  auto& d = r.diagnostics;
  VatInfo info;
  const std::string sidecar = VatSidecarPath(path);
  const std::optional<std::string> text = ReadFileBytes(sidecar, 1ull << 28, d);
  if (!text || !ParseVatSidecar(*text, sidecar, options, info, d)) return r;
  info.positions_file = std::filesystem::path(path).filename().string();
  if (info.offsets_from_rest && rest.size() != static_cast<size_t>(info.vertex_count) * 3) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "texture holds offsets from rest: rest positions required");
    return r;
  }
  VertexCache c;
  c.vertex_count = info.vertex_count;
  if (!ReadTextures(path, info, c, d)) return r;
  for (size_t i = 0; i < c.positions.size(); ++i) {
    if (!std::isfinite(c.positions[i])) {
      d.Error(DiagCode::kCacheFormat, SourceLocation::File(path), "non-finite texel in frame " + std::to_string(i / (3ull * info.vertex_count)));
      return r;
    }
    if (info.offsets_from_rest) c.positions[i] += rest[i % rest.size()];
  }
  if (!info.times_s.empty()) {
    c.times_s = info.times_s;
  } else {
    for (uint32_t f = 0; f < info.frame_count; ++f) c.times_s.push_back(info.fps > 0 ? f / info.fps : f);
  }
  if (info_out) *info_out = info;
  r.value = std::move(c);
  return r;
}

}  // namespace mocap::formats
