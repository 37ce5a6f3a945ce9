// SPDX-License-Identifier: MIT
#include "mocap/body/scape_solver.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <cassert>
#include <numeric>
#include <string_view>

#include "mocap/base/sha256.h"

namespace mocap::body {
namespace {

std::string TrianglesSha256(std::span<const uint32_t> triangles) {
  return Sha256Hex(std::string_view(reinterpret_cast<const char*>(triangles.data()), triangles.size_bytes()));
}

uint32_t FindRoot(std::vector<uint32_t>& parent, uint32_t v) {
  while (parent[v] != v) v = parent[v] = parent[parent[v]];  // path halving
  return v;
}

// Connected components of the triangle graph: component_of[v], and per component its fixed
// (lowest) vertex and size. Components are numbered in the order of their lowest vertex.
std::vector<ScapeComponent> Components(const ScapeModel& model, std::vector<uint32_t>& component_of) {
  const size_t vertices = model.vertex_count();
  std::vector<uint32_t> parent(vertices);
  std::iota(parent.begin(), parent.end(), 0u);
  for (size_t i = 0; i < model.triangles.size(); i += 3) {
    const uint32_t a = FindRoot(parent, model.triangles[i]);
    for (size_t c = 1; c < 3; ++c) {
      const uint32_t b = FindRoot(parent, model.triangles[i + c]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);  // the root stays the lowest vertex
    }
  }
  std::vector<ScapeComponent> components;
  std::vector<uint32_t> index_of_root(vertices, UINT32_MAX);
  component_of.assign(vertices, 0);
  for (uint32_t v = 0; v < vertices; ++v) {
    const uint32_t root = FindRoot(parent, v);
    if (index_of_root[root] == UINT32_MAX) {
      index_of_root[root] = static_cast<uint32_t>(components.size());
      components.push_back({});
      components.back().fixed_vertex = v;
    }
    component_of[v] = index_of_root[root];
    ++components[component_of[v]].vertex_count;
  }
  return components;
}

// Each component's anchor part (shallowest driving joint, then lowest part index), its vertices
// and their template mean.
void FindAnchors(const ScapeModel& model, std::span<const uint32_t> component_of,
                 std::vector<ScapeComponent>& components) {
  std::vector<int32_t> best_depth(components.size(), INT32_MAX);
  for (size_t k = 0; k < model.triangle_count(); ++k) {
    ScapeComponent& c = components[component_of[model.triangles[3 * k]]];
    const uint32_t part = model.triangle_parts[k];
    const int32_t depth = model.skeleton.Depth(model.parts[part].driving_joint);
    int32_t& best = best_depth[static_cast<size_t>(&c - components.data())];
    if (depth < best || (depth == best && part < c.anchor_part)) {
      best = depth;
      c.anchor_part = part;
    }
  }
  std::vector<uint8_t> taken(model.vertex_count(), 0);
  for (size_t k = 0; k < model.triangle_count(); ++k) {
    for (size_t corner = 0; corner < 3; ++corner) {
      const uint32_t v = model.triangles[3 * k + corner];
      ScapeComponent& c = components[component_of[v]];
      if (model.triangle_parts[k] != c.anchor_part || taken[v]) continue;
      taken[v] = 1;
      c.anchor_vertices.push_back(v);
      c.template_anchor_mean += Eigen::Map<const Vec3>(&model.template_positions[3 * v]);
    }
  }
  for (ScapeComponent& c : components) c.template_anchor_mean /= static_cast<double>(c.anchor_vertices.size());
}

// G^T G without the rows and columns of the fixed vertices (row[v] < 0).
Eigen::SparseMatrix<double> ReducedNormalMatrix(const ScapeModel& model, std::span<const int32_t> row, Eigen::Index n) {
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(8 * model.triangle_count());
  for (size_t i = 0; i < model.triangles.size(); i += 3) {
    const int32_t first = row[model.triangles[i]];
    for (size_t c = 1; c < 3; ++c) {  // the edges first -> second and first -> third
      const int32_t end = row[model.triangles[i + c]];
      if (first >= 0) entries.emplace_back(first, first, 1.0);
      if (end >= 0) entries.emplace_back(end, end, 1.0);
      if (first >= 0 && end >= 0) {
        entries.emplace_back(first, end, -1.0);
        entries.emplace_back(end, first, -1.0);
      }
    }
  }
  Eigen::SparseMatrix<double> normal(n, n);
  normal.setFromTriplets(entries.begin(), entries.end());  // sums the duplicates
  return normal;
}

}  // namespace

std::optional<ScapeSolver> ScapeSolver::Factor(const ScapeModel& model, std::string* error) {
  if (std::string e = model.Validate(); !e.empty()) {
    if (error) *error = e;
    return std::nullopt;
  }
  ScapeSolver s;
  s.triangles_sha256_ = TrianglesSha256(model.triangles);
  s.components_ = Components(model, s.component_of_vertex_);
  FindAnchors(model, s.component_of_vertex_, s.components_);
  const size_t vertices = model.vertex_count();
  s.unknowns_ = vertices - s.components_.size();
  std::vector<int32_t> row(vertices, -1);  // of each free vertex in the reduced system
  int32_t next = 0;
  for (size_t v = 0; v < vertices; ++v) {
    if (s.components_[s.component_of_vertex_[v]].fixed_vertex != v) row[v] = next++;
  }
  const auto n = static_cast<Eigen::Index>(s.unknowns_);
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(ReducedNormalMatrix(model, row, n));
  if (ldlt.info() != Eigen::Success || (ldlt.vectorD().array() <= 0).any()) {
    if (error) *error = "the edge system G^T G of the template could not be factored";
    return std::nullopt;
  }
  // Eigen solves A x = b as x = P^-1 L^-T D^-1 L^-1 P b, where (P b)[perm[r]] = b[r]: a vertex of
  // reduced row r lives in slot perm[r] of the permuted system from right-hand side to solution.
  const auto& perm = ldlt.permutationP().indices();
  s.slot_of_vertex_.resize(vertices);
  for (size_t v = 0; v < vertices; ++v)
    s.slot_of_vertex_[v] = row[v] < 0 ? static_cast<uint32_t>(n) : static_cast<uint32_t>(perm[row[v]]);
  for (uint32_t v : model.triangles) s.triangle_slots_.push_back(s.slot_of_vertex_[v]);
  for (const ScapeComponent& c : s.components_) {
    for (uint32_t v : c.anchor_vertices) s.anchor_slots_.push_back(s.slot_of_vertex_[v]);
  }
  const Eigen::SparseMatrix<double>& lower = ldlt.matrixL().nestedExpression();
  s.factor_column_start_.push_back(0);
  for (Eigen::Index column = 0; column < n; ++column) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(lower, column); it; ++it) {
      if (it.row() <= column) continue;  // the unit diagonal, when stored
      s.factor_rows_.push_back(static_cast<int32_t>(it.row()));
      s.factor_values_.push_back(it.value());
    }
    s.factor_column_start_.push_back(static_cast<int32_t>(s.factor_rows_.size()));
  }
  const Eigen::VectorXd diagonal = ldlt.vectorD();  // returned by value
  s.factor_diagonal_.assign(diagonal.data(), diagonal.data() + n);
  return s;
}

bool ScapeSolver::Fits(const ScapeModel& model) const {
  return model.vertex_count() == vertex_count() && model.triangles.size() == triangle_slots_.size() &&
         TrianglesSha256(model.triangles) == triangles_sha256_;
}

void ScapeSolver::Begin(Scratch& scratch) const { scratch.rhs.assign(3 * (unknowns_ + 1), 0.0); }

// L y = b, y /= D, L^T x = y, on three interleaved right-hand sides (x, y, z of each slot
// together), so that each pass reads the factor once for all three.
void ScapeSolver::SolveInPlace(double* x) const {
  const int32_t* start = factor_column_start_.data();
  const int32_t* rows = factor_rows_.data();
  const double* values = factor_values_.data();
  const size_t n = unknowns_;
  for (size_t j = 0; j < n; ++j) {
    const double xj[3] = {x[3 * j], x[3 * j + 1], x[3 * j + 2]};
    for (int32_t p = start[j]; p < start[j + 1]; ++p) {
      double* xi = x + 3 * static_cast<size_t>(rows[p]);
      for (int a = 0; a < 3; ++a) xi[a] -= values[p] * xj[a];
    }
  }
  for (size_t j = 0; j < n; ++j) {
    for (int a = 0; a < 3; ++a) x[3 * j + a] /= factor_diagonal_[j];
  }
  for (size_t j = n; j-- > 0;) {
    double sum[3] = {x[3 * j], x[3 * j + 1], x[3 * j + 2]};
    for (int32_t p = start[j]; p < start[j + 1]; ++p) {
      const double* xi = x + 3 * static_cast<size_t>(rows[p]);
      for (int a = 0; a < 3; ++a) sum[a] -= values[p] * xi[a];
    }
    for (int a = 0; a < 3; ++a) x[3 * j + a] = sum[a];
  }
}

void ScapeSolver::Finish(std::span<const Vec3> anchor_targets, std::span<double> positions, Scratch& scratch) const {
  assert(anchor_targets.size() == components_.size() && positions.size() == 3 * vertex_count());
  double* x = scratch.rhs.data();
  SolveInPlace(x);
  for (int a = 0; a < 3; ++a) x[3 * unknowns_ + a] = 0;  // the fixed vertices' slot
  std::vector<Vec3> offsets(components_.size());
  const uint32_t* anchor = anchor_slots_.data();
  for (size_t c = 0; c < components_.size(); ++c) {
    Vec3 sum = Vec3::Zero();
    for (size_t i = 0; i < components_[c].anchor_vertices.size(); ++i, ++anchor)
      sum += Eigen::Map<const Vec3>(x + 3 * *anchor);
    offsets[c] = anchor_targets[c] - sum / static_cast<double>(components_[c].anchor_vertices.size());
  }
  for (size_t v = 0; v < slot_of_vertex_.size(); ++v) {
    const Vec3& offset = offsets[component_of_vertex_[v]];
    for (int a = 0; a < 3; ++a) positions[3 * v + a] = x[3 * slot_of_vertex_[v] + a] + offset[a];
  }
}

void ScapeSolver::Solve(std::span<const Vec3> edges, std::span<const Vec3> anchor_targets, std::span<double> positions,
                        Scratch& scratch) const {
  assert(edges.size() == 2 * triangle_count());
  Begin(scratch);
  for (size_t k = 0; k < triangle_count(); ++k) AddTriangleEdges(k, edges[2 * k], edges[2 * k + 1], scratch);
  Finish(anchor_targets, positions, scratch);
}

}  // namespace mocap::body
