// SPDX-License-Identifier: MIT
#include "cli_body_mesh.h"

#include <cctype>
#include <filesystem>

#include "mocap/base/file_io.h"
#include "mocap/body/mesh_check.h"
#include "mocap/formats/ply.h"
#include "mocap/formats/vertex_cache.h"

namespace mocap::cli {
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
  auto pairs = body::ParseVertexPairs(*bytes, path);
  d.Append(pairs.diagnostics);
  return std::move(pairs.value);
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
