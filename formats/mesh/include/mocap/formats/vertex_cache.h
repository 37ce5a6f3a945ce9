// SPDX-License-Identifier: MIT
// Per-frame vertex caches of an animated mesh with constant topology, and their file formats.
// Vertex order is the source mesh's vertex order in every format; positions are float32.
//
//  - PC2 (Point Cache 2, 3ds Max/Blender), little-endian: 32-byte header
//      char[12] "POINTCACHE2\0", int32 version = 1, int32 points, float32 start_frame,
//      float32 sample_rate (frames between samples), int32 samples
//    then samples x points x float32[3]. Written streaming (the sample count is patched in the
//    header on Close).
//  Both streaming writers write to a temporary that replaces the final file only when
//  committed (see StreamingCacheWriter::Create): a killed run leaves the previous cache.
//  - MDD (LightWave), big-endian: int32 frames, int32 points, float32 times_s[frames], then
//    frames x points x float32[3]. Written streaming (the frame times are given up front).
//  - OBJ sequence: one Wavefront OBJ per frame with identical vertex order and faces. Frame
//    file names come from a pattern, see ObjSequenceFramePath. Coordinates are written with
//    the shortest decimal that reads back to the same float (exact round trip).
//  - VAT (vertex animation texture), OpenEXR: see mocap/formats/vat.h.
// Readers treat files as hostile: every inconsistency is a Diagnostic (code kCacheFormat, with
// the byte offset for binary formats, line for OBJ), never a crash.
#pragma once

#include <cstdint>
#include <memory>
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

namespace internal {
struct CacheFile;  // the output stream of a streaming writer, defined with the writers
struct CacheFileCloser {
  void operator()(CacheFile* file) const;
};
}  // namespace internal

// What the PC2 and MDD writers share: one output file (so no copies) and the frames written.
class StreamingCacheWriter {
 public:
  StreamingCacheWriter(const StreamingCacheWriter&) = delete;
  StreamingCacheWriter& operator=(const StreamingCacheWriter&) = delete;

 protected:
  StreamingCacheWriter() = default;
  ~StreamingCacheWriter() = default;
  // Starts `path` as an output of the current OutputTransaction (mocap/base/atomic_output.h),
  // or of its own that CloseFile commits, and writes `header`; resets the frame count. The
  // cache reaches its final name only on that commit. False with a diagnostic.
  bool Create(const std::string& path, uint32_t vertex_count, const std::string& header, Diagnostics& diagnostics);
  // False with a diagnostic naming the format when no file is open.
  bool CheckOpen(const char* format, Diagnostics& diagnostics) const;
  // Appends one frame of vertex_count * 3 floats in the byte order of the format.
  bool AppendFrame(std::span<const float> positions, bool big_endian, Diagnostics& diagnostics);
  // Overwrites `patch` at byte `patch_offset` when not empty, then closes. False (with a
  // diagnostic) on I/O failure.
  bool CloseFile(long patch_offset, const std::string& patch, Diagnostics& diagnostics);
  // Closes and removes the unfinished output; a previous file at the path stays as it was.
  void AbandonFile();
  bool is_open() const { return file_ != nullptr; }

  std::unique_ptr<internal::CacheFile, internal::CacheFileCloser> file_;
  std::string path_;
  uint32_t vertex_count_ = 0;
  uint32_t frames_ = 0;
};

// ---- PC2 ----------------------------------------------------------------------------------
class Pc2Writer : public StreamingCacheWriter {
 public:
  Pc2Writer() = default;
  ~Pc2Writer();
  bool Open(const std::string& path, uint32_t vertex_count, float start_frame, float sample_rate,
            Diagnostics& diagnostics);
  // positions: vertex_count * 3 floats.
  bool WriteFrame(std::span<const float> positions, Diagnostics& diagnostics);
  // Patches the sample count and closes; false (with a diagnostic) on I/O failure.
  bool Close(Diagnostics& diagnostics);
  uint32_t frames_written() const { return frames_; }
};

ParseResult<VertexCache> ParsePc2(std::string_view bytes, std::string_view file_name, const CacheReadOptions& options);
ParseResult<VertexCache> ReadPc2(const std::string& path, const CacheReadOptions& options);

// ---- MDD ----------------------------------------------------------------------------------
class MddWriter : public StreamingCacheWriter {
 public:
  MddWriter() = default;
  ~MddWriter();
  // times_s: the time of every frame that will be written (its size is the frame count).
  bool Open(const std::string& path, uint32_t vertex_count, std::span<const double> times_s, Diagnostics& diagnostics);
  bool WriteFrame(std::span<const float> positions, Diagnostics& diagnostics);
  // Error when fewer frames were written than announced.
  bool Close(Diagnostics& diagnostics);

 private:
  uint32_t frames_expected_ = 0;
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
  std::vector<uint32_t> triangle_line;   // per triangle, the 1-based line of its face
  size_t polygon_count = 0;              // faces as written (before triangulation)
  bool normals_per_vertex = true;        // false: the file's vn indices differ per corner (dropped)
  // #triangles x 3 x 2: the uv of each triangle corner, when the file's vt indices differ between
  // the corners of a vertex (texture seams; mesh.uvs is then empty) and every corner has one.
  std::vector<float> corner_uvs;
};
// A face with more corners than this is refused (kLimitExceeded at its first corner past the
// limit): a fan over 10^6 corners is an attack or a broken exporter, not a polygon.
inline constexpr size_t kMaxObjFaceCorners = 65536;
ParseResult<ObjMesh> ParseObj(std::string_view text, std::string_view file_name);
ParseResult<ObjMesh> ReadObj(const std::string& path, uint64_t max_bytes = 1ull << 30);

// Writes `mesh` as one OBJ file: positions, uvs and normals when present, triangles, vertex
// order kept (all-or-nothing, like every writer).
bool WriteObj(const std::string& path, const skin::Mesh& mesh, Diagnostics& diagnostics);
// The same with a uv per triangle corner (#F x 3 x 2, ObjMesh::corner_uvs) instead of mesh.uvs:
// each distinct (u, v) written once, the faces' v/t per corner.
bool WriteObj(const std::string& path, const skin::Mesh& mesh, std::span<const float> corner_uvs, Diagnostics& diagnostics);
// The "vt" lines that overload writes for `corner_uvs`: its distinct (u, v) pairs, bit for bit.
size_t DistinctCornerUvCount(std::span<const float> corner_uvs);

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

// Frames of one topology (#V x 3 floats each) to `path` by its extension: .obj (one frame: one
// OBJ file; more: an OBJ sequence, positions only), .pc2 (its header: start frame `first_frame`,
// one frame per sample) or .mdd (`times_s`, one per frame). False with an error otherwise.
bool WriteVertexFrames(const std::string& path, const skin::Mesh& topology, std::span<const std::vector<float>> frames,
                       std::span<const double> times_s, float first_frame, Diagnostics& diagnostics);

// Reads frames first_frame, first_frame + 1, ... until a file is missing (at least one must
// exist). Every file must have the first file's vertex count; times_s = frame index / fps
// (fps <= 0: the frame index).
ParseResult<VertexCache> ReadObjSequence(const std::string& pattern, int64_t first_frame, double fps,
                                         const CacheReadOptions& options);

}  // namespace mocap::formats
