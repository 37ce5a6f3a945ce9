// SPDX-License-Identifier: MIT
// Non-rigid registration of a template mesh to a scan (a triangle mesh or a point cloud in any
// order): afterwards the template's vertices and triangles describe the scan's surface.
//
// Unknowns: one affine map per template vertex, X_i (4 x 3, the transposed 3 x 4 [A_i | t_i]), so
// the registered vertex is [v_i; 1]^T X_i (Allen, Curless & Popovic 2003). Energy (Amberg,
// Romdhani & Vetter 2007, "optimal step nonrigid ICP"):
//   E(X) = sum_i w_i |[v_i; 1]^T X_i - u_i|^2                     data: u_i the correspondence of v_i
//        + alpha^2 sum_{edges ij} |G (X_i - X_j)|_F^2             smoothness, G = diag(1, 1, 1, gamma)
//        + beta^2 sum_l |[v_kl; 1]^T X_kl - m_l|^2                markers
// For fixed correspondences this is linear least squares; its normal equations (4V unknowns,
// three right-hand sides: x, y, z) are solved by a sparse LDL^T factorization whose pattern is
// analysed once. The outer loop runs the stiffness schedule (alpha, beta) from stiff to soft; the
// inner loop alternates closest points and solves until X changes by less than epsilon. A stage
// factors its system at its first step and again only when the accepted correspondences have
// changed for more than refactor_fraction of the vertices; in between, a vertex that lost its
// correspondence is held where it is (u_i = its position) and one that found one waits. Since u_i
// is the foot of the vertex's current position (below), each step slides vertices along the
// surface only part of the way the smoothness and the markers ask; the steps are over-relaxed
// (X += relaxation * (solution - X)). On issue 15's scans (README) these took the worst target's
// mean error from 0.65% to 0.47% of the height, in fewer seconds than 4 full steps per stage.
// Edges between two vertices without a correspondence are no_data_stiffness times stiffer.
//
// Correspondences (w_i = 1, else 0): the target point nearest to the deformed vertex, skipping
// points whose normal is more than max_normal_angle from the vertex's when the target has normals;
// rejected when it is farther than max_distance or than median_distance_factor times the median
// correspondence distance (in a scan's hole, a vertex finds another body part, or the points just
// inside the hole's rim), or lies on the target's border (a mesh: a vertex of an edge with one
// triangle; a cloud: a point whose neighbours, seen in its tangent plane, leave a gap wider than
// 135 degrees), so holes and points that belong to nothing pull nothing. Where the
// target has a normal (given, from its triangles, or estimated from a cloud's neighbours),
// u_i is the foot of the vertex on the point's tangent plane, so vertices do not crowd onto
// the samples of a sparse scan.
//
// Coordinates are normalized inside (template centroid at the origin, its bounding-box diagonal
// 1), so the weights do not depend on the unit. The initial alignment is a similarity: from the
// markers (Umeyama's least squares, with at least 3 markers) or, without, from the centroids and
// principal axes of the two surfaces (area-weighted for meshes), of the four proper rotations
// the one with the smallest mean distance.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace mocap::body {

struct RegistrationTarget {
  std::span<const float> positions;     // #P x 3, any order
  std::span<const float> normals;       // #P x 3 (need not be unit), or empty: no normal check
  std::span<const uint32_t> triangles;  // #F x 3 for a mesh; empty for a point cloud
};

// A template vertex and the target point (a vertex of a mesh, a point of a cloud) it lands on.
struct MarkerPair {
  uint32_t template_vertex = 0;
  uint32_t target_index = 0;
};

struct RegistrationStage {
  double stiffness = 1.0;      // alpha (normalized units)
  double marker_weight = 1.0;  // beta
};

// alpha 50 -> 1 over seven stages, beta 20 throughout: stiff enough first that the template
// moves nearly as one affine map per region, soft enough last to follow a body's shape, with the
// markers held all along (the data term pulls along the target's normals only, so along the
// surface the markers are what places the vertices; see the measurements in the README).
std::vector<RegistrationStage> DefaultRegistrationStages();

struct RegistrationOptions {
  std::vector<RegistrationStage> stages = DefaultRegistrationStages();
  int max_iterations = 24;           // per stage
  double epsilon = 1e-4;             // a stage ends when max |X^j - X^(j-1)| < epsilon
  double gamma = 1.0;                // weight of translation against the linear part in the smoothness
  double max_normal_angle_rad = 1.0471975511965976;  // 60 degrees
  double max_distance = 0.05;        // rejection, as a fraction of the template's bounding-box diagonal
  double median_distance_factor = 2; // rejection beyond this multiple of the median correspondence distance
  // A step reuses the stage's factorization until the accepted correspondences differ from the
  // factored ones for more than this fraction of the vertices (0: a factorization every step).
  double refactor_fraction = 0.02;
  // The stiffness of an edge between two vertices without a correspondence (a scan's hole, the
  // rejected ones), as a multiple of alpha: such a region moves more nearly as one affine map.
  double no_data_stiffness = 3.0;
  double relaxation = 1.6;           // X += relaxation * (solution - X): 1 is the plain step, < 2
};

// What one stage of the schedule did.
struct RegistrationStageReport {
  RegistrationStage stage;
  int iterations = 0;
  int factorizations = 0;      // of the normal equations (the others reused the stage's)
  size_t correspondences = 0;  // accepted in the stage's last iteration
  double mean_residual = 0.0;  // |registered vertex - u_i| over them after the last solve (input units)
  double max_residual = 0.0;
  double marker_rms = 0.0;     // |registered marker vertex - its target point|, rms (input units)
  double seconds = 0.0;
};

struct RegistrationResult {
  std::vector<float> positions;      // #V x 3: the registered template (input units)
  Eigen::Matrix4d target_from_template = Eigen::Matrix4d::Identity();  // the initial similarity
  std::vector<RegistrationStageReport> stages;
  double mean_distance = 0.0;        // of the registered vertices to their nearest target point
  double max_distance = 0.0;
  double setup_seconds = 0.0;        // KD-tree, normals, borders, alignment, pattern analysis
  double seconds = 0.0;              // everything
};

// `progress(done, total)` after each solve, total = stages x max_iterations (may be empty).
// nullopt with the reason in `error` for inputs it cannot use (sizes, indices out of range, a
// template without triangles, fewer than 4 target points, a factorization that fails).
std::optional<RegistrationResult> RegisterTemplate(std::span<const float> template_positions,
                                                   std::span<const uint32_t> template_triangles,
                                                   const RegistrationTarget& target, std::span<const MarkerPair> markers,
                                                   const RegistrationOptions& options,
                                                   const std::function<void(int, int)>& progress = {},
                                                   std::string* error = nullptr);

}  // namespace mocap::body
