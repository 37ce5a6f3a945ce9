// SPDX-License-Identifier: MIT
// Wavefront OBJ mesh reader, OBJ-sequence writer and reader.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <unordered_map>
#include <unordered_set>

#include "mocap/base/number_text.h"
#include "mocap/base/file_io.h"
#include "mocap/formats/vertex_cache.h"

namespace mocap::formats {
namespace {

SourceLocation LineLoc(std::string_view file, uint32_t line, uint32_t column = 1) {
  return SourceLocation::Text(file, line, column);
}
bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Splits a line (without comment) into whitespace-separated tokens.
void Tokens(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    const size_t b = i;
    while (i < line.size() && !IsSpace(line[i])) ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
}

bool ParseFloat(std::string_view s, float& out) {
  const std::optional<float> value = ParseDecimalFloat(s);
  if (!value || !std::isfinite(*value)) return false;
  out = *value;
  return true;
}

// Resolves an OBJ index (1-based, negative = relative to the current count) to 0-based.
bool ResolveIndex(std::string_view s, size_t count, int64_t& out) {
  if (s.empty()) return false;
  int64_t v = 0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (res.ec != std::errc() || res.ptr != s.data() + s.size() || v == 0) return false;
  out = v > 0 ? v - 1 : static_cast<int64_t>(count) + v;
  return out >= 0 && out < static_cast<int64_t>(count);
}

void AppendFloat(std::string& out, float x) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, res.ptr);
}

// The state of ParseObj between lines.
class ObjParser {
 public:
  explicit ObjParser(std::string_view file, Diagnostics& d) : file_(file), d_(d) { m_.groups.push_back(""); }

  // One line's tokens (after its comment is cut); false (with an error) stops the parse.
  bool Line(const std::vector<std::string_view>& tok, std::string_view line, uint32_t line_no);
  ObjMesh Finish();

 private:
  bool VertexData(const std::vector<std::string_view>& tok, std::string_view line, uint32_t line_no);
  bool Face(const std::vector<std::string_view>& tok, std::string_view line, uint32_t line_no);
  void Group(const std::vector<std::string_view>& tok);

  std::string_view file_;
  Diagnostics& d_;
  ObjMesh m_;
  uint32_t group_ = 0;
  std::vector<float> vn_, vt_;
  std::vector<int64_t> normal_of_vertex_, uv_of_vertex_;  // -1 unset, -2 conflicting
  bool uv_conflict_ = false;
  std::vector<int64_t> fv_, fn_, ft_;
  std::vector<int64_t> corner_uv_;  // per triangle corner: its vt index, -1 none
};

uint32_t ColumnOf(std::string_view token, std::string_view line) { return static_cast<uint32_t>(token.data() - line.data()) + 1; }

bool ObjParser::Line(const std::vector<std::string_view>& tok, std::string_view line, uint32_t line_no) {
  const std::string_view key = tok[0];
  if (key == "v" || key == "vn" || key == "vt") return VertexData(tok, line, line_no);
  if (key == "f") return Face(tok, line, line_no);
  if (key == "g" || key == "o") Group(tok);
  return true;
}

// "v", "vn" or "vt" and its numbers.
bool ObjParser::VertexData(const std::vector<std::string_view>& tok, std::string_view line, uint32_t line_no) {
  const std::string_view key = tok[0];
  const size_t need = key == "vt" ? 2 : 3;
  if (tok.size() < need + 1) {
    d_.Error(DiagCode::kCacheFormat, LineLoc(file_, line_no), "'" + std::string(key) + "' needs " + std::to_string(need) + " numbers");
    return false;
  }
  float x[3] = {0, 0, 0};
  for (size_t i = 0; i < need; ++i) {
    if (!ParseFloat(tok[i + 1], x[i])) {
      d_.Error(DiagCode::kCacheFormat, LineLoc(file_, line_no, ColumnOf(tok[i + 1], line)),
               "bad number '" + std::string(tok[i + 1]) + "'");
      return false;
    }
  }
  auto& dst = key == "v" ? m_.mesh.positions : key == "vn" ? vn_ : vt_;
  dst.insert(dst.end(), x, x + need);
  if (key == "v") {
    normal_of_vertex_.push_back(-1);
    uv_of_vertex_.push_back(-1);
  }
  return true;
}

// "f" with v, v/t, v//n or v/t/n corners, triangulated as a fan.
bool ObjParser::Face(const std::vector<std::string_view>& tok, std::string_view line, uint32_t line_no) {
  if (tok.size() < 4) {
    d_.Error(DiagCode::kCacheFormat, LineLoc(file_, line_no), "face with fewer than 3 vertices");
    return false;
  }
  if (tok.size() - 1 > kMaxObjFaceCorners) {
    d_.Error(DiagCode::kLimitExceeded, LineLoc(file_, line_no, ColumnOf(tok[kMaxObjFaceCorners + 1], line)),
             "face with " + std::to_string(tok.size() - 1) + " corners (at most " + std::to_string(kMaxObjFaceCorners) +
                 " are read; triangulate the mesh first)");
    return false;
  }
  fv_.clear();
  fn_.clear();
  ft_.clear();
  const size_t nv = m_.mesh.positions.size() / 3;
  for (size_t i = 1; i < tok.size(); ++i) {
    const std::string_view c = tok[i];
    const size_t s1 = c.find('/');
    const std::string_view sv = c.substr(0, s1);
    std::string_view st, sn;
    if (s1 != std::string_view::npos) {
      const size_t s2 = c.find('/', s1 + 1);
      st = c.substr(s1 + 1, s2 == std::string_view::npos ? std::string_view::npos : s2 - s1 - 1);
      if (s2 != std::string_view::npos) sn = c.substr(s2 + 1);
    }
    int64_t vi = 0, ti = -1, ni = -1;
    if (!ResolveIndex(sv, nv, vi) || (!st.empty() && !ResolveIndex(st, vt_.size() / 2, ti)) ||
        (!sn.empty() && !ResolveIndex(sn, vn_.size() / 3, ni))) {
      d_.Error(DiagCode::kCacheFormat, LineLoc(file_, line_no, ColumnOf(c, line)), "face index '" + std::string(c) + "' out of range");
      return false;
    }
    fv_.push_back(vi);
    ft_.push_back(ti);
    fn_.push_back(ni);
  }
  for (size_t i = 0; i < fv_.size(); ++i) {
    int64_t& n = normal_of_vertex_[static_cast<size_t>(fv_[i])];
    if (n == -1) n = fn_[i];
    else if (n != fn_[i]) n = -2;
    int64_t& t = uv_of_vertex_[static_cast<size_t>(fv_[i])];
    if (t == -1) t = ft_[i];
    else if (t != ft_[i]) uv_conflict_ = true;
  }
  ++m_.polygon_count;
  for (size_t i = 2; i < fv_.size(); ++i) {
    m_.mesh.triangles.insert(m_.mesh.triangles.end(), {static_cast<uint32_t>(fv_[0]), static_cast<uint32_t>(fv_[i - 1]),
                                                       static_cast<uint32_t>(fv_[i])});
    m_.triangle_group.push_back(group_);
    m_.triangle_line.push_back(line_no);
    corner_uv_.insert(corner_uv_.end(), {ft_[0], ft_[i - 1], ft_[i]});
  }
  return true;
}

// "g" or "o": the group of the faces that follow.
void ObjParser::Group(const std::vector<std::string_view>& tok) {
  std::string name;
  for (size_t i = 1; i < tok.size(); ++i) name += (i > 1 ? " " : "") + std::string(tok[i]);
  group_ = static_cast<uint32_t>(m_.groups.size());
  for (uint32_t g = 0; g < m_.groups.size(); ++g) {
    if (m_.groups[g] == name) group_ = g;
  }
  if (group_ == m_.groups.size()) m_.groups.push_back(name);
}

// Per-vertex normals/uvs only when every corner of a vertex agrees (and all are present).
ObjMesh ObjParser::Finish() {
  const size_t nv = m_.mesh.positions.size() / 3;
  bool normals_ok = !vn_.empty();
  for (size_t v = 0; v < nv && normals_ok; ++v) normals_ok = normal_of_vertex_[v] >= 0 || normal_of_vertex_[v] == -1;
  if (normals_ok) {
    m_.mesh.normals.assign(nv * 3, 0.f);
    for (size_t v = 0; v < nv; ++v) {
      if (normal_of_vertex_[v] < 0) continue;
      for (int c = 0; c < 3; ++c) {
        m_.mesh.normals[3 * v + static_cast<size_t>(c)] = vn_[3 * static_cast<size_t>(normal_of_vertex_[v]) + static_cast<size_t>(c)];
      }
    }
  }
  m_.normals_per_vertex = vn_.empty() || normals_ok;
  if (!vt_.empty() && !uv_conflict_) {
    m_.mesh.uvs.assign(nv * 2, 0.f);
    for (size_t v = 0; v < nv; ++v) {
      if (uv_of_vertex_[v] < 0) continue;
      m_.mesh.uvs[2 * v] = vt_[2 * static_cast<size_t>(uv_of_vertex_[v])];
      m_.mesh.uvs[2 * v + 1] = vt_[2 * static_cast<size_t>(uv_of_vertex_[v]) + 1];
    }
  }
  // Seams: per corner, when every corner has its uv.
  if (uv_conflict_ && std::all_of(corner_uv_.begin(), corner_uv_.end(), [](int64_t t) { return t >= 0; })) {
    m_.corner_uvs.reserve(2 * corner_uv_.size());
    for (int64_t t : corner_uv_) {
      m_.corner_uvs.push_back(vt_[2 * static_cast<size_t>(t)]);
      m_.corner_uvs.push_back(vt_[2 * static_cast<size_t>(t) + 1]);
    }
  }
  return std::move(m_);
}

}  // namespace

ParseResult<ObjMesh> ParseObj(std::string_view text, std::string_view file) {
  ParseResult<ObjMesh> r;
  ObjParser parser(file, r.diagnostics);
  std::vector<std::string_view> tok;
  uint32_t line_no = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (const size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    Tokens(line, tok);
    if (!tok.empty() && !parser.Line(tok, line, line_no)) return r;
    if (eol == text.size()) break;
  }
  r.value = parser.Finish();
  return r;
}

ParseResult<ObjMesh> ReadObj(const std::string& path, uint64_t max_bytes) {
  ParseResult<ObjMesh> r;
  auto bytes = ReadFileBytes(path, max_bytes, r.diagnostics);
  if (!bytes) return r;
  return ParseObj(*bytes, path);
}

namespace {

// A (u, v) pair by its bits: the writer's unit of "the same uv".
uint64_t UvKey(const float* uv) {
  uint32_t bits[2];
  std::memcpy(bits, uv, sizeof bits);
  return (uint64_t{bits[0]} << 32) | bits[1];
}

// The OBJ text of `t`'s triangles (and uvs) over `positions` (and `normals`, when not empty);
// with `corner_uvs` (#F x 3 x 2) those instead of t.uvs: each distinct (u, v) once, in order of
// first use, and the faces' v/t indices per corner.
std::string ObjText(const skin::Mesh& t, std::span<const float> positions, std::span<const float> normals,
                    const std::string& header, std::span<const float> corner_uvs = {}) {
  const size_t nv = t.vertex_count();
  const bool with_n = !normals.empty();
  const bool per_corner = !corner_uvs.empty();
  const bool with_t = !t.uvs.empty() && !per_corner;
  std::string out;
  out.reserve(nv * 40 + t.triangles.size() * 12);
  out += header;
  out += '\n';
  const auto put3 = [&out](const char* key, const float* x) {
    out += key;
    for (int c = 0; c < 3; ++c) {
      out += ' ';
      AppendFloat(out, x[c]);
    }
    out += '\n';
  };
  for (size_t v = 0; v < nv; ++v) put3("v", positions.data() + 3 * v);
  if (with_t) {
    for (size_t v = 0; v < nv; ++v) {
      out += "vt ";
      AppendFloat(out, t.uvs[2 * v]);
      out += ' ';
      AppendFloat(out, t.uvs[2 * v + 1]);
      out += '\n';
    }
  }
  std::vector<uint32_t> corner_vt;  // per corner: its 1-based vt
  if (per_corner) {
    std::unordered_map<uint64_t, uint32_t> index;  // UvKey -> vt
    for (size_t c = 0; 2 * c + 1 < corner_uvs.size(); ++c) {
      const auto [at, added] = index.try_emplace(UvKey(&corner_uvs[2 * c]), static_cast<uint32_t>(index.size() + 1));
      if (added) {
        out += "vt ";
        AppendFloat(out, corner_uvs[2 * c]);
        out += ' ';
        AppendFloat(out, corner_uvs[2 * c + 1]);
        out += '\n';
      }
      corner_vt.push_back(at->second);
    }
  }
  if (with_n) {
    for (size_t v = 0; v < nv; ++v) put3("vn", normals.data() + 3 * v);
  }
  for (size_t f = 0; f + 2 < t.triangles.size(); f += 3) {
    out += 'f';
    for (int c = 0; c < 3; ++c) {
      const std::string i = std::to_string(t.triangles[f + static_cast<size_t>(c)] + 1);
      out += ' ';
      out += i;
      if (with_t || with_n || per_corner) {
        out += '/';
        if (with_t) out += i;
        if (per_corner) out += std::to_string(corner_vt[f + static_cast<size_t>(c)]);
        if (with_n) out += "/" + i;
      }
    }
    out += '\n';
  }
  return out;
}

}  // namespace

std::string ObjSequenceFramePath(const std::string& pattern, int64_t frame) {
  std::string p = pattern;
  size_t b = p.rfind('#');
  size_t len = 0;
  if (b == std::string::npos) {
    const std::filesystem::path fp(pattern);
    const std::string ext = fp.extension().string();
    const size_t stem_end = p.size() - ext.size();
    p = p.substr(0, stem_end) + "_####" + ext;
    b = stem_end + 4;
  }
  while (b > 0 && p[b - 1] == '#') --b;
  while (b + len < p.size() && p[b + len] == '#') ++len;
  std::string digits = std::to_string(frame < 0 ? -frame : frame);
  if (digits.size() < len) digits.insert(0, len - digits.size(), '0');
  if (frame < 0) digits.insert(0, "-");
  return p.substr(0, b) + digits + p.substr(b + len);
}

size_t DistinctCornerUvCount(std::span<const float> corner_uvs) {
  std::unordered_set<uint64_t> seen;
  for (size_t c = 0; 2 * c + 1 < corner_uvs.size(); ++c) seen.insert(UvKey(&corner_uvs[2 * c]));
  return seen.size();
}

bool WriteObj(const std::string& path, const skin::Mesh& mesh, Diagnostics& d) { return WriteObj(path, mesh, {}, d); }

bool WriteObj(const std::string& path, const skin::Mesh& mesh, std::span<const float> corner_uvs, Diagnostics& d) {
  if (const std::string e = mesh.Validate(); !e.empty()) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "mesh: " + e);
    return false;
  }
  if (!corner_uvs.empty() && corner_uvs.size() != 2 * mesh.triangles.size()) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path),
            "mesh: " + std::to_string(corner_uvs.size() / 2) + " corner uvs for " + std::to_string(mesh.triangles.size()) +
                " triangle corners");
    return false;
  }
  const std::string header = "# mocapkit mesh" + (mesh.name.empty() ? std::string() : " " + mesh.name);
  return WriteFileBytes(path, ObjText(mesh, mesh.positions, mesh.normals, header, corner_uvs), d);
}

bool ObjSequenceWriter::Open(const std::string& pattern, const skin::Mesh& topology, const ObjSequenceOptions& options,
                             Diagnostics& d) {
  if (const std::string e = topology.Validate(); !e.empty()) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(pattern), "mesh: " + e);
    return false;
  }
  pattern_ = pattern;
  topology_ = &topology;
  options_ = options;
  frames_ = 0;
  return true;
}

bool ObjSequenceWriter::WriteFrame(std::span<const float> positions, std::span<const float> normals, Diagnostics& d) {
  const std::string path = ObjSequenceFramePath(pattern_, options_.first_frame + frames_);
  if (!topology_) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "OBJ sequence writer is not open");
    return false;
  }
  const skin::Mesh& t = *topology_;
  const size_t nv = t.vertex_count();
  if (positions.size() != nv * 3 || (!normals.empty() && normals.size() != nv * 3)) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "frame size differs from the mesh's vertex count");
    return false;
  }
  const std::string out = ObjText(t, positions, options_.write_normals ? normals : std::span<const float>(),
                                  "# mocapkit OBJ sequence frame " + std::to_string(options_.first_frame + frames_));
  if (!WriteFileBytes(path, out, d)) return false;
  ++frames_;
  return true;
}

ParseResult<VertexCache> ReadObjSequence(const std::string& pattern, int64_t first_frame, double fps,
                                         const CacheReadOptions& options) {
  ParseResult<VertexCache> r;
  VertexCache c;
  bool with_normals = true;
  for (int64_t f = first_frame;; ++f) {
    const std::string path = ObjSequenceFramePath(pattern, f);
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
      if (f == first_frame) {
        r.diagnostics.Error(DiagCode::kIo, SourceLocation::File(path), "first frame of the OBJ sequence not found");
        return r;
      }
      break;
    }
    if (static_cast<uint64_t>(f - first_frame) >= options.max_frames) {
      r.diagnostics.Error(DiagCode::kLimitExceeded, SourceLocation::File(path), "too many frames");
      return r;
    }
    auto obj = ReadObj(path, options.max_bytes);
    r.diagnostics.Append(obj.diagnostics);
    if (!obj.ok()) return r;
    const skin::Mesh& m = obj.value->mesh;
    if (f == first_frame) {
      c.vertex_count = static_cast<uint32_t>(m.vertex_count());
      with_normals = !m.normals.empty();
    } else if (m.vertex_count() != c.vertex_count) {
      r.diagnostics.Error(DiagCode::kCacheFormat, SourceLocation::File(path),
                          "frame has " + std::to_string(m.vertex_count()) + " vertices, the first has " +
                              std::to_string(c.vertex_count));
      return r;
    }
    c.positions.insert(c.positions.end(), m.positions.begin(), m.positions.end());
    if (with_normals && m.normals.size() == m.positions.size()) {
      c.normals.insert(c.normals.end(), m.normals.begin(), m.normals.end());
    } else {
      with_normals = false;
      c.normals.clear();
    }
    const double index = static_cast<double>(f);
    c.times_s.push_back(fps > 0 ? index / fps : index);
  }
  r.value = std::move(c);
  return r;
}

bool WriteVertexFrames(const std::string& path, const skin::Mesh& topology, std::span<const std::vector<float>> frames,
                       std::span<const double> times_s, float first_frame, Diagnostics& diagnostics) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (frames.empty() || (ext != ".obj" && ext != ".pc2" && ext != ".mdd")) {
    diagnostics.Error(DiagCode::kInvalidArgument, SourceLocation::File(path),
                      frames.empty() ? "no frames to write" : "vertex frames are written to .obj, .pc2 or .mdd");
    return false;
  }
  if (ext == ".obj" && frames.size() == 1) {
    skin::Mesh mesh = topology;
    mesh.positions = frames.front();
    mesh.normals.clear();
    return WriteObj(path, mesh, diagnostics);
  }
  if (ext == ".obj") {
    ObjSequenceWriter obj;
    if (!obj.Open(path, topology, ObjSequenceOptions{false, 0}, diagnostics)) return false;
    for (const auto& f : frames) {
      if (!obj.WriteFrame(f, {}, diagnostics)) return false;
    }
    return true;
  }
  const auto nv = static_cast<uint32_t>(topology.vertex_count());
  Pc2Writer pc2;
  MddWriter mdd;
  const bool is_pc2 = ext == ".pc2";
  if (is_pc2 ? !pc2.Open(path, nv, first_frame, 1.0f, diagnostics) : !mdd.Open(path, nv, times_s, diagnostics)) return false;
  for (const auto& f : frames) {
    if (is_pc2 ? !pc2.WriteFrame(f, diagnostics) : !mdd.WriteFrame(f, diagnostics)) return false;
  }
  return is_pc2 ? pc2.Close(diagnostics) : mdd.Close(diagnostics);
}

}  // namespace mocap::formats
