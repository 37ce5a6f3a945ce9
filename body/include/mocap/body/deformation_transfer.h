// SPDX-License-Identifier: MIT
// Deformation transfer (Sumner & Popovic 2004): the deformations of a source mesh (a reference
// and posed copies of one topology) applied to a target mesh of another topology, through a
// correspondence between their triangles.
//
// Gradients use the frames of deformation_gradient.h (two edges and Sumner's scaled normal, the
// "fourth vertex"). With the fourth vertices v4 as unknowns beside the vertices, each target
// triangle's gradient T_t = [x2 - x1, x3 - x1, x4 - x1] V_t^-1 is linear in the unknowns: row c
// of T_t has the coefficients (-sum_r Vinv(r, c), Vinv(0, c), Vinv(1, c), Vinv(2, c)) on
// (x1, x2, x3, x4), the same for the x, y and z coordinates.
//
// Correspondence (paper section 5): the source reference is deformed towards the target,
//   min  w_S sum_{adjacent i,j} |T_i - T_j|^2 + w_I sum_i |T_i - I|^2 + w_C sum_v |x_v - c_v|^2
// with the marker vertices held at their target vertices and c_v the closest target vertex whose
// normal is within max_normal_angle of the deformed vertex's, w_C stepped up (0 first: no closest
// points). Then triangles are paired by centroids and normals, both ways: each deformed source
// triangle with its nearest compatible target triangle within max_centroid_distance, and each
// target triangle with its nearest compatible deformed source triangle (or the nearest one, so
// that every target triangle is constrained).
//
// Transfer: min sum_{(s, t) paired} |S_s - T_t|_F^2 over the target's vertices and v4's, one vertex
// per connected component fixed at its rest position: normal equations factored once (sparse
// LDL^T), one right-hand side per frame with three columns. The result is then translated so that
// the target's marker vertices move on average as the source's do (none given: not translated).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace mocap::body {

struct TriangleMeshView {
  std::span<const float> positions;     // #V x 3
  std::span<const uint32_t> triangles;  // #F x 3
};

// A source vertex and the target vertex that corresponds to it (0-based).
struct VertexPair {
  uint32_t source = 0;
  uint32_t target = 0;
};

struct CorrespondenceOptions {
  double smoothness_weight = 1.0;  // w_S
  double identity_weight = 0.001;  // w_I
  std::vector<double> closest_weights = {0, 1, 200, 1000, 5000};  // w_C, one solve each
  double max_normal_angle_rad = 1.5707963267948966;  // 90 degrees
  double max_centroid_distance = 0.05;  // fraction of the target's bounding-box diagonal
};

struct TriangleCorrespondence {
  std::vector<std::pair<uint32_t, uint32_t>> pairs;  // (source triangle, target triangle), sorted, unique
  std::vector<float> deformed_source;                // #Vs x 3: the source reference fitted to the target
  double mean_fit_distance = 0;  // of the deformed source's vertices to the nearest target vertex
  size_t unmatched_source = 0;   // source triangles with no target triangle close enough
};

// Meshes must be valid (indices in range, no degenerate triangles: see mesh_check.h) and the
// markers in range; nullopt with the reason in `error` otherwise, or when no marker is given.
std::optional<TriangleCorrespondence> FindTriangleCorrespondence(const TriangleMeshView& source,
                                                                 const TriangleMeshView& target,
                                                                 std::span<const VertexPair> markers,
                                                                 const CorrespondenceOptions& options = {},
                                                                 std::string* error = nullptr);

// Triangle t of the source with triangle t of the target, for meshes of one topology.
std::vector<std::pair<uint32_t, uint32_t>> IdentityCorrespondence(size_t triangles);

struct GradientAgreement {
  double mean = 0;    // over the pairs: |S_s - T_t|_F / |S_s|_F
  double median = 0;
  double max = 0;
};

class DeformationTransfer {
 public:
  // Builds and factors the normal equations; nullopt with the reason in `error` when a pair or a
  // marker is out of range, a target triangle is unpaired or degenerate, or factoring fails.
  static std::optional<DeformationTransfer> Factor(const TriangleMeshView& source_reference,
                                                   const TriangleMeshView& target_reference,
                                                   std::vector<std::pair<uint32_t, uint32_t>> pairs,
                                                   std::span<const VertexPair> markers, std::string* error = nullptr);
  DeformationTransfer(DeformationTransfer&&) noexcept;
  DeformationTransfer& operator=(DeformationTransfer&&) noexcept;
  ~DeformationTransfer();

  // `source_posed`: #Vs x 3, the source reference's topology; `target_posed`: #Vt x 3 out.
  void Transfer(std::span<const float> source_posed, std::span<float> target_posed) const;
  // How well the gradients of `target_posed` (as its triangles show them) match the source's.
  GradientAgreement Agreement(std::span<const float> source_posed, std::span<const float> target_posed) const;

  size_t unknowns() const;
  size_t target_vertex_count() const;

 private:
  struct State;
  explicit DeformationTransfer(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace mocap::body
