// SPDX-License-Identifier: MIT
#include "mocap/body/deformation_transfer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "mocap/body/deformation_gradient.h"
#include "point_tree.h"

namespace mocap::body {
namespace {

using Vec3d = Eigen::Vector3d;
using Coefficients = Eigen::Matrix<double, 3, 4>;  // row c of T_t on (x1, x2, x3, x4)
using internal::PointTree;
using Triplets = std::vector<Eigen::Triplet<double>>;

constexpr size_t kCandidates = 8;

Vec3d At(std::span<const float> p, size_t v) { return Vec3d(p[3 * v], p[3 * v + 1], p[3 * v + 2]); }
Vec3d At(const std::vector<Vec3d>& p, size_t v) { return p[v]; }

// The coefficients of triangle t's gradient rows; false when its rest frame is singular.
bool TriangleCoefficients(std::span<const float> rest, std::span<const uint32_t> triangles, size_t t, Coefficients& c) {
  const Eigen::FullPivLU<Eigen::Matrix3d> frame(TriangleFrame(rest, triangles, t));
  if (!frame.isInvertible()) return false;
  const Eigen::Matrix3d inv = frame.inverse();
  for (int col = 0; col < 3; ++col) {
    c(col, 0) = -inv.col(col).sum();
    for (int r = 0; r < 3; ++r) c(col, r + 1) = inv(r, col);
  }
  return true;
}

template <class Points>
std::vector<Vec3d> VertexNormals(const Points& p, size_t vertices, std::span<const uint32_t> triangles) {
  std::vector<Vec3d> n(vertices, Vec3d::Zero());
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    const Vec3d a = At(p, triangles[t]);
    const Vec3d area = (At(p, triangles[t + 1]) - a).cross(At(p, triangles[t + 2]) - a);
    for (size_t c = 0; c < 3; ++c) n[triangles[t + c]] += area;
  }
  for (Vec3d& v : n) {
    if (v.norm() > 0) v.normalize();
  }
  return n;
}

// Centroids and unit normals of the triangles.
template <class Points>
void CentroidsAndNormals(const Points& p, std::span<const uint32_t> triangles, std::vector<Vec3d>& centroids,
                         std::vector<Vec3d>& normals) {
  centroids.resize(triangles.size() / 3);
  normals.resize(triangles.size() / 3);
  for (size_t t = 0; t < centroids.size(); ++t) {
    const Vec3d a = At(p, triangles[3 * t]), b = At(p, triangles[3 * t + 1]), c = At(p, triangles[3 * t + 2]);
    centroids[t] = (a + b + c) / 3;
    normals[t] = (b - a).cross(c - a).normalized();
  }
}

double Diagonal(std::span<const float> p) {
  Eigen::AlignedBox3d box;
  for (size_t v = 0; v < p.size() / 3; ++v) box.extend(At(p, v));
  return box.diagonal().norm();
}

// Triangles sharing an edge, each pair once.
std::vector<std::pair<uint32_t, uint32_t>> AdjacentTriangles(std::span<const uint32_t> triangles) {
  std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> on_edge;
  for (size_t t = 0; t < triangles.size() / 3; ++t) {
    for (size_t c = 0; c < 3; ++c) {
      const uint32_t a = triangles[3 * t + c], b = triangles[3 * t + (c + 1) % 3];
      on_edge[{std::min(a, b), std::max(a, b)}].push_back(static_cast<uint32_t>(t));
    }
  }
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  for (const auto& [edge, list] : on_edge) {
    for (size_t i = 0; i < list.size(); ++i) {
      for (size_t j = i + 1; j < list.size(); ++j) pairs.emplace_back(list[i], list[j]);
    }
  }
  return pairs;
}

std::string CheckMesh(const TriangleMeshView& m, const char* name) {
  if (m.positions.size() % 3 || m.triangles.size() % 3 || m.triangles.empty())
    return std::string(name) + ": needs 3 values per vertex and per triangle, and triangles";
  for (const uint32_t v : m.triangles) {
    if (v >= m.positions.size() / 3) return std::string(name) + ": vertex " + std::to_string(v) + " out of range";
  }
  return {};
}

// The correspondence solve of one w_C step: unknowns are the source's free vertices, then one v4
// per triangle; marker vertices are held at their targets.
class CorrespondenceSolve {
 public:
  CorrespondenceSolve(const TriangleMeshView& source, std::span<const VertexPair> markers, const std::vector<Vec3d>& target,
                      const CorrespondenceOptions& options)
      : source_(source), options_(options), adjacent_(AdjacentTriangles(source.triangles)) {
    const size_t nv = source.positions.size() / 3;
    slot_.assign(nv, 0);
    fixed_.assign(nv, Vec3d::Zero());
    std::vector<uint8_t> is_fixed(nv, 0);
    for (const VertexPair& m : markers) {
      is_fixed[m.source] = 1;
      fixed_[m.source] = target[m.target];
    }
    int32_t next = 0;
    for (size_t v = 0; v < nv; ++v) slot_[v] = is_fixed[v] ? -1 : next++;
    v4_base_ = next;
    unknowns_ = next + static_cast<int32_t>(source.triangles.size() / 3);
    coefficients_.resize(source.triangles.size() / 3);
    for (size_t t = 0; t < coefficients_.size(); ++t) TriangleCoefficients(source.positions, source.triangles, t, coefficients_[t]);
  }

  // Deformed source vertices for weight w_C and closest points `closest` (NaN: none).
  std::vector<Vec3d> Solve(double wc, const std::vector<Vec3d>& closest, std::string* error) const;

 private:
  // Appends sqrt(w) * row c of triangle t's gradient (sign +-1) to row `row`; fixed vertices go
  // to the right-hand side.
  void GradientRow(size_t t, int c, double scale, int row, Triplets& a, Eigen::MatrixX3d& b) const {
    const uint32_t* v = &source_.triangles[3 * t];
    for (int k = 0; k < 4; ++k) {
      const double coef = scale * coefficients_[t](c, k);
      const int32_t slot = k < 3 ? slot_[v[k]] : v4_base_ + static_cast<int32_t>(t);
      if (slot >= 0) a.emplace_back(row, slot, coef);
      else b.row(row) -= coef * fixed_[v[k]].transpose();
    }
  }

  const TriangleMeshView& source_;
  const CorrespondenceOptions& options_;
  std::vector<std::pair<uint32_t, uint32_t>> adjacent_;
  std::vector<int32_t> slot_;  // of each vertex, -1 when fixed
  std::vector<Vec3d> fixed_;
  int32_t v4_base_ = 0, unknowns_ = 0;
  std::vector<Coefficients> coefficients_;
};

std::vector<Vec3d> CorrespondenceSolve::Solve(double wc, const std::vector<Vec3d>& closest, std::string* error) const {
  const size_t faces = coefficients_.size(), nv = slot_.size();
  const double ws = std::sqrt(options_.smoothness_weight), wi = std::sqrt(options_.identity_weight), w = std::sqrt(wc);
  const int rows = static_cast<int>(3 * adjacent_.size() + 3 * faces + (wc > 0 ? nv : 0));
  Triplets a;
  Eigen::MatrixX3d b = Eigen::MatrixX3d::Zero(rows, 3);
  int row = 0;
  for (const auto& [i, j] : adjacent_) {
    for (int c = 0; c < 3; ++c, ++row) {
      GradientRow(i, c, ws, row, a, b);
      GradientRow(j, c, -ws, row, a, b);
    }
  }
  for (size_t t = 0; t < faces; ++t) {
    for (int c = 0; c < 3; ++c, ++row) {
      GradientRow(t, c, wi, row, a, b);
      b(row, c) += wi;  // row c of the identity, in coordinate c
    }
  }
  if (wc > 0) {
    for (size_t v = 0; v < nv; ++v, ++row) {
      if (slot_[v] < 0 || std::isnan(closest[v].x())) continue;
      a.emplace_back(row, slot_[v], w);
      b.row(row) += w * closest[v].transpose();
    }
  }
  Eigen::SparseMatrix<double> m(rows, unknowns_);
  m.setFromTriplets(a.begin(), a.end());
  const Eigen::SparseMatrix<double> normal = m.transpose() * m;
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(normal);
  if (ldlt.info() != Eigen::Success) {
    if (error) *error = "the correspondence system could not be factored";
    return {};
  }
  const Eigen::MatrixX3d x = ldlt.solve(Eigen::MatrixX3d(m.transpose() * b));
  std::vector<Vec3d> y(nv);
  for (size_t v = 0; v < nv; ++v) y[v] = slot_[v] < 0 ? fixed_[v] : Vec3d(x.row(slot_[v]).transpose());
  return y;
}

// For each point, the nearest point of `tree` whose normal is compatible (NaN when none of the
// nearest kCandidates is).
std::vector<Vec3d> ClosestCompatible(const std::vector<Vec3d>& points, const std::vector<Vec3d>& normals,
                                     const PointTree& tree, const std::vector<Vec3d>& tree_normals, double cos_max) {
  std::vector<Vec3d> out(points.size(), Vec3d::Constant(NAN));
  std::array<uint32_t, kCandidates> index;
  std::array<double, kCandidates> d2;
  for (size_t i = 0; i < points.size(); ++i) {
    const size_t found = tree.Nearest(points[i], kCandidates, index.data(), d2.data());
    for (size_t k = 0; k < found; ++k) {
      if (tree_normals[index[k]].dot(normals[i]) >= cos_max) {
        out[i] = tree.point(index[k]);
        break;
      }
    }
  }
  return out;
}

// Index of the nearest compatible point among the kCandidates nearest (within max_distance
// when `strict`), else the nearest when not strict, else UINT32_MAX.
uint32_t MatchTriangle(const PointTree& tree, const std::vector<Vec3d>& tree_normals, const Vec3d& centroid,
                       const Vec3d& normal, double cos_max, double max_distance, bool strict) {
  std::array<uint32_t, kCandidates> index;
  std::array<double, kCandidates> d2;
  const size_t found = tree.Nearest(centroid, kCandidates, index.data(), d2.data());
  for (size_t k = 0; k < found; ++k) {
    if (strict && std::sqrt(d2[k]) > max_distance) break;
    if (tree_normals[index[k]].dot(normal) >= cos_max) return index[k];
  }
  return strict || found == 0 ? UINT32_MAX : index[0];
}

}  // namespace

std::vector<std::pair<uint32_t, uint32_t>> IdentityCorrespondence(size_t triangles) {
  std::vector<std::pair<uint32_t, uint32_t>> pairs(triangles);
  for (size_t t = 0; t < triangles; ++t) pairs[t] = {static_cast<uint32_t>(t), static_cast<uint32_t>(t)};
  return pairs;
}

std::optional<TriangleCorrespondence> FindTriangleCorrespondence(const TriangleMeshView& source,
                                                                 const TriangleMeshView& target,
                                                                 std::span<const VertexPair> markers,
                                                                 const CorrespondenceOptions& options,
                                                                 std::string* error) {
  const auto fail = [&](std::string why) -> std::optional<TriangleCorrespondence> {
    if (error) *error = std::move(why);
    return std::nullopt;
  };
  for (const std::string& why : {CheckMesh(source, "source"), CheckMesh(target, "target")}) {
    if (!why.empty()) return fail(why);
  }
  if (markers.empty()) return fail("the correspondence needs at least one marker pair");
  const size_t nt = target.positions.size() / 3;
  for (size_t l = 0; l < markers.size(); ++l) {
    if (markers[l].source >= source.positions.size() / 3 || markers[l].target >= nt)
      return fail("marker pair " + std::to_string(l) + " (" + std::to_string(markers[l].source) + ", " +
                  std::to_string(markers[l].target) + ") is out of range");
  }
  const double cos_max = std::cos(options.max_normal_angle_rad);
  // In units of the target's bounding-box diagonal, so that the weights do not depend on the unit.
  const double diagonal = Diagonal(target.positions);
  if (!(diagonal > 0)) return fail("target: no extent");
  std::vector<float> scaled_source(source.positions.begin(), source.positions.end());
  for (float& x : scaled_source) x = static_cast<float>(x / diagonal);
  const TriangleMeshView scaled{scaled_source, source.triangles};
  std::vector<Vec3d> target_points(nt);
  for (size_t v = 0; v < nt; ++v) target_points[v] = At(target.positions, v) / diagonal;
  const std::vector<Vec3d> target_normals = VertexNormals(target.positions, nt, target.triangles);
  const PointTree target_vertices(target_points);
  const CorrespondenceSolve solve(scaled, markers, target_points, options);
  std::vector<Vec3d> y, closest;
  for (const double wc : options.closest_weights) {
    if (wc > 0) {
      closest = ClosestCompatible(y, VertexNormals(y, y.size(), source.triangles), target_vertices, target_normals, cos_max);
    }
    y = solve.Solve(wc, closest, error);
    if (y.empty()) return std::nullopt;
  }
  TriangleCorrespondence result;
  result.deformed_source.resize(3 * y.size());
  for (size_t v = 0; v < y.size(); ++v) {
    uint32_t index;
    double d2;
    target_vertices.Nearest(y[v], 1, &index, &d2);
    result.mean_fit_distance += std::sqrt(d2) * diagonal / static_cast<double>(y.size());
    for (int c = 0; c < 3; ++c) result.deformed_source[3 * v + static_cast<size_t>(c)] = static_cast<float>(y[v][c] * diagonal);
  }
  std::vector<Vec3d> sc, sn, tc, tn;
  CentroidsAndNormals(y, source.triangles, sc, sn);
  CentroidsAndNormals(target_points, target.triangles, tc, tn);
  const PointTree source_tree(sc), target_tree(tc);
  const double max_distance = options.max_centroid_distance;
  for (size_t s = 0; s < sc.size(); ++s) {
    const uint32_t t = MatchTriangle(target_tree, tn, sc[s], sn[s], cos_max, max_distance, true);
    if (t == UINT32_MAX) ++result.unmatched_source;
    else result.pairs.emplace_back(static_cast<uint32_t>(s), t);
  }
  for (size_t t = 0; t < tc.size(); ++t) {
    const uint32_t s = MatchTriangle(source_tree, sn, tc[t], tn[t], cos_max, max_distance, false);
    result.pairs.emplace_back(s, static_cast<uint32_t>(t));
  }
  std::sort(result.pairs.begin(), result.pairs.end());
  result.pairs.erase(std::unique(result.pairs.begin(), result.pairs.end()), result.pairs.end());
  return result;
}

struct DeformationTransfer::State {
  std::vector<uint32_t> source_triangles;
  std::vector<float> source_reference;
  std::vector<float> target_reference;
  std::vector<uint32_t> target_triangles;
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  std::vector<VertexPair> markers;
  std::vector<Coefficients> coefficients;  // per target triangle
  std::vector<int32_t> slot;               // per target vertex, -1 when fixed
  int32_t v4_base = 0;
  Eigen::MatrixX3d fixed_rhs;              // -K_{free,fixed} x_fixed, constant
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;

  int32_t Slot(size_t t, int k) const { return k < 3 ? slot[target_triangles[3 * t + static_cast<size_t>(k)]] : v4_base + static_cast<int32_t>(t); }
};

DeformationTransfer::DeformationTransfer(std::unique_ptr<State> state) : state_(std::move(state)) {}
DeformationTransfer::DeformationTransfer(DeformationTransfer&&) noexcept = default;
DeformationTransfer& DeformationTransfer::operator=(DeformationTransfer&&) noexcept = default;
DeformationTransfer::~DeformationTransfer() = default;

size_t DeformationTransfer::unknowns() const { return static_cast<size_t>(state_->fixed_rhs.rows()); }
size_t DeformationTransfer::target_vertex_count() const { return state_->slot.size(); }

std::optional<DeformationTransfer> DeformationTransfer::Factor(const TriangleMeshView& source_reference,
                                                               const TriangleMeshView& target_reference,
                                                               std::vector<std::pair<uint32_t, uint32_t>> pairs,
                                                               std::span<const VertexPair> markers, std::string* error) {
  const auto fail = [&](std::string why) -> std::optional<DeformationTransfer> {
    if (error) *error = std::move(why);
    return std::nullopt;
  };
  for (const std::string& why : {CheckMesh(source_reference, "source"), CheckMesh(target_reference, "target")}) {
    if (!why.empty()) return fail(why);
  }
  auto s = std::make_unique<State>();
  s->source_triangles.assign(source_reference.triangles.begin(), source_reference.triangles.end());
  s->source_reference.assign(source_reference.positions.begin(), source_reference.positions.end());
  s->target_reference.assign(target_reference.positions.begin(), target_reference.positions.end());
  s->target_triangles.assign(target_reference.triangles.begin(), target_reference.triangles.end());
  s->markers.assign(markers.begin(), markers.end());
  const size_t nv = target_reference.positions.size() / 3, faces = target_reference.triangles.size() / 3;
  const size_t source_faces = source_reference.triangles.size() / 3;
  std::vector<uint8_t> paired(faces, 0);
  for (const auto& [st, tt] : pairs) {
    if (st >= source_faces || tt >= faces)
      return fail("triangle pair (" + std::to_string(st) + ", " + std::to_string(tt) + ") is out of range");
    paired[tt] = 1;
  }
  for (const VertexPair& m : markers) {
    if (m.source >= source_reference.positions.size() / 3 || m.target >= nv)
      return fail("marker pair (" + std::to_string(m.source) + ", " + std::to_string(m.target) + ") is out of range");
  }
  if (const auto it = std::find(paired.begin(), paired.end(), 0); it != paired.end())
    return fail("target triangle " + std::to_string(it - paired.begin()) + " has no source triangle");
  s->pairs = std::move(pairs);
  s->coefficients.resize(faces);
  for (size_t t = 0; t < faces; ++t) {
    if (!TriangleCoefficients(target_reference.positions, target_reference.triangles, t, s->coefficients[t]))
      return fail("target triangle " + std::to_string(t) + " is degenerate");
  }
  // One vertex per connected component (its lowest) is fixed: translations are free otherwise.
  std::vector<uint32_t> parent(nv);
  std::iota(parent.begin(), parent.end(), 0u);
  const auto root = [&](uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (size_t i = 0; i < target_reference.triangles.size(); i += 3) {
    for (size_t c = 1; c < 3; ++c) {
      const uint32_t a = root(target_reference.triangles[i]), b = root(target_reference.triangles[i + c]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  s->slot.assign(nv, 0);
  int32_t next = 0;
  for (uint32_t v = 0; v < nv; ++v) s->slot[v] = root(v) == v ? -1 : next++;
  s->v4_base = next;
  const int32_t unknowns = next + static_cast<int32_t>(faces);
  Triplets entries;
  s->fixed_rhs = Eigen::MatrixX3d::Zero(unknowns, 3);
  for (const auto& [st, tt] : s->pairs) {
    const Coefficients& c = s->coefficients[tt];
    const Eigen::Matrix4d block = c.transpose() * c;
    for (int i = 0; i < 4; ++i) {
      const int32_t si = s->Slot(tt, i);
      if (si < 0) continue;
      for (int j = 0; j < 4; ++j) {
        const int32_t sj = s->Slot(tt, j);
        if (sj >= 0) entries.emplace_back(si, sj, block(i, j));
        else s->fixed_rhs.row(si) -= block(i, j) * At(target_reference.positions, s->target_triangles[3 * tt + static_cast<size_t>(j)]).transpose();
      }
    }
  }
  Eigen::SparseMatrix<double> normal(unknowns, unknowns);
  normal.setFromTriplets(entries.begin(), entries.end());
  s->ldlt.compute(normal);
  if (s->ldlt.info() != Eigen::Success) return fail("the transfer system could not be factored");
  return DeformationTransfer(std::move(s));
}

void DeformationTransfer::Transfer(std::span<const float> source_posed, std::span<float> target_posed) const {
  const State& s = *state_;
  const DeformationGradients g = ComputeDeformationGradients(s.source_reference, source_posed, s.source_triangles);
  Eigen::MatrixX3d rhs = s.fixed_rhs;
  for (const auto& [st, tt] : s.pairs) {
    const Coefficients& c = s.coefficients[tt];
    const Eigen::Matrix<double, 4, 3> contribution = c.transpose() * g.gradients[st].transpose();  // slot x coordinate
    for (int k = 0; k < 4; ++k) {
      if (const int32_t slot = s.Slot(tt, k); slot >= 0) rhs.row(slot) += contribution.row(k);
    }
  }
  const Eigen::MatrixX3d x = s.ldlt.solve(rhs);
  const size_t nv = s.slot.size();
  std::vector<Vec3d> y(nv);
  for (size_t v = 0; v < nv; ++v) y[v] = s.slot[v] < 0 ? At(s.target_reference, v) : Vec3d(x.row(s.slot[v]).transpose());
  Vec3d shift = Vec3d::Zero();
  for (const VertexPair& m : s.markers) {
    shift += (At(source_posed, m.source) - At(s.source_reference, m.source)) - (y[m.target] - At(s.target_reference, m.target));
  }
  if (!s.markers.empty()) shift /= static_cast<double>(s.markers.size());
  for (size_t v = 0; v < nv; ++v) {
    for (int c = 0; c < 3; ++c) target_posed[3 * v + static_cast<size_t>(c)] = static_cast<float>(y[v][c] + shift[c]);
  }
}

GradientAgreement DeformationTransfer::Agreement(std::span<const float> source_posed, std::span<const float> target_posed) const {
  const State& s = *state_;
  const DeformationGradients sg = ComputeDeformationGradients(s.source_reference, source_posed, s.source_triangles);
  const DeformationGradients tg = ComputeDeformationGradients(s.target_reference, target_posed, s.target_triangles);
  std::vector<double> relative;
  for (const auto& [st, tt] : s.pairs) {
    relative.push_back((sg.gradients[st] - tg.gradients[tt]).norm() / sg.gradients[st].norm());
  }
  GradientAgreement a;
  if (relative.empty()) return a;
  a.mean = std::accumulate(relative.begin(), relative.end(), 0.0) / static_cast<double>(relative.size());
  a.max = *std::max_element(relative.begin(), relative.end());
  std::nth_element(relative.begin(), relative.begin() + static_cast<std::ptrdiff_t>(relative.size() / 2), relative.end());
  a.median = relative[relative.size() / 2];
  return a;
}

}  // namespace mocap::body
