// SPDX-License-Identifier: MIT
// PC2 (little-endian) and MDD (big-endian) point caches: streaming writers and readers.
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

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

SourceLocation At(std::string_view file, uint64_t offset) {
  SourceLocation w;
  w.file = std::string(file);
  w.byte_offset = offset;
  w.has_byte_offset = true;
  return w;
}
SourceLocation FileLoc(const std::string& path) {
  SourceLocation w;
  w.file = path;
  return w;
}

bool WriteAll(std::FILE* f, const std::string& bytes) {
  return std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
}

// Encodes one frame; false (diagnostic) on wrong size or non-finite values.
bool EncodeFrame(std::span<const float> positions, uint32_t vertex_count, bool big_endian, const std::string& path,
                 std::string& out, Diagnostics& d) {
  if (positions.size() != 3 * static_cast<size_t>(vertex_count)) {
    d.Error(DiagCode::kInvalidArgument, FileLoc(path),
            "frame has " + std::to_string(positions.size()) + " floats, expected " + std::to_string(3ull * vertex_count));
    return false;
  }
  out.clear();
  out.reserve(positions.size() * 4);
  for (float x : positions) {
    if (!std::isfinite(x)) {
      d.Error(DiagCode::kInvalidArgument, FileLoc(path), "non-finite vertex position in frame");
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
      d.Error(DiagCode::kCacheFormat, At(file, offset + 4 * i), "non-finite vertex coordinate");
      return false;
    }
    out[i] = x;
  }
  return true;
}

// Checks header counts against the actual size; `expected` = header + data bytes.
bool CheckSize(std::string_view bytes, std::string_view file, uint64_t header, uint64_t frames, uint64_t points,
               const CacheReadOptions& options, uint64_t& expected, Diagnostics& d) {
  if (points > options.max_vertices || frames > options.max_frames) {
    d.Error(DiagCode::kLimitExceeded, At(file, 0),
            std::to_string(frames) + " frames x " + std::to_string(points) + " points exceed the limits");
    return false;
  }
  // points <= 1e8 and frames <= 1e7: the product fits in 64 bits.
  expected = header + frames * points * 12;
  if (bytes.size() < expected) {
    d.Error(DiagCode::kCacheFormat, At(file, bytes.size()),
            "truncated: header announces " + std::to_string(frames) + " frames x " + std::to_string(points) +
                " points (" + std::to_string(expected) + " bytes), file has " + std::to_string(bytes.size()));
    return false;
  }
  if (bytes.size() > expected) {
    d.Warning(DiagCode::kCacheFormat, At(file, expected),
              std::to_string(bytes.size() - expected) + " trailing bytes after the last frame ignored");
  }
  return true;
}

}  // namespace

// ---- PC2 ----------------------------------------------------------------------------------
Pc2Writer::~Pc2Writer() {
  if (file_) {
    Diagnostics ignored;
    Close(ignored);
  }
}

bool Pc2Writer::Open(const std::string& path, uint32_t vertex_count, float start_frame, float sample_rate,
                     Diagnostics& d) {
  if (file_) Close(d);
  if (vertex_count > static_cast<uint32_t>(std::numeric_limits<int32_t>::max())) {
    d.Error(DiagCode::kLimitExceeded, FileLoc(path), "too many vertices for PC2");
    return false;
  }
  path_ = path;
  vertex_count_ = vertex_count;
  frames_ = 0;
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) {
    d.Error(DiagCode::kIo, FileLoc(path), "cannot create file");
    return false;
  }
  std::string h(kPc2Magic, sizeof kPc2Magic);
  Put32(h, 1, false);
  Put32(h, vertex_count, false);
  PutFloat(h, start_frame, false);
  PutFloat(h, sample_rate, false);
  Put32(h, 0, false);  // sample count, patched by Close
  if (!WriteAll(file_, h)) {
    d.Error(DiagCode::kIo, FileLoc(path), "write failed");
    return false;
  }
  return true;
}

bool Pc2Writer::WriteFrame(std::span<const float> positions, Diagnostics& d) {
  if (!file_) {
    d.Error(DiagCode::kInvalidArgument, FileLoc(path_), "PC2 writer is not open");
    return false;
  }
  std::string buf;
  if (!EncodeFrame(positions, vertex_count_, false, path_, buf, d)) return false;
  if (!WriteAll(file_, buf)) {
    d.Error(DiagCode::kIo, FileLoc(path_), "write failed");
    return false;
  }
  ++frames_;
  return true;
}

bool Pc2Writer::Close(Diagnostics& d) {
  if (!file_) return false;
  std::string count;
  Put32(count, frames_, false);
  bool ok = std::fseek(file_, 28, SEEK_SET) == 0 && WriteAll(file_, count);
  ok = std::fclose(file_) == 0 && ok;
  file_ = nullptr;
  if (!ok) d.Error(DiagCode::kIo, FileLoc(path_), "write failed");
  return ok;
}

ParseResult<VertexCache> ParsePc2(std::string_view bytes, std::string_view file, const CacheReadOptions& options) {
  ParseResult<VertexCache> r;
  auto& d = r.diagnostics;
  if (bytes.size() < kPc2HeaderBytes) {
    d.Error(DiagCode::kCacheFormat, At(file, bytes.size()),
            "truncated PC2 header: " + std::to_string(bytes.size()) + " of 32 bytes");
    return r;
  }
  if (std::memcmp(bytes.data(), kPc2Magic, sizeof kPc2Magic) != 0) {
    d.Error(DiagCode::kCacheFormat, At(file, 0), "not a PC2 file (missing \"POINTCACHE2\" signature)");
    return r;
  }
  const int32_t version = static_cast<int32_t>(Get32(bytes, 12, false));
  if (version != 1) {
    d.Error(DiagCode::kCacheFormat, At(file, 12), "unsupported PC2 version " + std::to_string(version));
    return r;
  }
  const int32_t points = static_cast<int32_t>(Get32(bytes, 16, false));
  const float start = GetFloat(bytes, 20, false);
  const float rate = GetFloat(bytes, 24, false);
  const int32_t samples = static_cast<int32_t>(Get32(bytes, 28, false));
  if (points < 0) {
    d.Error(DiagCode::kCacheFormat, At(file, 16), "negative point count " + std::to_string(points));
    return r;
  }
  if (!std::isfinite(start) || !std::isfinite(rate)) {
    d.Error(DiagCode::kCacheFormat, At(file, std::isfinite(start) ? 24 : 20), "non-finite start frame or sample rate");
    return r;
  }
  if (samples < 0) {
    d.Error(DiagCode::kCacheFormat, At(file, 28), "negative sample count " + std::to_string(samples));
    return r;
  }
  uint64_t expected = 0;
  if (!CheckSize(bytes, file, kPc2HeaderBytes, static_cast<uint64_t>(samples), static_cast<uint64_t>(points), options,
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
  ParseResult<VertexCache> r;
  auto bytes = ReadFileBytes(path, options.max_bytes, r.diagnostics);
  if (!bytes) return r;
  return ParsePc2(*bytes, path, options);
}

// ---- MDD ----------------------------------------------------------------------------------
MddWriter::~MddWriter() {
  if (file_) {
    Diagnostics ignored;
    Close(ignored);
  }
}

bool MddWriter::Open(const std::string& path, uint32_t vertex_count, std::span<const double> times_s, Diagnostics& d) {
  if (file_) Close(d);
  path_ = path;
  vertex_count_ = vertex_count;
  frames_ = 0;
  if (times_s.size() > static_cast<size_t>(std::numeric_limits<int32_t>::max()) ||
      vertex_count > static_cast<uint32_t>(std::numeric_limits<int32_t>::max())) {
    d.Error(DiagCode::kLimitExceeded, FileLoc(path), "too many frames or vertices for MDD");
    return false;
  }
  frames_expected_ = static_cast<uint32_t>(times_s.size());
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) {
    d.Error(DiagCode::kIo, FileLoc(path), "cannot create file");
    return false;
  }
  std::string h;
  Put32(h, frames_expected_, true);
  Put32(h, vertex_count, true);
  for (double t : times_s) PutFloat(h, static_cast<float>(t), true);
  if (!WriteAll(file_, h)) {
    d.Error(DiagCode::kIo, FileLoc(path), "write failed");
    return false;
  }
  return true;
}

bool MddWriter::WriteFrame(std::span<const float> positions, Diagnostics& d) {
  if (!file_) {
    d.Error(DiagCode::kInvalidArgument, FileLoc(path_), "MDD writer is not open");
    return false;
  }
  if (frames_ >= frames_expected_) {
    d.Error(DiagCode::kInvalidArgument, FileLoc(path_), "more frames than announced in the MDD header");
    return false;
  }
  std::string buf;
  if (!EncodeFrame(positions, vertex_count_, true, path_, buf, d)) return false;
  if (!WriteAll(file_, buf)) {
    d.Error(DiagCode::kIo, FileLoc(path_), "write failed");
    return false;
  }
  ++frames_;
  return true;
}

bool MddWriter::Close(Diagnostics& d) {
  if (!file_) return false;
  bool ok = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok) d.Error(DiagCode::kIo, FileLoc(path_), "write failed");
  if (frames_ != frames_expected_) {
    d.Error(DiagCode::kInvalidArgument, FileLoc(path_),
            "wrote " + std::to_string(frames_) + " of " + std::to_string(frames_expected_) + " announced frames");
    ok = false;
  }
  return ok;
}

ParseResult<VertexCache> ParseMdd(std::string_view bytes, std::string_view file, const CacheReadOptions& options) {
  ParseResult<VertexCache> r;
  auto& d = r.diagnostics;
  if (bytes.size() < 8) {
    d.Error(DiagCode::kCacheFormat, At(file, bytes.size()), "truncated MDD header: " + std::to_string(bytes.size()) + " of 8 bytes");
    return r;
  }
  const int32_t frames = static_cast<int32_t>(Get32(bytes, 0, true));
  const int32_t points = static_cast<int32_t>(Get32(bytes, 4, true));
  if (frames < 0) {
    d.Error(DiagCode::kCacheFormat, At(file, 0), "negative frame count " + std::to_string(frames));
    return r;
  }
  if (points < 0) {
    d.Error(DiagCode::kCacheFormat, At(file, 4), "negative point count " + std::to_string(points));
    return r;
  }
  if (static_cast<uint64_t>(frames) > options.max_frames) {
    d.Error(DiagCode::kLimitExceeded, At(file, 0), std::to_string(frames) + " frames exceed the limit");
    return r;
  }
  const uint64_t header = 8 + 4ull * static_cast<uint64_t>(frames);
  uint64_t expected = 0;
  if (!CheckSize(bytes, file, header, static_cast<uint64_t>(frames), static_cast<uint64_t>(points), options, expected, d)) {
    return r;
  }
  VertexCache c;
  c.vertex_count = static_cast<uint32_t>(points);
  c.times_s.resize(static_cast<size_t>(frames));
  for (size_t i = 0; i < c.times_s.size(); ++i) {
    const float t = GetFloat(bytes, 8 + 4 * i, true);
    if (!std::isfinite(t)) {
      d.Error(DiagCode::kCacheFormat, At(file, 8 + 4 * i), "non-finite frame time");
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
  ParseResult<VertexCache> r;
  auto bytes = ReadFileBytes(path, options.max_bytes, r.diagnostics);
  if (!bytes) return r;
  return ParseMdd(*bytes, path, options);
}

}  // namespace mocap::formats
