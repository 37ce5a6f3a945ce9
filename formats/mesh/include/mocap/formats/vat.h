// SPDX-License-Identifier: MIT
// VAT (vertex animation texture), OpenEXR: one RGB texel per vertex per frame, see VatOptions
// for the layout; a JSON sidecar <stem>.json describes it; optional normals texture
// <stem>_normals.exr. Part of mocap::mesh only when built with MOCAP_WITH_OPENEXR (which
// defines MOCAP_HAVE_OPENEXR).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/formats/vertex_cache.h"

namespace mocap::formats {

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
  std::vector<double> times_s;                 // per frame when the sidecar lists them, else empty (f / fps)
  std::string positions_file, normals_file;    // file names relative to the sidecar
};

// Writes a VAT frame by frame: each frame's rows go to OpenEXR as they come (the texture's
// height follows from the frame count, known at Open), the sidecar's bounds are accumulated, and
// Close writes the sidecar and commits the set. The memory is that of one frame whatever the
// frame count. The textures and the sidecar are outputs of the current OutputTransaction
// (mocap/base/atomic_output.h), or of the writer's own that Close commits; a writer destroyed
// before Close removes its temporaries and leaves any previous files as they were.
class VatWriter {
 public:
  VatWriter();
  ~VatWriter();
  VatWriter(const VatWriter&) = delete;
  VatWriter& operator=(const VatWriter&) = delete;

  // frame_count: the frames that will be written; times_s: the sidecar's frame times, as given
  // (VertexCache::times_s). `rest`: vertex_count * 3 floats, required when
  // options.offsets_from_rest.
  bool Open(const std::string& path, uint32_t vertex_count, size_t frame_count, std::span<const double> times_s,
            std::span<const float> rest, const VatOptions& options, Diagnostics& diagnostics);
  // positions: vertex_count * 3 floats; normals the same when options.write_normals, else empty.
  bool WriteFrame(std::span<const float> positions, std::span<const float> normals, Diagnostics& diagnostics);
  // Error when fewer frames were written than announced.
  bool Close(Diagnostics& diagnostics);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Writes <path> (.exr), its sidecar (<stem>.json) and optionally the normals texture, through
// VatWriter. `rest`: vertex_count * 3 floats, required when offsets_from_rest.
Diagnostics WriteVat(const std::string& path, const VertexCache& cache, std::span<const float> rest,
                     const VatOptions& options);
// Reads the texture and its sidecar back into positions (rest added when the texture holds
// offsets; `rest` is then required) and normals when present.
ParseResult<VertexCache> ReadVat(const std::string& path, std::span<const float> rest, VatInfo* info = nullptr,
                                 const CacheReadOptions& options = {});
// The sidecar's text into `info` (all but positions_file): every member checked for its type and
// range, errors located at its JSON pointer in `sidecar_name` (a syntax error at its byte).
bool ParseVatSidecar(std::string_view text, const std::string& sidecar_name, const CacheReadOptions& options, VatInfo& info,
                     Diagnostics& diagnostics);
// Sidecar path for a VAT texture path ("anim.exr" -> "anim.json").
std::string VatSidecarPath(const std::string& exr_path);

}  // namespace mocap::formats
