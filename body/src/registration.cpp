// SPDX-License-Identifier: MIT
#include "mocap/body/registration.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <unordered_map>
#include <unordered_set>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "point_tree.h"

namespace mocap::body {
namespace {

using Vec3d = Eigen::Vector3d;
using Clock = std::chrono::steady_clock;
using internal::PointTree;

constexpr size_t kNeighbours = 16;           // a cloud point's neighbourhood (normals, borders)
constexpr double kBorderGapRad = 0.75 * std::numbers::pi;  // 135 degrees, see registration.h
constexpr size_t kCandidates = 8;            // nearest target points tried for a compatible one
constexpr double kProximal = 1e-8;           // |X - X_prev|^2 weight: keeps parts without data definite

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

std::vector<Vec3d> Points(std::span<const float> xyz) {
  std::vector<Vec3d> out(xyz.size() / 3);
  for (size_t i = 0; i < out.size(); ++i) out[i] = Vec3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  return out;
}

// Area-weighted vertex normals (not normalized; zero for a vertex on no triangle).
std::vector<Vec3d> VertexNormals(const std::vector<Vec3d>& p, std::span<const uint32_t> triangles) {
  std::vector<Vec3d> n(p.size(), Vec3d::Zero());
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    const Vec3d a = (p[triangles[t + 1]] - p[triangles[t]]).cross(p[triangles[t + 2]] - p[triangles[t]]);
    for (size_t c = 0; c < 3; ++c) n[triangles[t + c]] += a;
  }
  return n;
}

// The vertices on an edge that only one triangle has.
std::vector<uint8_t> MeshBorder(size_t vertices, std::span<const uint32_t> triangles) {
  std::unordered_map<uint64_t, uint32_t> uses;
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    for (size_t c = 0; c < 3; ++c) {
      const uint32_t a = triangles[t + c], b = triangles[t + (c + 1) % 3];
      ++uses[(uint64_t{std::min(a, b)} << 32) | std::max(a, b)];
    }
  }
  std::vector<uint8_t> border(vertices, 0);
  for (const auto& [edge, count] : uses) {
    if (count == 1) border[edge >> 32] = border[edge & 0xffffffffu] = 1;
  }
  return border;
}

// What the correspondence search knows of the target, in normalized coordinates.
struct PreparedTarget {
  std::unique_ptr<PointTree> tree;
  std::vector<Vec3d> normals;  // unit, or zero where unknown
  bool oriented = false;       // normals given or from triangles (their sign means something)
  std::vector<uint8_t> border;
};

// Normals (given, from triangles, else by PCA of the neighbours) and borders (mesh edges with
// one triangle, else the angular gap of the neighbours in the tangent plane).
PreparedTarget PrepareTarget(std::vector<Vec3d> points, const RegistrationTarget& target) {
  PreparedTarget t;
  const size_t n = points.size();
  if (!target.normals.empty()) {
    t.normals = Points(target.normals);
  } else if (!target.triangles.empty()) {
    t.normals = VertexNormals(points, target.triangles);
  }
  t.oriented = !t.normals.empty();
  t.tree = std::make_unique<PointTree>(std::move(points));
  if (!target.triangles.empty()) t.border = MeshBorder(n, target.triangles);
  if (t.normals.empty()) t.normals.assign(n, Vec3d::Zero());
  for (Vec3d& v : t.normals) {
    if (v.norm() > 0) v.normalize();
  }
  if (!target.triangles.empty()) return t;
  t.border.assign(n, 0);
  std::array<uint32_t, kNeighbours> index;
  std::array<double, kNeighbours> d2;
  std::vector<double> angles;
  for (size_t i = 0; i < n; ++i) {
    const Vec3d& p = t.tree->point(i);
    const size_t found = t.tree->Nearest(p, kNeighbours, index.data(), d2.data());
    if (!t.oriented) {
      Vec3d mean = Vec3d::Zero();
      for (size_t k = 0; k < found; ++k) mean += t.tree->point(index[k]);
      mean /= static_cast<double>(found);
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (size_t k = 0; k < found; ++k) cov += (t.tree->point(index[k]) - mean) * (t.tree->point(index[k]) - mean).transpose();
      t.normals[i] = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(0);
    }
    const Vec3d& normal = t.normals[i];
    if (normal.squaredNorm() == 0 || found < 4) continue;
    const Vec3d u = normal.unitOrthogonal(), w = normal.cross(u);
    angles.clear();
    for (size_t k = 0; k < found; ++k) {
      const Vec3d d = t.tree->point(index[k]) - p;
      if (d.squaredNorm() > 0) angles.push_back(std::atan2(d.dot(w), d.dot(u)));
    }
    std::sort(angles.begin(), angles.end());
    double gap = angles.empty() ? 2 * std::numbers::pi : angles.front() + 2 * std::numbers::pi - angles.back();
    for (size_t k = 1; k < angles.size(); ++k) gap = std::max(gap, angles[k] - angles[k - 1]);
    t.border[i] = gap > kBorderGapRad;
  }
  return t;
}

// Centroid and covariance of a surface: area-weighted triangle centroids for a mesh, the points
// of a cloud.
struct Moments {
  Vec3d centroid = Vec3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
};

Moments SurfaceMoments(const std::vector<Vec3d>& p, std::span<const uint32_t> triangles) {
  std::vector<std::pair<Vec3d, double>> samples;
  if (triangles.empty()) {
    for (const Vec3d& v : p) samples.emplace_back(v, 1.0);
  } else {
    for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
      const Vec3d &a = p[triangles[t]], &b = p[triangles[t + 1]], &c = p[triangles[t + 2]];
      samples.emplace_back((a + b + c) / 3, (b - a).cross(c - a).norm());
    }
  }
  Moments m;
  double total = 0;
  for (const auto& [v, w] : samples) {
    m.centroid += w * v;
    total += w;
  }
  m.centroid /= total;
  for (const auto& [v, w] : samples) m.covariance += w * (v - m.centroid) * (v - m.centroid).transpose();
  m.covariance /= total;
  return m;
}

double MeanNearestDistance(const PointTree& tree, const std::vector<Vec3d>& p, const Eigen::Matrix4d& m) {
  const size_t step = std::max<size_t>(1, p.size() / 2000);
  double sum = 0;
  size_t count = 0;
  for (size_t i = 0; i < p.size(); i += step) {
    uint32_t index;
    double d2;
    tree.Nearest((m * p[i].homogeneous()).head<3>(), 1, &index, &d2);
    sum += std::sqrt(d2);
    ++count;
  }
  return sum / static_cast<double>(count);
}

// Centroids, scale from the covariances' traces, and the principal axes matched with the signs
// (a proper rotation) that bring the template nearest to the target.
Eigen::Matrix4d PrincipalAxesAlignment(const std::vector<Vec3d>& source, std::span<const uint32_t> source_triangles,
                                       const std::vector<Vec3d>& target_points, std::span<const uint32_t> target_triangles,
                                       const PointTree& tree) {
  const Moments s = SurfaceMoments(source, source_triangles), t = SurfaceMoments(target_points, target_triangles);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(s.covariance), et(t.covariance);
  const double scale = std::sqrt(t.covariance.trace() / s.covariance.trace());
  const double handedness = es.eigenvectors().determinant() * et.eigenvectors().determinant();
  Eigen::Matrix4d best = Eigen::Matrix4d::Identity();
  double best_distance = INFINITY;
  for (const double s0 : {1.0, -1.0}) {
    for (const double s1 : {1.0, -1.0}) {
      const Eigen::Vector3d signs(s0, s1, s0 * s1 * handedness);
      const Eigen::Matrix3d r = et.eigenvectors() * signs.asDiagonal() * es.eigenvectors().transpose();
      Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
      m.topLeftCorner<3, 3>() = scale * r;
      m.topRightCorner<3, 1>() = t.centroid - scale * r * s.centroid;
      if (const double d = MeanNearestDistance(tree, source, m); d < best_distance) {
        best_distance = d;
        best = m;
      }
    }
  }
  return best;
}

// Umeyama's similarity from the marker pairs; nullopt when they span no plane (fewer than 3, or
// on one line).
std::optional<Eigen::Matrix4d> MarkerAlignment(const std::vector<Vec3d>& source, const PointTree& tree,
                                               std::span<const MarkerPair> markers) {
  if (markers.size() < 3) return std::nullopt;
  Eigen::Matrix3Xd from(3, markers.size()), to(3, markers.size());
  for (size_t l = 0; l < markers.size(); ++l) {
    from.col(static_cast<Eigen::Index>(l)) = source[markers[l].template_vertex];
    to.col(static_cast<Eigen::Index>(l)) = tree.point(markers[l].target_index);
  }
  const Eigen::Matrix3Xd centred = from.colwise() - from.rowwise().mean();
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(centred);
  if (svd.singularValues()[1] <= 1e-9 * svd.singularValues()[0]) return std::nullopt;
  return Eigen::Matrix4d(Eigen::umeyama(from, to, true));
}

// The unique edges of the triangles, as (low, high) pairs.
std::vector<std::pair<uint32_t, uint32_t>> Edges(std::span<const uint32_t> triangles) {
  std::unordered_set<uint64_t> seen;
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    for (size_t c = 0; c < 3; ++c) {
      const uint32_t a = std::min(triangles[t + c], triangles[t + (c + 1) % 3]);
      const uint32_t b = std::max(triangles[t + c], triangles[t + (c + 1) % 3]);
      if (seen.insert((uint64_t{a} << 32) | b).second) edges.emplace_back(a, b);
    }
  }
  return edges;
}

std::string CheckInputs(std::span<const float> template_positions, std::span<const uint32_t> template_triangles,
                        const RegistrationTarget& target, std::span<const MarkerPair> markers) {
  const size_t v = template_positions.size() / 3, p = target.positions.size() / 3;
  if (template_positions.size() % 3 || template_triangles.size() % 3 || target.positions.size() % 3 ||
      target.triangles.size() % 3)
    return "positions and triangles must hold 3 values per element";
  if (template_triangles.empty()) return "the template has no triangles";
  if (p < 4) return "the target has fewer than 4 points";
  if (!target.normals.empty() && target.normals.size() != target.positions.size())
    return "the target has " + std::to_string(target.normals.size() / 3) + " normals for " + std::to_string(p) + " points";
  for (const float x : template_positions) {
    if (!std::isfinite(x)) return "a template position is not finite";
  }
  for (const float x : target.positions) {
    if (!std::isfinite(x)) return "a target position is not finite";
  }
  for (const uint32_t i : template_triangles) {
    if (i >= v) return "template triangle vertex " + std::to_string(i) + " out of range";
  }
  for (const uint32_t i : target.triangles) {
    if (i >= p) return "target triangle vertex " + std::to_string(i) + " out of range";
  }
  for (size_t l = 0; l < markers.size(); ++l) {
    if (markers[l].template_vertex >= v || markers[l].target_index >= p)
      return "marker " + std::to_string(l) + " (" + std::to_string(markers[l].template_vertex) + ", " +
             std::to_string(markers[l].target_index) + ") is out of range";
  }
  return {};
}

// The closed-form steps of one registration: the fixed parts of the system and the unknowns.
class Registration {
 public:
  Registration(std::vector<Vec3d> vertices, std::span<const uint32_t> triangles, const PreparedTarget& target,
               std::span<const MarkerPair> markers, const RegistrationOptions& options)
      : v_(std::move(vertices)),
        triangles_(triangles),
        edges_(Edges(triangles)),
        target_(target),
        markers_(markers),
        options_(options),
        x_(Eigen::MatrixXd::Zero(4 * static_cast<Eigen::Index>(v_.size()), 3)) {
    for (size_t i = 0; i < v_.size(); ++i) x_.block<3, 3>(4 * static_cast<Eigen::Index>(i), 0).setIdentity();
    Eigen::AlignedBox3d box;
    for (const Vec3d& p : v_) box.extend(p);
    reject_distance_ = options.max_distance * box.diagonal().norm();
  }

  // One closest-point update and solve, with a new factorization at the start of a stage or when
  // the accepted correspondences changed for more than options.refactor_fraction of the vertices.
  bool Step(const RegistrationStage& stage, bool new_stage, RegistrationStageReport& report, double& change);
  std::vector<Vec3d> Deformed() const;

 private:
  size_t FindCorrespondences(const std::vector<Vec3d>& y);
  Eigen::SparseMatrix<double> NormalMatrix(const RegistrationStage& stage) const;

  std::vector<Vec3d> v_;  // the aligned template (normalized coordinates)
  std::span<const uint32_t> triangles_;
  std::vector<std::pair<uint32_t, uint32_t>> edges_;
  const PreparedTarget& target_;
  std::span<const MarkerPair> markers_;
  const RegistrationOptions& options_;
  double reject_distance_ = 0;
  Eigen::MatrixXd x_;                // 4V x 3
  std::vector<Vec3d> u_;             // correspondence of each vertex
  std::vector<uint8_t> accepted_;
  std::vector<uint8_t> factored_;    // the accepted_ of the current factorization
  static constexpr uint32_t kNone = UINT32_MAX;
  std::vector<uint32_t> candidate_;  // the compatible target point found for each vertex, or kNone
  std::vector<double> distance_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
  bool analysed_ = false;
};

std::vector<Vec3d> Registration::Deformed() const {
  std::vector<Vec3d> y(v_.size());
  for (size_t i = 0; i < v_.size(); ++i)
    y[i] = x_.block<4, 3>(4 * static_cast<Eigen::Index>(i), 0).transpose() * v_[i].homogeneous();
  return y;
}

size_t Registration::FindCorrespondences(const std::vector<Vec3d>& y) {
  const std::vector<Vec3d> normals = VertexNormals(y, triangles_);
  const double cos_max = std::cos(options_.max_normal_angle_rad);
  u_.assign(v_.size(), Vec3d::Zero());
  accepted_.assign(v_.size(), 0);
  candidate_.assign(v_.size(), kNone);
  distance_.assign(v_.size(), 0.0);
  size_t accepted = 0;
  std::array<uint32_t, kCandidates> index;
  std::array<double, kCandidates> d2;
  for (size_t i = 0; i < v_.size(); ++i) {
    const size_t found = target_.tree->Nearest(y[i], kCandidates, index.data(), d2.data());
    size_t k = 0;
    if (target_.oriented) {
      const Vec3d n = normals[i].normalized();
      while (k < found && target_.normals[index[k]].dot(n) < cos_max) ++k;
    }
    if (k == found || target_.border[index[k]] || std::sqrt(d2[k]) > reject_distance_) continue;
    candidate_[i] = index[k];
    distance_[i] = std::sqrt(d2[k]);
  }
  // The adaptive rejection: a correspondence much farther than the typical one (in the hole of a
  // scan, a vertex finds the nearest other body part) pulls the wrong way.
  std::vector<double> sorted;
  for (size_t i = 0; i < v_.size(); ++i) {
    if (candidate_[i] != kNone) sorted.push_back(distance_[i]);
  }
  if (sorted.empty()) return 0;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  // (Not below a tenth of max_distance: a template that fits exactly has a median of 0.)
  const double limit = std::max(options_.median_distance_factor * sorted[sorted.size() / 2], 0.1 * reject_distance_);
  for (size_t i = 0; i < v_.size(); ++i) {
    if (candidate_[i] == kNone || distance_[i] > limit) continue;
    const Vec3d& q = target_.tree->point(candidate_[i]);
    const Vec3d& nq = target_.normals[candidate_[i]];
    u_[i] = y[i] + nq * nq.dot(q - y[i]);  // the foot on the tangent plane (q itself without a normal)
    if (nq.squaredNorm() == 0) u_[i] = q;
    accepted_[i] = 1;
    ++accepted;
  }
  return accepted;
}

// alpha^2 (M^T M) (x) G^2 + D^T W D + beta^2 D_L^T D_L + kProximal I: the same pattern on every call
// (every vertex's full 4 x 4 block is stored), so the analysis of the first call serves them all.
Eigen::SparseMatrix<double> Registration::NormalMatrix(const RegistrationStage& stage) const {
  const double g2[4] = {1, 1, 1, options_.gamma * options_.gamma};
  const double a2 = stage.stiffness * stage.stiffness, b2 = stage.marker_weight * stage.marker_weight;
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(16 * edges_.size() + 16 * v_.size());
  const double h2 = options_.no_data_stiffness * options_.no_data_stiffness;
  for (const auto& [i, j] : edges_) {
    const double w = a2 * (accepted_[i] || accepted_[j] ? 1.0 : h2);
    for (int r = 0; r < 4; ++r) {
      const int a = 4 * static_cast<int>(i) + r, b = 4 * static_cast<int>(j) + r;
      entries.emplace_back(a, a, w * g2[r]);
      entries.emplace_back(b, b, w * g2[r]);
      entries.emplace_back(a, b, -w * g2[r]);
      entries.emplace_back(b, a, -w * g2[r]);
    }
  }
  std::vector<double> weight(v_.size(), 0.0);
  for (size_t i = 0; i < v_.size(); ++i) weight[i] = accepted_[i];
  for (const MarkerPair& m : markers_) weight[m.template_vertex] += b2;
  for (size_t i = 0; i < v_.size(); ++i) {
    const Eigen::Vector4d h = v_[i].homogeneous();
    const Eigen::Matrix4d block = weight[i] * h * h.transpose() + kProximal * Eigen::Matrix4d::Identity();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) entries.emplace_back(4 * static_cast<int>(i) + r, 4 * static_cast<int>(i) + c, block(r, c));
    }
  }
  const auto n = 4 * static_cast<Eigen::Index>(v_.size());
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(entries.begin(), entries.end());
  return a;
}

bool Registration::Step(const RegistrationStage& stage, bool new_stage, RegistrationStageReport& report, double& change) {
  const std::vector<Vec3d> y0 = Deformed();
  const size_t accepted = FindCorrespondences(y0);
  size_t changed = 0;
  for (size_t i = 0; i < v_.size() && !new_stage; ++i) changed += accepted_[i] != factored_[i];
  if (new_stage || static_cast<double>(changed) > options_.refactor_fraction * static_cast<double>(v_.size())) {
    const Eigen::SparseMatrix<double> a = NormalMatrix(stage);
    if (!analysed_) {
      ldlt_.analyzePattern(a);
      analysed_ = true;
    }
    ldlt_.factorize(a);
    if (ldlt_.info() != Eigen::Success) return false;
    factored_ = accepted_;
    ++report.factorizations;
  } else {
    // The factor's weights hold: a vertex that lost its correspondence stays where it is, one
    // that found one waits for the next factorization.
    for (size_t i = 0; i < v_.size(); ++i) {
      if (factored_[i] && !accepted_[i]) u_[i] = y0[i];
      accepted_[i] = factored_[i];
    }
  }
  Eigen::MatrixXd rhs = kProximal * x_;
  const double b2 = stage.marker_weight * stage.marker_weight;
  for (size_t i = 0; i < v_.size(); ++i) {
    if (accepted_[i]) rhs.block<4, 3>(4 * static_cast<Eigen::Index>(i), 0) += Eigen::Vector4d(v_[i].homogeneous()) * u_[i].transpose();
  }
  for (const MarkerPair& m : markers_) {
    rhs.block<4, 3>(4 * static_cast<Eigen::Index>(m.template_vertex), 0) +=
        b2 * Eigen::Vector4d(v_[m.template_vertex].homogeneous()) * target_.tree->point(m.target_index).transpose();
  }
  // Over-relaxed: the foot points hold each vertex where it was along the surface, so the plain
  // step slides too little (see registration.h).
  const Eigen::MatrixXd x = x_ + options_.relaxation * (ldlt_.solve(rhs) - x_);
  change = (x - x_).cwiseAbs().maxCoeff();
  x_ = x;
  const std::vector<Vec3d> y = Deformed();
  report.correspondences = accepted;
  report.mean_residual = report.max_residual = report.marker_rms = 0;
  for (size_t i = 0; i < v_.size(); ++i) {
    if (!accepted_[i]) continue;
    const double d = (y[i] - u_[i]).norm();
    report.mean_residual += d;
    report.max_residual = std::max(report.max_residual, d);
  }
  if (accepted) report.mean_residual /= static_cast<double>(accepted);
  for (const MarkerPair& m : markers_) report.marker_rms += (y[m.template_vertex] - target_.tree->point(m.target_index)).squaredNorm();
  if (!markers_.empty()) report.marker_rms = std::sqrt(report.marker_rms / static_cast<double>(markers_.size()));
  return std::isfinite(change);
}

}  // namespace

std::vector<RegistrationStage> DefaultRegistrationStages() {
  return {{50, 20}, {20, 20}, {10, 20}, {5, 20}, {3, 20}, {2, 20}, {1, 20}};
}

std::optional<RegistrationResult> RegisterTemplate(std::span<const float> template_positions,
                                                   std::span<const uint32_t> template_triangles,
                                                   const RegistrationTarget& target, std::span<const MarkerPair> markers,
                                                   const RegistrationOptions& options,
                                                   const std::function<void(int, int)>& progress, std::string* error) {
  const auto fail = [&](std::string why) -> std::optional<RegistrationResult> {
    if (error) *error = std::move(why);
    return std::nullopt;
  };
  if (std::string why = CheckInputs(template_positions, template_triangles, target, markers); !why.empty()) return fail(why);
  const Clock::time_point start = Clock::now();
  // Normalization: the template's centroid to the origin, its bounding-box diagonal to 1.
  std::vector<Vec3d> vertices = Points(template_positions);
  Eigen::AlignedBox3d box;
  Vec3d centre = Vec3d::Zero();
  for (const Vec3d& p : vertices) {
    box.extend(p);
    centre += p;
  }
  centre /= static_cast<double>(vertices.size());
  const double diagonal = box.diagonal().norm();
  if (!(diagonal > 0)) return fail("the template has no extent");
  const double scale = 1.0 / diagonal;
  std::vector<Vec3d> points = Points(target.positions);
  for (Vec3d& p : vertices) p = (p - centre) * scale;
  for (Vec3d& p : points) p = (p - centre) * scale;
  const std::vector<Vec3d> target_points = points;  // PrepareTarget keeps its own copy in the tree
  const PreparedTarget prepared = PrepareTarget(std::move(points), target);
  const std::optional<Eigen::Matrix4d> by_markers = MarkerAlignment(vertices, *prepared.tree, markers);
  const Eigen::Matrix4d aligned =
      by_markers ? *by_markers
                 : PrincipalAxesAlignment(vertices, template_triangles, target_points, target.triangles, *prepared.tree);
  for (Vec3d& p : vertices) p = (aligned * p.homogeneous()).head<3>();

  RegistrationResult result;
  Eigen::Matrix4d normalize = Eigen::Matrix4d::Identity();
  normalize.topLeftCorner<3, 3>() *= scale;
  normalize.topRightCorner<3, 1>() = -scale * centre;
  result.target_from_template = normalize.inverse() * aligned * normalize;
  Registration registration(std::move(vertices), template_triangles, prepared, markers, options);
  result.setup_seconds = Seconds(start);
  const int total = static_cast<int>(options.stages.size()) * options.max_iterations;
  int done = 0;
  for (const RegistrationStage& stage : options.stages) {
    const Clock::time_point stage_start = Clock::now();
    RegistrationStageReport report;
    report.stage = stage;
    for (int it = 0; it < options.max_iterations; ++it) {
      double change = 0;
      if (!registration.Step(stage, it == 0, report, change)) return fail("the registration system could not be factored");
      report.iterations = it + 1;
      if (progress) progress(++done, total);
      if (change < options.epsilon) break;
    }
    done = static_cast<int>(result.stages.size() + 1) * options.max_iterations;
    report.mean_residual *= diagonal;
    report.max_residual *= diagonal;
    report.marker_rms *= diagonal;
    report.seconds = Seconds(stage_start);
    result.stages.push_back(report);
  }
  const std::vector<Vec3d> y = registration.Deformed();
  result.positions.resize(3 * y.size());
  for (size_t i = 0; i < y.size(); ++i) {
    uint32_t index;
    double d2;
    prepared.tree->Nearest(y[i], 1, &index, &d2);
    result.mean_distance += std::sqrt(d2) * diagonal;
    result.max_distance = std::max(result.max_distance, std::sqrt(d2) * diagonal);
    const Vec3d p = y[i] * diagonal + centre;
    for (int c = 0; c < 3; ++c) result.positions[3 * i + static_cast<size_t>(c)] = static_cast<float>(p[c]);
  }
  result.mean_distance /= static_cast<double>(y.size());
  result.seconds = Seconds(start);
  return result;
}

}  // namespace mocap::body
