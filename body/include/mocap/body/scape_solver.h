// SPDX-License-Identifier: MIT
// The vertex solve of SCAPE: the positions Y that best fit predicted triangle edges,
//   argmin_Y sum_k sum_{j=2,3} |v_kj - (y_{k,j} - y_{k,1})|^2,
// i.e. the normal equations G^T G Y = G^T B with G the 2P x V edge incidence matrix (one row per
// edge: +1 at the edge's end vertex, -1 at the triangle's first vertex) and B the 2P x 3 predicted
// edges (three right-hand sides). G^T G depends only on the template's triangles, so it is factored
// once (Eigen::SimplicialLDLT with its AMD ordering) and every frame costs one right-hand side and
// the triangular solves with that factor.
//
// Null space: G^T G leaves one translation free per connected component of the mesh. The solver
// fixes each component's lowest-index vertex at the origin (its row and column are removed, which
// makes the rest positive definite), then translates each component as placement asks.
//
// Placement (the body follows the skeleton): each component has an anchor part, the part of its
// triangles whose driving joint is shallowest in the skeleton (ties: the lower part index); for a
// connected body that is the part of the skeleton root. The component is translated so that the
// mean of its anchor part's vertices lands on a target point; ScapeBody (scape_body.h) takes as
// target that mean in the template carried by the anchor joint's rigid pose transform
// (world_pose * world_rest^-1), which is the template itself in the rest pose.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mocap/body/scape_model.h"
#include "mocap/skeleton/conventions.h"

namespace mocap::body {

struct ScapeComponent {
  uint32_t fixed_vertex = 0;  // held at the origin by the solve, before placement
  uint32_t anchor_part = 0;
  size_t vertex_count = 0;
  std::vector<uint32_t> anchor_vertices;     // the component's vertices on a triangle of the anchor part
  Vec3 template_anchor_mean = Vec3::Zero();  // their mean in the template
};

class ScapeSolver {
 public:
  // Per-thread working memory of a solve (the right-hand side, solved in place); reusable.
  struct Scratch {
    std::vector<double> rhs;
  };

  // Checks the model (ScapeModel::Validate), builds G^T G and factors it; nullopt with the reason
  // in `error` when the model is invalid or the factorization fails.
  static std::optional<ScapeSolver> Factor(const ScapeModel& model, std::string* error = nullptr);

  // Whether `model` has the triangles this solver was factored for (a SHA-256 of them).
  bool Fits(const ScapeModel& model) const;

  // Positions (#V x 3, row-major) fitting `edges` (2 per triangle: v_k2, v_k3), each component
  // translated so that its anchor mean lies at anchor_targets[c] (one per component).
  void Solve(std::span<const Vec3> edges, std::span<const Vec3> anchor_targets, std::span<double> positions,
             Scratch& scratch) const;

  // The same in steps, for callers that produce edges triangle by triangle: Begin, then
  // AddTriangleEdges for every triangle, then Finish.
  void Begin(Scratch& scratch) const;
  void AddTriangleEdges(size_t triangle, const Vec3& e2, const Vec3& e3, Scratch& scratch) const {
    double* rhs = scratch.rhs.data();
    const uint32_t* slot = &triangle_slots_[3 * triangle];
    for (int a = 0; a < 3; ++a) {
      rhs[3 * slot[0] + a] -= e2[a] + e3[a];
      rhs[3 * slot[1] + a] += e2[a];
      rhs[3 * slot[2] + a] += e3[a];
    }
  }
  void Finish(std::span<const Vec3> anchor_targets, std::span<double> positions, Scratch& scratch) const;

  size_t vertex_count() const { return slot_of_vertex_.size(); }
  size_t triangle_count() const { return triangle_slots_.size() / 3; }
  std::span<const ScapeComponent> components() const { return components_; }
  // Nonzeros of the factor's strictly lower triangle (the cost of a solve is proportional to it).
  size_t factor_nonzeros() const { return factor_rows_.size(); }

 private:
  ScapeSolver() = default;
  void SolveInPlace(double* x) const;

  size_t unknowns_ = 0;                   // n = V - #components
  std::vector<uint32_t> slot_of_vertex_;  // V: row of the permuted system, n for a fixed vertex
  std::vector<uint32_t> triangle_slots_;  // 3P: slot_of_vertex_ of each corner
  std::vector<uint32_t> component_of_vertex_;
  std::vector<ScapeComponent> components_;
  std::vector<uint32_t> anchor_slots_;  // the anchor vertices' slots, component after component
  // The factor P G^T G P^T = L D L^T: L's strictly lower part column by column, D.
  std::vector<int32_t> factor_column_start_;  // n + 1
  std::vector<int32_t> factor_rows_;
  std::vector<double> factor_values_;
  std::vector<double> factor_diagonal_;
  std::string triangles_sha256_;
};

}  // namespace mocap::body
