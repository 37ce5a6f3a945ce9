// SPDX-License-Identifier: MIT
#include "cli_body_mesh.h"

#include <cctype>
#include <charconv>
#include <filesystem>

#include "mocap/base/file_io.h"
#include "mocap/base/json_document.h"
#include "mocap/body/mesh_check.h"
#include "mocap/formats/ply.h"
#include "mocap/formats/vertex_cache.h"

namespace mocap::cli {
namespace {

// A non-negative integer that fits 32 bits, the whole of `token`.
bool ParseIndex(std::string_view token, uint32_t& out) {
  const auto r = std::from_chars(token.data(), token.data() + token.size(), out);
  return r.ec == std::errc() && r.ptr == token.data() + token.size();
}

std::optional<VertexPairs> ParseCons(std::string_view text, const std::string& path, Diagnostics& d) {
  VertexPairs out;
  size_t expected = 0;
  bool have_count = false;
  uint32_t line_no = 0;
  for (size_t pos = 0; pos < text.size();) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    const std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    std::vector<std::pair<std::string_view, uint32_t>> tokens;  // and their columns
    for (size_t i = 0; i < line.size();) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r' || line[i] == ',')) ++i;
      const size_t b = i;
      while (i < line.size() && !(line[i] == ' ' || line[i] == '\t' || line[i] == '\r' || line[i] == ',')) ++i;
      if (i > b) tokens.emplace_back(line.substr(b, i - b), static_cast<uint32_t>(b + 1));
    }
    if (tokens.empty()) continue;
    const size_t want = have_count ? 2 : 1;
    std::array<uint32_t, 2> v{};
    for (size_t k = 0; k < tokens.size(); ++k) {
      if (k >= want || !ParseIndex(tokens[k].first, v[k])) {
        d.Error(DiagCode::kInvalidArgument, SourceLocation::Text(path, line_no, tokens[k].second),
                k >= want ? "unexpected '" + std::string(tokens[k].first) + "'"
                          : "expected a vertex index, found '" + std::string(tokens[k].first) + "'");
        return std::nullopt;
      }
    }
    if (tokens.size() < want) {
      d.Error(DiagCode::kInvalidArgument, SourceLocation::Text(path, line_no, static_cast<uint32_t>(line.size() + 1)),
              "expected 'source, target'");
      return std::nullopt;
    }
    if (!have_count) {
      expected = v[0];
      have_count = true;
      continue;
    }
    out.pairs.push_back(v);
    out.where.push_back(SourceLocation::Text(path, line_no, tokens[0].second));
  }
  if (!have_count || out.pairs.size() != expected) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::Text(path, line_no, 1),
            "the first line announces " + std::to_string(expected) + " pairs, the file has " +
                std::to_string(out.pairs.size()));
    return std::nullopt;
  }
  return out;
}

std::optional<VertexPairs> ParsePairsJson(std::string_view text, const std::string& path, Diagnostics& d) {
  const std::optional<JsonDocument> doc = ParseJsonObject(text, path, DiagCode::kInvalidArgument, d);
  if (!doc) return std::nullopt;
  const auto bad = [&](const std::string& pointer, const std::string& message) -> std::optional<VertexPairs> {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::Json(path, pointer), message);
    return std::nullopt;
  };
  if (!doc->contains("pairs") || !(*doc)["pairs"].is_array()) return bad("", "expected a member \"pairs\": [[a, b], ...]");
  VertexPairs out;
  const JsonDocument& pairs = (*doc)["pairs"];
  for (size_t i = 0; i < pairs.size(); ++i) {
    const std::string pointer = "/pairs/" + std::to_string(i);
    const JsonDocument& p = pairs[i];
    if (!p.is_array() || p.size() != 2) return bad(pointer, "expected a pair [a, b]");
    std::array<uint32_t, 2> v{};
    for (size_t k = 0; k < 2; ++k) {
      if (!p[k].is_number_unsigned() || p[k].get<uint64_t>() > UINT32_MAX)
        return bad(pointer + "/" + std::to_string(k), "expected a vertex index (an integer >= 0)");
      v[k] = p[k].get<uint32_t>();
    }
    out.pairs.push_back(v);
    out.where.push_back(SourceLocation::Json(path, pointer));
  }
  return out;
}

}  // namespace

// The mesh of an OBJ (with each triangle's line) or a PLY (by extension); nullopt after an error.
std::optional<CheckedMesh> ReadMeshFile(const std::string& path, uint64_t max_bytes, Diagnostics& d) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".ply") {
    formats::PlyReadOptions options;
    options.max_bytes = max_bytes;
    auto ply = formats::ReadPly(path, options);
    d.Append(ply.diagnostics);
    if (!ply.ok()) return std::nullopt;
    return CheckedMesh{path, std::move(ply.value->mesh), {}};  // binary faces have no line
  }
  auto obj = formats::ReadObj(path, max_bytes);
  d.Append(obj.diagnostics);
  if (!obj.ok()) return std::nullopt;
  return CheckedMesh{path, std::move(obj.value->mesh), std::move(obj.value->triangle_line)};
}

std::optional<CheckedMesh> ReadCheckedMesh(const std::string& path, bool strict, uint64_t max_bytes, Diagnostics& d) {
  std::optional<CheckedMesh> read = ReadMeshFile(path, max_bytes, d);
  if (!read) return std::nullopt;
  CheckedMesh m = std::move(*read);
  if (m.mesh.triangles.empty()) {
    d.Error(DiagCode::kBodyMesh, SourceLocation::File(path), "the mesh has no faces");
    return std::nullopt;
  }
  // Errors one by one; the non-manifold edges as one warning at the first (real meshes have dozens).
  const std::vector<body::MeshProblem> problems = body::FindMeshProblems(m.mesh.positions, m.mesh.triangles);
  const body::MeshProblem* first_fin = nullptr;
  size_t fins = 0;
  for (const body::MeshProblem& p : problems) {
    if (p.is_error()) {
      d.Error(DiagCode::kBodyMesh, m.TriangleLocation(p.triangle), p.message);
    } else if (fins++ == 0) {
      first_fin = &p;
    }
  }
  if (first_fin) {
    const std::string message = first_fin->message + (fins > 1 ? " (" + std::to_string(fins) + " such edges" +
                                                                     (fins == problems.size() ? std::string() : " or more") + ")"
                                                               : std::string());
    if (strict) d.Error(DiagCode::kBodyMesh, m.TriangleLocation(first_fin->triangle), message);
    else d.Warning(DiagCode::kBodyMesh, m.TriangleLocation(first_fin->triangle), message);
  }
  if (d.HasErrors()) return std::nullopt;
  return m;
}

bool CheckSameTopology(const CheckedMesh& reference, const CheckedMesh& posed, Diagnostics& d) {
  if (posed.mesh.vertex_count() != reference.mesh.vertex_count()) {
    d.Error(DiagCode::kBodyMesh, SourceLocation::File(posed.path),
            "has " + std::to_string(posed.mesh.vertex_count()) + " vertices, the reference " + reference.path + " " +
                std::to_string(reference.mesh.vertex_count()));
    return false;
  }
  const int64_t t = body::FirstTopologyDifference(reference.mesh.triangles, posed.mesh.triangles);
  if (t < 0) return true;
  d.Error(DiagCode::kBodyMesh, posed.TriangleLocation(static_cast<size_t>(t)),
          "triangle " + std::to_string(t) + " differs from the reference's (" + reference.path +
              "): the posed meshes must have the reference's topology");
  return false;
}

std::optional<VertexPairs> ReadVertexPairs(const std::string& path, uint64_t max_bytes, Diagnostics& d) {
  const std::optional<std::string> bytes = ReadFileBytes(path, max_bytes, d);
  if (!bytes) return std::nullopt;
  if (std::filesystem::path(path).extension() == ".cons") return ParseCons(*bytes, path, d);
  return ParsePairsJson(*bytes, path, d);
}

bool CheckPairRange(const VertexPairs& pairs, int side, size_t count, const std::string& what, Diagnostics& d) {
  for (size_t i = 0; i < pairs.pairs.size(); ++i) {
    const uint32_t v = pairs.pairs[i][static_cast<size_t>(side)];
    if (v >= count) {
      d.Error(DiagCode::kInvalidArgument, pairs.where[i],
              what + " " + std::to_string(v) + " out of range (there are " + std::to_string(count) + ")");
      return false;
    }
  }
  return true;
}

}  // namespace mocap::cli
