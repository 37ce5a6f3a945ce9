// SPDX-License-Identifier: MIT
// PC2 (little-endian) and MDD (big-endian) point caches: streaming writers and readers.
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <utility>

#include "mocap/base/atomic_output.h"
#include "mocap/base/file_io.h"
#include "mocap/formats/vertex_cache.h"

namespace mocap::formats {
namespace {

constexpr char kPc2Magic[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', '\0'};
constexpr size_t kPc2HeaderBytes = 32;

uint32_t Swap32(uint32_t v) {
  return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) | (v << 24);
}
// Bits of a 32-bit value in the given file byte order.
uint32_t ToOrder(uint32_t host, bool big_endian) {
  const bool host_big = std::endian::native == std::endian::big;
  return host_big == big_endian ? host : Swap32(host);
}
void Put32(std::string& out, uint32_t host, bool big_endian) {
  const uint32_t v = ToOrder(host, big_endian);
  char b[4];
  std::memcpy(b, &v, 4);
  out.append(b, 4);
}
void PutFloat(std::string& out, float f, bool big_endian) { Put32(out, std::bit_cast<uint32_t>(f), big_endian); }
uint32_t Get32(std::string_view bytes, size_t offset, bool big_endian) {
  uint32_t v;
  std::memcpy(&v, bytes.data() + offset, 4);
  return ToOrder(v, big_endian);
}
float GetFloat(std::string_view bytes, size_t offset, bool big_endian) {
  return std::bit_cast<float>(Get32(bytes, offset, big_endian));
}

// Encodes one frame; false (diagnostic) on wrong size or non-finite values.
bool EncodeFrame(std::span<const float> positions, uint32_t vertex_count, bool big_endian, const std::string& path,
                 std::string& out, Diagnostics& d) {
  if (positions.size() != 3 * static_cast<size_t>(vertex_count)) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path),
            "frame has " + std::to_string(positions.size()) + " floats, expected " + std::to_string(3ull * vertex_count));
    return false;
  }
  out.clear();
  out.reserve(positions.size() * 4);
  for (float x : positions) {
    if (!std::isfinite(x)) {
      d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "non-finite vertex position in frame");
      return false;
    }
    PutFloat(out, x, big_endian);
  }
  return true;
}

// Reads frames x points x 3 floats starting at `offset`, checking finiteness.
bool DecodePositions(std::string_view bytes, size_t offset, size_t count, bool big_endian, std::string_view file,
                     std::vector<float>& out, Diagnostics& d) {
  out.resize(count);
  for (size_t i = 0; i < count; ++i) {
    const float x = GetFloat(bytes, offset + 4 * i, big_endian);
    if (!std::isfinite(x)) {
      d.Error(DiagCode::kCacheFormat, SourceLocation::Byte(file, offset + 4 * i), "non-finite vertex coordinate");
      return false;
    }
    out[i] = x;
  }
  return true;
}

// Checks header counts against the actual size; `expected` = header + data bytes.
// Where a header keeps its two counts, for locating a count over the limits.
struct CountFields {
  uint64_t frames_offset, points_offset;
};

bool CheckSize(std::string_view bytes, std::string_view file, uint64_t header, uint64_t frames, uint64_t points,
               CountFields fields, const CacheReadOptions& options, uint64_t& expected, Diagnostics& d) {
  if (points > options.max_vertices) {
    d.Error(DiagCode::kLimitExceeded, SourceLocation::Byte(file, fields.points_offset),
            "header declares " + std::to_string(points) + " points (limit " + std::to_string(options.max_vertices) + ")");
    return false;
  }
  if (frames > options.max_frames) {
    d.Error(DiagCode::kLimitExceeded, SourceLocation::Byte(file, fields.frames_offset),
            "header declares " + std::to_string(frames) + " frames (limit " + std::to_string(options.max_frames) + ")");
    return false;
  }
  // points <= 1e8 and frames <= 1e7: the product fits in 64 bits.
  expected = header + frames * points * 12;
  if (bytes.size() < expected) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Byte(file, bytes.size()),
            "truncated: header announces " + std::to_string(frames) + " frames x " + std::to_string(points) +
                " points (" + std::to_string(expected) + " bytes), file has " + std::to_string(bytes.size()));
    return false;
  }
  if (bytes.size() > expected) {
    d.Warning(DiagCode::kCacheFormat, SourceLocation::Byte(file, expected),
              std::to_string(bytes.size() - expected) + " trailing bytes after the last frame ignored");
  }
  return true;
}

using CacheParser = ParseResult<VertexCache> (*)(std::string_view bytes, std::string_view file_name,
                                                const CacheReadOptions& options);

// Reads `path` under the byte limit and parses it with `parse`.
ParseResult<VertexCache> ReadCacheFile(CacheParser parse, const std::string& path, const CacheReadOptions& options) {
  ParseResult<VertexCache> r;
  auto bytes = ReadFileBytes(path, options.max_bytes, r.diagnostics);
  if (!bytes) return r;
  return parse(*bytes, path, options);
}

}  // namespace

namespace internal {

// The cache is one output of the command's transaction (or of its own): it reaches its final
// name only when committed, so a killed or failed run never leaves a truncated cache there.
struct CacheFile {
  OutputGroup group{/*make_current=*/false};
  OutputFile* output = nullptr;
};

void CacheFileCloser::operator()(CacheFile* file) const { delete file; }

}  // namespace internal

// ---- Streaming writers ----------------------------------------------------------------------
bool StreamingCacheWriter::Create(const std::string& path, uint32_t vertex_count, const std::string& header,
                                  Diagnostics& d) {
  path_ = path;
  vertex_count_ = vertex_count;
  frames_ = 0;
  file_.reset(new internal::CacheFile);
  file_->output = file_->group.transaction().Open(path, d);
  if (!file_->output || !file_->output->Write(header, d)) {
    file_.reset();
    return false;
  }
  return true;
}

bool StreamingCacheWriter::CheckOpen(const char* format, Diagnostics& d) const {
  if (file_) return true;
  d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path_), std::string(format) + " writer is not open");
  return false;
}

bool StreamingCacheWriter::AppendFrame(std::span<const float> positions, bool big_endian, Diagnostics& d) {
  std::string buf;
  if (!EncodeFrame(positions, vertex_count_, big_endian, path_, buf, d)) return false;
  if (!file_->output->Write(buf, d)) return false;
  ++frames_;
  return true;
}

bool StreamingCacheWriter::CloseFile(long patch_offset, const std::string& patch, Diagnostics& d) {
  const std::unique_ptr<internal::CacheFile, internal::CacheFileCloser> file = std::move(file_);
  OutputFile& output = *file->output;
  return (patch.empty() || output.WriteAt(static_cast<uint64_t>(patch_offset), patch, d)) && output.Finish(d) &&
         file->group.Commit(d);
}

void StreamingCacheWriter::AbandonFile() {
  if (!file_) return;
  file_->group.transaction().Drop(file_->output);
  file_.reset();
}

// ---- PC2 ----------------------------------------------------------------------------------
Pc2Writer::~Pc2Writer() {
  if (is_open()) {
    Diagnostics ignored;
    Close(ignored);
  }
}

bool Pc2Writer::Open(const std::string& path, uint32_t vertex_count, float start_frame, float sample_rate,
                     Diagnostics& d) {
  if (is_open()) Close(d);
  if (vertex_count > static_cast<uint32_t>(std::numeric_limits<int32_t>::max())) {
    d.Error(DiagCode::kLimitExceeded, SourceLocation::File(path), "too many vertices for PC2");
    return false;
  }
  std::string h(kPc2Magic, sizeof kPc2Magic);
  Put32(h, 1, false);
  Put32(h, vertex_count, false);
  PutFloat(h, start_frame, false);
  PutFloat(h, sample_rate, false);
  Put32(h, 0, false);  // sample count, patched by Close
  return Create(path, vertex_count, h, d);
}

bool Pc2Writer::WriteFrame(std::span<const float> positions, Diagnostics& d) {
  return CheckOpen("PC2", d) && AppendFrame(positions, false, d);
}

bool Pc2Writer::Close(Diagnostics& d) {
  if (!is_open()) return false;
  std::string count;
  Put32(count, frames_, false);
  return CloseFile(28, count, d);
}

ParseResult<VertexCache> ParsePc2(std::string_view bytes, std::string_view file, const CacheReadOptions& options) {
  ParseResult<VertexCache> r;
  auto& d = r.diagnostics;
  if (bytes.size() < kPc2HeaderBytes) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Byte(file, bytes.size()),
            "truncated PC2 header: " + std::to_string(bytes.size()) + " of 32 bytes");
    return r;
  }
  if (std::memcmp(bytes.data(), kPc2Magic, sizeof kPc2Magic) != 0) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Byte(file, 0), "not a PC2 file (missing \"POINTCACHE2\" signature)");
    return r;
  }
  const int32_t version = static_cast<int32_t>(Get32(bytes, 12, false));
  if (version != 1) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Byte(file, 12), "unsupported PC2 version " + std::to_string(version));
    return r;
  }
  const int32_t points = static_cast<int32_t>(Get32(bytes, 16, false));
  const float start = GetFloat(bytes, 20, false);
  const float rate = GetFloat(bytes, 24, false);
  const int32_t samples = static_cast<int32_t>(Get32(bytes, 28, false));
  if (points < 0) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Byte(file, 16), "negative point count " + std::to_string(points));
    return r;
  }
  if (!std::isfinite(start) || !std::isfinite(rate)) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Byte(file, std::isfinite(start) ? 24 : 20), "non-finite start frame or sample rate");
    return r;
  }
  if (samples < 0) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Byte(file, 28), "negative sample count " + std::to_string(samples));
    return r;
  }
  uint64_t expected = 0;
  if (!CheckSize(bytes, file, kPc2HeaderBytes, static_cast<uint64_t>(samples), static_cast<uint64_t>(points), {28, 16}, options,
                 expected, d)) {
    return r;
  }
  VertexCache c;
  c.vertex_count = static_cast<uint32_t>(points);
  c.start_frame = start;
  c.sample_rate = rate;
  if (!DecodePositions(bytes, kPc2HeaderBytes, 3ull * static_cast<uint64_t>(points) * static_cast<uint64_t>(samples),
                       false, file, c.positions, d)) {
    return r;
  }
  c.times_s.resize(static_cast<size_t>(samples));
  for (size_t i = 0; i < c.times_s.size(); ++i) {
    const double frame = static_cast<double>(start) + static_cast<double>(i) * static_cast<double>(rate);
    c.times_s[i] = options.fps > 0 ? frame / options.fps : frame;
  }
  r.value = std::move(c);
  return r;
}

ParseResult<VertexCache> ReadPc2(const std::string& path, const CacheReadOptions& options) {
  return ReadCacheFile(ParsePc2, path, options);
}

// ---- MDD ----------------------------------------------------------------------------------
MddWriter::~MddWriter() {
  if (is_open()) {
    Diagnostics ignored;
    Close(ignored);
  }
}

bool MddWriter::Open(const std::string& path, uint32_t vertex_count, std::span<const double> times_s, Diagnostics& d) {
  if (is_open()) Close(d);
  // Set before the limit check: later "not open" errors name this path.
  path_ = path;
  vertex_count_ = vertex_count;
  frames_ = 0;
  if (times_s.size() > static_cast<size_t>(std::numeric_limits<int32_t>::max()) ||
      vertex_count > static_cast<uint32_t>(std::numeric_limits<int32_t>::max())) {
    d.Error(DiagCode::kLimitExceeded, SourceLocation::File(path), "too many frames or vertices for MDD");
    return false;
  }
  frames_expected_ = static_cast<uint32_t>(times_s.size());
  std::string h;
  Put32(h, frames_expected_, true);
  Put32(h, vertex_count, true);
  for (double t : times_s) PutFloat(h, static_cast<float>(t), true);
  return Create(path, vertex_count, h, d);
}

bool MddWriter::WriteFrame(std::span<const float> positions, Diagnostics& d) {
  if (!CheckOpen("MDD", d)) return false;
  if (frames_ >= frames_expected_) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path_), "more frames than announced in the MDD header");
    return false;
  }
  return AppendFrame(positions, true, d);
}

bool MddWriter::Close(Diagnostics& d) {
  if (!is_open()) return false;
  if (frames_ != frames_expected_) {
    // A header announcing frames that are not there would mislead every reader: not written.
    AbandonFile();
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path_),
            "wrote " + std::to_string(frames_) + " of " + std::to_string(frames_expected_) + " announced frames");
    return false;
  }
  return CloseFile(0, {}, d);
}

ParseResult<VertexCache> ParseMdd(std::string_view bytes, std::string_view file, const CacheReadOptions& options) {
  ParseResult<VertexCache> r;
  auto& d = r.diagnostics;
  if (bytes.size() < 8) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Byte(file, bytes.size()), "truncated MDD header: " + std::to_string(bytes.size()) + " of 8 bytes");
    return r;
  }
  const int32_t frames = static_cast<int32_t>(Get32(bytes, 0, true));
  const int32_t points = static_cast<int32_t>(Get32(bytes, 4, true));
  if (frames < 0) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Byte(file, 0), "negative frame count " + std::to_string(frames));
    return r;
  }
  if (points < 0) {
    d.Error(DiagCode::kCacheFormat, SourceLocation::Byte(file, 4), "negative point count " + std::to_string(points));
    return r;
  }
  if (static_cast<uint64_t>(frames) > options.max_frames) {
    d.Error(DiagCode::kLimitExceeded, SourceLocation::Byte(file, 0), std::to_string(frames) + " frames exceed the limit");
    return r;
  }
  const uint64_t header = 8 + 4ull * static_cast<uint64_t>(frames);
  uint64_t expected = 0;
  if (!CheckSize(bytes, file, header, static_cast<uint64_t>(frames), static_cast<uint64_t>(points), {0, 4}, options, expected, d)) {
    return r;
  }
  VertexCache c;
  c.vertex_count = static_cast<uint32_t>(points);
  c.times_s.resize(static_cast<size_t>(frames));
  for (size_t i = 0; i < c.times_s.size(); ++i) {
    const float t = GetFloat(bytes, 8 + 4 * i, true);
    if (!std::isfinite(t)) {
      d.Error(DiagCode::kCacheFormat, SourceLocation::Byte(file, 8 + 4 * i), "non-finite frame time");
      return r;
    }
    c.times_s[i] = t;
  }
  if (!DecodePositions(bytes, static_cast<size_t>(header),
                       3ull * static_cast<uint64_t>(points) * static_cast<uint64_t>(frames), true, file, c.positions, d)) {
    return r;
  }
  r.value = std::move(c);
  return r;
}

ParseResult<VertexCache> ReadMdd(const std::string& path, const CacheReadOptions& options) {
  return ReadCacheFile(ParseMdd, path, options);
}

}  // namespace mocap::formats
