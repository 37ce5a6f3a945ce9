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

// One texture being written through the module; closed (the file finished) on destruction.
struct VatTexture {
  const ExrPluginTable* exr = nullptr;
  void* image = nullptr;
  VatTexture() = default;
  VatTexture(const VatTexture&) = delete;
  VatTexture& operator=(const VatTexture&) = delete;
  ~VatTexture() { Close(); }
  void Close() {
    if (image) exr->close_rgb(image);
    image = nullptr;
  }
};

struct VatWriter::State {
  OutputGroup outputs{/*make_current=*/false};  // declared first: the textures close before it aborts
  std::string path, normals_name;
  VatOptions options;
  uint32_t vertex_count = 0;
  size_t frame_count = 0, frames_written = 0;
  Layout layout;
  std::vector<double> times_s;
  std::vector<float> rest;
  std::vector<double> lo = std::vector<double>(3, std::numeric_limits<double>::infinity());
  std::vector<double> hi = std::vector<double>(3, -std::numeric_limits<double>::infinity());
  VatTexture positions, normals;
  std::vector<float> rows;  // one frame's texels: its vertices in order, the unused texels 0
};

VatWriter::VatWriter() = default;
VatWriter::~VatWriter() = default;

namespace {

// Stages `path` in `outputs` and starts its texture; false with a diagnostic.
bool StartTexture(const ExrPluginTable& exr, OutputGroup& outputs, const std::string& path, const Layout& l, bool half,
                  VatTexture& texture, Diagnostics& d) {
  const std::optional<std::string> staged = outputs.transaction().StagePath(path, d);
  if (!staged) return false;
  texture.exr = &exr;
  if (const std::string e = exr.open_rgb(*staged, l.width, l.height, half, &texture.image); !e.empty()) {
    d.Error(DiagCode::kIo, SourceLocation::File(path), e);
    return false;
  }
  return true;
}

// `row_count` rows of `width` texels to `texture`: `values` (a frame's vertex_count * 3 floats),
// then zeros.
bool WriteRows(VatTexture& texture, std::span<const float> values, uint32_t width, uint32_t row_count,
               std::vector<float>& rows, const std::string& path, Diagnostics& d) {
  rows.assign(static_cast<size_t>(width) * row_count * 3, 0.f);
  std::copy(values.begin(), values.end(), rows.begin());
  if (const std::string e = texture.exr->write_rows(texture.image, rows, row_count); !e.empty()) {
    d.Error(DiagCode::kIo, SourceLocation::File(path), e);
    return false;
  }
  return true;
}

}  // namespace

bool VatWriter::Open(const std::string& path, uint32_t vertex_count, size_t frame_count, std::span<const double> times_s,
                     std::span<const float> rest, const VatOptions& options, Diagnostics& d) {
  state_.reset();
  if (frame_count > std::numeric_limits<int32_t>::max()) {
    d.Error(DiagCode::kLimitExceeded, SourceLocation::File(path), "too many frames for a texture");
    return false;
  }
  if (options.offsets_from_rest && rest.size() != static_cast<size_t>(vertex_count) * 3) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "offsets from rest need the rest positions of every vertex");
    return false;
  }
  const Layout l = MakeLayout(vertex_count, static_cast<uint32_t>(frame_count), options.max_width);
  if (static_cast<uint64_t>(l.rows_per_frame) * frame_count > static_cast<uint64_t>(std::numeric_limits<int32_t>::max())) {
    d.Error(DiagCode::kLimitExceeded, SourceLocation::File(path), "texture too tall");
    return false;
  }
  const ExrPluginTable* exr = Exr(path, d);
  if (!exr) return false;
  auto s = std::make_unique<State>();
  s->path = path;
  s->normals_name = options.write_normals ? SiblingName(path, "_normals", ".exr") : "";
  s->options = options;
  s->vertex_count = vertex_count;
  s->frame_count = frame_count;
  s->layout = l;
  s->times_s.assign(times_s.begin(), times_s.end());
  if (options.offsets_from_rest) s->rest.assign(rest.begin(), rest.end());
  // OpenEXR writes by name: it gets temporaries, which appear with the sidecar (written last,
  // the manifest of the set) when committed.
  if (!StartTexture(*exr, s->outputs, path, l, options.half, s->positions, d)) return false;
  if (options.write_normals) {
    const std::string np = (std::filesystem::path(path).parent_path() / s->normals_name).string();
    if (!StartTexture(*exr, s->outputs, np, l, options.half, s->normals, d)) return false;
  }
  state_ = std::move(s);
  return true;
}

bool VatWriter::WriteFrame(std::span<const float> positions, std::span<const float> normals, Diagnostics& d) {
  if (!state_) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(""), "VAT writer is not open");
    return false;
  }
  State& s = *state_;
  const size_t n = static_cast<size_t>(s.vertex_count) * 3;
  if (s.frames_written == s.frame_count || positions.size() != n || (s.options.write_normals && normals.size() != n)) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(s.path),
            s.frames_written == s.frame_count ? "more frames than announced" : "frame has the wrong number of floats");
    return false;
  }
  std::vector<float> offsets;
  if (s.options.offsets_from_rest) {
    offsets.assign(positions.begin(), positions.end());
    for (size_t i = 0; i < n; ++i) offsets[i] -= s.rest[i];
    positions = offsets;
  }
  for (size_t i = 0; i < n; ++i) {
    s.lo[i % 3] = std::min(s.lo[i % 3], static_cast<double>(positions[i]));
    s.hi[i % 3] = std::max(s.hi[i % 3], static_cast<double>(positions[i]));
  }
  const Layout& l = s.layout;
  if (!WriteRows(s.positions, positions, l.width, l.rows_per_frame, s.rows, s.path, d)) return false;
  if (s.options.write_normals && !WriteRows(s.normals, normals, l.width, l.rows_per_frame, s.rows, s.path, d)) return false;
  ++s.frames_written;
  return true;
}

bool VatWriter::Close(Diagnostics& d) {
  if (!state_) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(""), "VAT writer is not open");
    return false;
  }
  const std::unique_ptr<State> state = std::move(state_);
  State& s = *state;
  if (s.frames_written != s.frame_count) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(s.path),
            "wrote " + std::to_string(s.frames_written) + " frames, announced " + std::to_string(s.frame_count));
    return false;
  }
  const Layout& l = s.layout;
  if (s.frame_count == 0) {
    // No frames: one row of unused texels (the smallest image OpenEXR writes).
    if (!WriteRows(s.positions, {}, l.width, l.height, s.rows, s.path, d)) return false;
    if (s.options.write_normals && !WriteRows(s.normals, {}, l.width, l.height, s.rows, s.path, d)) return false;
    s.lo = s.hi = {0, 0, 0};
  }
  s.positions.Close();
  s.normals.Close();
  nlohmann::json j;
  j["format"] = kVatFormatName;
  j["version"] = 1;
  j["vertex_count"] = s.vertex_count;
  j["frame_count"] = s.frame_count;
  j["fps"] = s.options.fps;
  j["width"] = l.width;
  j["height"] = l.height;
  j["rows_per_frame"] = l.rows_per_frame;
  j["layout"] = "texel (x = v % width, y = frame * rows_per_frame + v / width), scanline 0 at the top; RGB = xyz";
  j["content"] = s.options.offsets_from_rest ? "offset_from_rest" : "absolute";
  j["pixel_type"] = s.options.half ? "half" : "float";
  j["bounds_min"] = s.lo;
  j["bounds_max"] = s.hi;
  j["positions_texture"] = std::filesystem::path(s.path).filename().string();
  j["normals_texture"] = s.options.write_normals ? nlohmann::json(s.normals_name) : nlohmann::json(nullptr);
  j["times_s"] = s.times_s;
  OutputFile* sidecar = s.outputs.transaction().Open(VatSidecarPath(s.path), d);
  return sidecar && sidecar->Write(j.dump(2) + "\n", d) && s.outputs.Commit(d);
}

Diagnostics WriteVat(const std::string& path, const VertexCache& cache, std::span<const float> rest,
                     const VatOptions& options) {
  Diagnostics d;
  const size_t n = static_cast<size_t>(cache.vertex_count) * 3;
  const size_t frames = cache.frame_count();
  if (cache.positions.size() != frames * n) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "inconsistent vertex cache");
    return d;
  }
  if (options.write_normals && cache.normals.size() != cache.positions.size()) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "normals texture requested but the cache has no normals");
    return d;
  }
  VatWriter writer;
  if (!writer.Open(path, cache.vertex_count, frames, cache.times_s, rest, options, d)) return d;
  const std::span<const float> normals = options.write_normals ? std::span<const float>(cache.normals) : std::span<const float>();
  for (size_t f = 0; f < frames; ++f) {
    if (!writer.WriteFrame(cache.Frame(f), normals.empty() ? normals : normals.subspan(f * n, n), d)) return d;
  }
  writer.Close(d);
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
