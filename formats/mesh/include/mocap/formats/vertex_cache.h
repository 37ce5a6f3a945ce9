// SPDX-License-Identifier: MIT
// Per-frame vertex caches of an animated mesh with constant topology, and their file formats.
// Vertex order is the source mesh's vertex order in every format; positions are float32.
//
//  - PC2 (Point Cache 2, 3ds Max/Blender), little-endian: 32-byte header
//      char[12] "POINTCACHE2\0", int32 version = 1, int32 points, float32 start_frame,
//      float32 sample_rate (frames between samples), int32 samples
//    then samples x points x float32[3]. Written streaming (the sample count is patched in the
//    header on Close).
//  - MDD (LightWave), big-endian: int32 frames, int32 points, float32 times_s[frames], then
//    frames x points x float32[3]. Written streaming (the frame times are given up front).
//  - OBJ sequence: one Wavefront OBJ per frame with identical vertex order and faces. Frame
//    file names come from a pattern, see ObjSequenceFramePath. Coordinates are written with
//    the shortest decimal that reads back to the same float (exact round trip).
//  - VAT (vertex animation texture), OpenEXR: one RGB texel per vertex per frame, see
//    VatLayout; a JSON sidecar <stem>.json describes it; optional normals texture
//    <stem>_normals.exr.
// Readers treat files as hostile: every inconsistency is a Diagnostic (code kCacheFormat, with
// the byte offset for binary formats, line for OBJ), never a crash.
#pragma once

#include <cstdint>
#include <cstdio>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/skin/mesh.h"

namespace mocap::formats {

struct VertexCache {
  uint32_t vertex_count = 0;
  std::vector<double> times_s;   // one per frame (PC2: start_frame + i * sample_rate, / fps if known)
  std::vector<float> positions;  // frame-major: frame_count * vertex_count * 3
  std::vector<float> normals;    // empty, or like positions (OBJ with vn, VAT normals texture)
  // PC2 header values (kept for lossless rewriting).
  float start_frame = 0.f;
  float sample_rate = 1.f;

  size_t frame_count() const { return vertex_count ? positions.size() / (3 * static_cast<size_t>(vertex_count)) : 0; }
  std::span<const float> Frame(size_t f) const {
    const size_t n = 3 * static_cast<size_t>(vertex_count);
    return std::span<const float>(positions).subspan(f * n, n);
  }
};

struct CacheReadOptions {
  uint64_t max_bytes = 4ull << 30;   // file size limit (kLimitExceeded)
  uint64_t max_frames = 10'000'000;
  uint32_t max_vertices = 100'000'000;
  double fps = 0.0;                  // PC2 only: > 0 converts frames to seconds in times_s
};

// ---- PC2 ----------------------------------------------------------------------------------
class Pc2Writer {
 public:
  Pc2Writer() = default;
  Pc2Writer(const Pc2Writer&) = delete;
  Pc2Writer& operator=(const Pc2Writer&) = delete;
  ~Pc2Writer();
  bool Open(const std::string& path, uint32_t vertex_count, float start_frame, float sample_rate,
            Diagnostics& diagnostics);
  // positions: vertex_count * 3 floats.
  bool WriteFrame(std::span<const float> positions, Diagnostics& diagnostics);
  // Patches the sample count and closes; false (with a diagnostic) on I/O failure.
  bool Close(Diagnostics& diagnostics);
  uint32_t frames_written() const { return frames_; }

 private:
  std::FILE* file_ = nullptr;
  std::string path_;
  uint32_t vertex_count_ = 0;
  uint32_t frames_ = 0;
};

ParseResult<VertexCache> ParsePc2(std::string_view bytes, std::string_view file_name, const CacheReadOptions& options);
ParseResult<VertexCache> ReadPc2(const std::string& path, const CacheReadOptions& options);

// ---- MDD ----------------------------------------------------------------------------------
class MddWriter {
 public:
  MddWriter() = default;
  MddWriter(const MddWriter&) = delete;
  MddWriter& operator=(const MddWriter&) = delete;
  ~MddWriter();
  // times_s: the time of every frame that will be written (its size is the frame count).
  bool Open(const std::string& path, uint32_t vertex_count, std::span<const double> times_s, Diagnostics& diagnostics);
  bool WriteFrame(std::span<const float> positions, Diagnostics& diagnostics);
  // Error when fewer frames were written than announced.
  bool Close(Diagnostics& diagnostics);

 private:
  std::FILE* file_ = nullptr;
  std::string path_;
  uint32_t vertex_count_ = 0;
  uint32_t frames_expected_ = 0;
  uint32_t frames_ = 0;
};

ParseResult<VertexCache> ParseMdd(std::string_view bytes, std::string_view file_name, const CacheReadOptions& options);
ParseResult<VertexCache> ReadMdd(const std::string& path, const CacheReadOptions& options);

// ---- OBJ ----------------------------------------------------------------------------------
// A Wavefront OBJ as far as meshes go: positions, optional normals/uvs (per vertex, when the
// file's indices allow it), faces triangulated as fans, group/object names per triangle.
struct ObjMesh {
  skin::Mesh mesh;                       // positions in file order (vertex order preserved)
  std::vector<std::string> groups;       // distinct group names ("g"/"o"), first = "" (none)
  std::vector<uint32_t> triangle_group;  // per triangle, index into groups
  size_t polygon_count = 0;              // faces as written (before triangulation)
  bool normals_per_vertex = true;        // false: the file's vn indices differ per corner (dropped)
};
ParseResult<ObjMesh> ParseObj(std::string_view text, std::string_view file_name);
ParseResult<ObjMesh> ReadObj(const std::string& path, uint64_t max_bytes = 1ull << 30);

// Frame f's file name. `pattern`: a run of '#' is replaced by f zero-padded to the run's
// length ("walk_####.obj", frame 7 -> "walk_0007.obj"); a pattern without '#' gets "_####"
// inserted before its extension ("walk.obj" -> "walk_0007.obj"). Negative f: "-" then digits.
std::string ObjSequenceFramePath(const std::string& pattern, int64_t frame);

struct ObjSequenceOptions {
  bool write_normals = true;   // "vn" lines and f v//vn, when normals are given
  int64_t first_frame = 0;     // number of the first file
};

class ObjSequenceWriter {
 public:
  // `topology`: triangles (and optional uvs) written in every file.
  bool Open(const std::string& pattern, const skin::Mesh& topology, const ObjSequenceOptions& options,
            Diagnostics& diagnostics);
  // Writes the next frame's file. normals may be empty.
  bool WriteFrame(std::span<const float> positions, std::span<const float> normals, Diagnostics& diagnostics);
  int64_t frames_written() const { return frames_; }

 private:
  std::string pattern_;
  const skin::Mesh* topology_ = nullptr;
  ObjSequenceOptions options_;
  int64_t frames_ = 0;
};

// Reads frames first_frame, first_frame + 1, ... until a file is missing (at least one must
// exist). Every file must have the first file's vertex count; times_s = frame index / fps
// (fps <= 0: the frame index).
ParseResult<VertexCache> ReadObjSequence(const std::string& pattern, int64_t first_frame, double fps,
                                         const CacheReadOptions& options);

// ---- VAT (OpenEXR) ------------------------------------------------------------------------
// Layout: width = min(vertex_count, max_width); rows_per_frame = ceil(vertex_count / width);
// height = frame_count * rows_per_frame. Vertex v of frame f is the texel
// (x = v % width, y = f * rows_per_frame + v / width), scanline 0 at the top (EXR order);
// RGB = xyz, unused texels 0. Channel type half or float, ZIP-compressed (lossless).
struct VatOptions {
  bool half = false;                // half: 11-bit mantissa; float: exact
  bool offsets_from_rest = false;   // store p - rest instead of p
  bool write_normals = false;       // also <stem>_normals.exr (needs cache normals)
  uint32_t max_width = 4096;
  double fps = 30.0;                // written to the sidecar
};

struct VatInfo {
  uint32_t vertex_count = 0, frame_count = 0, width = 0, height = 0, rows_per_frame = 0;
  bool half = false, offsets_from_rest = false, has_normals = false;
  double fps = 0;
  std::vector<double> bounds_min, bounds_max;  // 3 each: of the stored values over all frames
  std::string positions_file, normals_file;    // file names relative to the sidecar
};

// Writes <path> (.exr), its sidecar (<stem>.json) and optionally the normals texture.
// `rest`: vertex_count * 3 floats, required when offsets_from_rest.
Diagnostics WriteVat(const std::string& path, const VertexCache& cache, std::span<const float> rest,
                     const VatOptions& options);
// Reads the texture and its sidecar back into positions (rest added when the texture holds
// offsets; `rest` is then required) and normals when present.
ParseResult<VertexCache> ReadVat(const std::string& path, std::span<const float> rest, VatInfo* info = nullptr,
                                 const CacheReadOptions& options = {});
// Sidecar path for a VAT texture path ("anim.exr" -> "anim.json").
std::string VatSidecarPath(const std::string& exr_path);

}  // namespace mocap::formats
