// SPDX-License-Identifier: MIT
// Fitting a SCAPE body to silhouettes (silhouette_fit.h).
#include "mocap/body/silhouette_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <tuple>

#include "mocap/body/body_raster.h"
#include "nearest_seed.h"

namespace mocap::body {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kContourPixels = 1.5;   // a rim vertex this near the rendered boundary is on the contour
constexpr double kMaxRotationStep = 0.2; // radians per step
constexpr double kDamping = 1e-4;        // Marquardt: of the normal matrix's diagonal
constexpr double kConverged = 1e-4;      // relative energy improvement that counts
constexpr int kPatience = 2;
constexpr double kPosePriorPerLevel = 3;  // the pose prior's weight grows by this per coarser level             // steps without one that end a level (matches change discretely)

// A mesh edge and the (one or two) triangles beside it.
struct MeshEdge {
  uint32_t a = 0, b = 0;
  int64_t left = -1, right = -1;
};

std::vector<MeshEdge> MeshEdges(std::span<const uint32_t> triangles) {
  struct Half {
    uint64_t key;
    int64_t triangle;
  };
  std::vector<Half> halves;
  for (size_t k = 0; 3 * k + 2 < triangles.size(); ++k) {
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = triangles[3 * k + c], b = triangles[3 * k + (c + 1) % 3];
      halves.push_back({(uint64_t{std::min(a, b)} << 32) | std::max(a, b), static_cast<int64_t>(k)});
    }
  }
  std::sort(halves.begin(), halves.end(), [](const Half& x, const Half& y) { return x.key < y.key; });
  std::vector<MeshEdge> edges;
  for (size_t i = 0; i < halves.size();) {
    size_t j = i;
    while (j < halves.size() && halves[j].key == halves[i].key) ++j;
    // Three or more triangles on an edge (non-manifold): its first two stand for it.
    edges.push_back({static_cast<uint32_t>(halves[i].key >> 32), static_cast<uint32_t>(halves[i].key & 0xffffffffu),
                     halves[i].triangle, j - i > 1 ? halves[i + 1].triangle : -1});
    i = j;
  }
  return edges;
}

size_t PixelIndex(const BodyImage& image, int32_t x, int32_t y) {
  return static_cast<size_t>(y) * static_cast<size_t>(image.width) + static_cast<size_t>(x);
}

// The pixel of a point (level pixels), clamped into the image.
std::pair<int32_t, int32_t> ClampedPixel(const Vec2& p, int32_t width, int32_t height) {
  const auto clamp = [](double x, int32_t n) {
    if (!(x >= 0)) return 0;
    return static_cast<int32_t>(std::min<double>(n - 1, std::floor(x)));
  };
  return {clamp(p.x(), width), clamp(p.y(), height)};
}

// One view at one resolution: the reduced mask, its boundary points (full-resolution pixels) and
// the feature transform onto its boundary pixels.
struct ViewLevel {
  const Camera* camera = nullptr;  // full resolution
  Camera level_camera;
  double scale = 1;                // level pixels per full-resolution pixel
  BodyImage mask;
  std::vector<Vec2> points;              // boundary midpoints, full-resolution pixels
  std::vector<uint32_t> point_pixel;     // per point: its body pixel (level index)
  std::vector<uint32_t> first_point;     // per boundary pixel id: its points [first, next first)
  std::vector<int32_t> nearest_boundary; // per level pixel: the nearest boundary pixel id
};

ViewLevel MakeViewLevel(const SilhouetteView& view, int32_t factor) {
  ViewLevel level;
  level.camera = &view.camera;
  level.scale = 1.0 / factor;
  level.level_camera = view.camera.Scaled(level.scale);
  level.mask = factor == 1 ? view.mask : DownsampleMask(view.mask, factor);
  const BodyImage& m = level.mask;  // the level camera's size: both round up
  std::vector<int32_t> seeds(m.pixels.size(), -1);
  const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
  for (int32_t y = 0; y < m.height; ++y) {
    for (int32_t x = 0; x < m.width; ++x) {
      if (!m.at(x, y)) continue;
      const auto before = static_cast<uint32_t>(level.points.size());
      for (int n = 0; n < 4; ++n) {
        const int32_t nx = x + dx[n], ny = y + dy[n];
        // The image's border is not the body's: no points there.
        if (nx < 0 || ny < 0 || nx >= m.width || ny >= m.height || m.at(nx, ny)) continue;
        const Vec2 mid(x + 0.5 + 0.5 * dx[n], y + 0.5 + 0.5 * dy[n]);
        level.points.push_back(mid / level.scale);
        level.point_pixel.push_back(static_cast<uint32_t>(PixelIndex(m, x, y)));
      }
      if (level.points.size() == before) continue;
      seeds[PixelIndex(m, x, y)] = static_cast<int32_t>(level.first_point.size());
      level.first_point.push_back(before);
    }
  }
  level.first_point.push_back(static_cast<uint32_t>(level.points.size()));
  level.nearest_boundary = internal::NearestSeeds(m.width, m.height, seeds);
  return level;
}

// A residual p - target (full-resolution pixels) with its weight, p = (1 - t) p_a + t p_b (a
// point of a contour edge, or a vertex: a = b, t = 0).
struct Match {
  const Camera* camera;  // the view's, full resolution
  uint32_t a, b;
  double t;
  Vec2 target;
  double weight;
};

struct Contour;

// The state of the unknowns and the body it places.
struct State {
  VectorXd beta;
  VectorXd theta;  // the fitted joints' turns (3 each), empty when the pose is fixed
  Mat3 rotation = Mat3::Identity();
  Vec3 translation = Vec3::Zero();
};

// A stage's unknowns beside the placement: the first `count` coefficients of beta, or theta.
enum class Unknowns : uint8_t { kShape, kPose };

// Which fitted joints move each vertex, and where each fitted joint turns (pose stages).
struct PoseRig {
  std::vector<uint32_t> first, joints;      // per vertex v: joints[first[v] .. first[v + 1]), ascending
  std::vector<std::vector<uint32_t>> rings; // per fitted joint: the vertices between its subtree and the rest
};

// A stage's body at a state, unplaced (#V x 3), and its derivatives with respect to the stage's
// unknowns: for beta, the shape space's columns (3V x at least `count`); for theta, a rigid turn
// of each fitted joint's subtree about its centre (the mean of its ring in y) and about the axes
// of the parent's world frame:  d y_v / d theta_j = -[y_v - centre_j]x W_parent(j).
struct Linear {
  Unknowns unknowns = Unknowns::kShape;
  Index count = 0;
  std::vector<double> y;
  const MatrixXd* columns = nullptr;  // beta
  const PoseRig* rig = nullptr;       // theta
  std::vector<Vec3> centres;          // per fitted joint
  std::vector<Mat3> axes;             // per fitted joint: W_parent
};

// The derivatives of one vertex of a Linear's body: the unknowns it depends on (ascending) and
// d y_v / d those (3 x columns).
struct VertexDerivative {
  std::vector<Index> columns;
  Eigen::Matrix<double, 3, Eigen::Dynamic> block;
};

class Fitter {
 public:
  Fitter(std::span<const uint32_t> triangles, std::span<const double> variances, Index component_count,
         const Vec3& centre, const SilhouetteFitOptions& options, double pose_prior_weight = 0)
      : triangles_(triangles),
        options_(options),
        edges_(MeshEdges(triangles)),
        centre_(centre),
        pose_prior_weight_(pose_prior_weight) {
    inverse_variance_.resize(component_count);
    for (Index i = 0; i < component_count; ++i) {
      const double v = static_cast<size_t>(i) < variances.size() ? variances[static_cast<size_t>(i)] : 0.0;
      inverse_variance_[i] = 1.0 / std::max(v, 1e-12);
    }
  }

  const Vec3& centre() const { return centre_; }

  // The body `y` (unplaced) placed by `s` into `x`.
  void Place(const State& s, std::span<const double> y, std::vector<double>& x) const {
    x.resize(y.size());
    for (size_t v = 0; 3 * v < y.size(); ++v) {
      Eigen::Map<Vec3> placed(&x[3 * v]);
      placed = s.rotation * (Eigen::Map<const Vec3>(&y[3 * v]) - centre_) + centre_ + s.translation;
    }
  }

  // The visible contour of `mesh` (projected into a width x height level).
  Contour ContourOf(const ProjectedMesh& mesh, int32_t width, int32_t height) const;
  // Matches of one view for the body at `x` (placed); adds the view's energy to `energy`.
  void MatchView(const ViewLevel& level, std::span<const double> x, std::vector<Match>& matches, double& energy) const;
  // The derivatives of vertex v of `lin`'s body into `out`.
  static void Derivative(const Linear& lin, uint32_t v, VertexDerivative& out);
  // One Gauss-Newton step over the stage's unknowns and the placement, for the body `lin.y`
  // placed at `x`; false when the step is not finite.
  bool Step(State& s, const Linear& lin, std::span<const double> x, const std::vector<Match>& matches) const;
  double InverseVariance(Index i) const { return inverse_variance_[i]; }
  void SetPosePriorWeight(double w) { pose_prior_weight_ = w; }
  double Prior(const State& s) const {
    return options_.prior_weight * (s.beta.array().square() * inverse_variance_.array()).sum() +
           pose_prior_weight_ * s.theta.squaredNorm();
  }

 private:
  std::span<const uint32_t> triangles_;
  const SilhouetteFitOptions& options_;
  std::vector<MeshEdge> edges_;
  VectorXd inverse_variance_;
  Vec3 centre_ = Vec3::Zero();
  double pose_prior_weight_ = 0;
};

// For each pixel, the nearest pixel of the rendered body's outline (a body pixel next to
// background or the image's border), as a pixel index; -1 when nothing was rendered.
std::vector<int32_t> NearestOutlinePixels(const BodyImage& rendered) {
  std::vector<int32_t> seeds(rendered.pixels.size(), -1);
  for (int32_t py = 0; py < rendered.height; ++py) {
    for (int32_t px = 0; px < rendered.width; ++px) {
      if (!rendered.at(px, py)) continue;
      const bool edge = px == 0 || py == 0 || px + 1 == rendered.width || py + 1 == rendered.height ||
                        !rendered.at(px - 1, py) || !rendered.at(px + 1, py) || !rendered.at(px, py - 1) ||
                        !rendered.at(px, py + 1);
      if (edge) seeds[PixelIndex(rendered, px, py)] = static_cast<int32_t>(PixelIndex(rendered, px, py));
    }
  }
  return internal::NearestSeeds(rendered.width, rendered.height, seeds);
}

// The visible contour of a projected body: its vertices, the rim edges between two of them (as
// adjacency lists: the neighbours of v are other[first[v] .. first[v + 1])), and per level pixel
// a contour vertex lying there (-1: none).
struct Contour {
  std::vector<uint8_t> on;
  size_t count = 0;
  std::vector<uint32_t> first, other;
  std::vector<int32_t> at_pixel;
};

Contour Fitter::ContourOf(const ProjectedMesh& mesh, int32_t width, int32_t height) const {
  BodyImage rendered = BlankImage(width, height);
  RasterizeSilhouette(mesh, triangles_, rendered);
  const std::vector<int32_t> nearest_outline = NearestOutlinePixels(rendered);
  // Facing of each triangle: the sign of its projected area (0: not drawable).
  std::vector<int8_t> facing(triangles_.size() / 3, 0);
  for (size_t k = 0; k < facing.size(); ++k) {
    const uint32_t* t = &triangles_[3 * k];
    if (!mesh.drawable[t[0]] || !mesh.drawable[t[1]] || !mesh.drawable[t[2]]) continue;
    const Vec2 e1 = mesh.pixels[t[1]] - mesh.pixels[t[0]], e2 = mesh.pixels[t[2]] - mesh.pixels[t[0]];
    const double area = e1.x() * e2.y() - e1.y() * e2.x();
    facing[k] = static_cast<int8_t>((area > 0) - (area < 0));
  }
  std::vector<uint8_t> rim(mesh.pixels.size(), 0);
  std::vector<std::array<uint32_t, 2>> rim_edges;
  for (const MeshEdge& e : edges_) {
    const int8_t l = facing[static_cast<size_t>(e.left)], r = e.right >= 0 ? facing[static_cast<size_t>(e.right)] : -l;
    if (l == 0 || r == 0 || l == r) continue;
    rim[e.a] = rim[e.b] = 1;
    rim_edges.push_back({e.a, e.b});
  }
  Contour c;
  c.on.assign(mesh.pixels.size(), 0);
  c.at_pixel.assign(rendered.pixels.size(), -1);
  for (uint32_t v = 0; v < rim.size(); ++v) {
    if (!rim[v]) continue;
    const Vec2& p = mesh.pixels[v];
    const bool inside = p.x() >= 0 && p.y() >= 0 && p.x() < width && p.y() < height;
    const auto [px, py] = ClampedPixel(p, width, height);
    if (inside) {
      const int32_t b = nearest_outline[PixelIndex(rendered, px, py)];
      if (b < 0) continue;
      const Vec2 centre((b % width) + 0.5, (b / width) + 0.5);
      if ((centre - p).norm() > kContourPixels) continue;  // a rim hidden behind the body
    }
    c.on[v] = 1;
    ++c.count;
    c.at_pixel[PixelIndex(rendered, px, py)] = static_cast<int32_t>(v);
  }
  c.first.assign(mesh.pixels.size() + 1, 0);
  for (const auto& e : rim_edges) {
    if (c.on[e[0]] && c.on[e[1]]) ++c.first[e[0] + 1], ++c.first[e[1] + 1];
  }
  for (size_t v = 0; v + 1 < c.first.size(); ++v) c.first[v + 1] += c.first[v];
  c.other.resize(c.first.back());
  std::vector<uint32_t> fill(c.first.begin(), c.first.end() - 1);
  for (const auto& e : rim_edges) {
    if (!c.on[e[0]] || !c.on[e[1]]) continue;
    c.other[fill[e[0]]++] = e[1];
    c.other[fill[e[1]]++] = e[0];
  }
  return c;
}

void Fitter::MatchView(const ViewLevel& level, std::span<const double> x, std::vector<Match>& matches,
                       double& energy) const {
  const ProjectedMesh mesh = ProjectMesh(level.level_camera, x);
  const BodyImage& image = level.mask;
  const Contour contour = ContourOf(mesh, image.width, image.height);
  if (contour.count == 0 || level.points.empty()) return;
  // Model to image: each contour vertex to the nearest boundary point.
  const double to_image = 1.0 / static_cast<double>(contour.count);
  for (uint32_t v = 0; v < contour.on.size(); ++v) {
    if (!contour.on[v]) continue;
    const Vec2 p = mesh.pixels[v] / level.scale;
    const auto [px, py] = ClampedPixel(mesh.pixels[v], image.width, image.height);
    const auto b = static_cast<size_t>(level.nearest_boundary[PixelIndex(image, px, py)]);
    Vec2 best = level.points[level.first_point[b]];
    for (uint32_t i = level.first_point[b] + 1; i < level.first_point[b + 1]; ++i) {
      if ((level.points[i] - p).squaredNorm() < (best - p).squaredNorm()) best = level.points[i];
    }
    matches.push_back({level.camera, v, v, 0.0, best, to_image});
    energy += to_image * (p - best).squaredNorm();
  }
  // Image to model: each boundary point to the nearest point of the contour (on an edge at the
  // nearest contour vertex, or the vertex).
  const std::vector<int32_t> nearest_contour = internal::NearestSeeds(image.width, image.height, contour.at_pixel);
  const double to_model = 1.0 / static_cast<double>(level.points.size());
  for (size_t i = 0; i < level.points.size(); ++i) {
    const auto v = static_cast<uint32_t>(nearest_contour[level.point_pixel[i]]);
    const Vec2 q = level.points[i] * level.scale, pv = mesh.pixels[v];
    Match m{level.camera, v, v, 0.0, level.points[i], to_model};
    double d2 = (pv - q).squaredNorm();
    for (uint32_t j = contour.first[v]; j < contour.first[v + 1]; ++j) {
      const Vec2 edge = mesh.pixels[contour.other[j]] - pv;
      const double t = std::clamp(edge.dot(q - pv) / std::max(edge.squaredNorm(), 1e-300), 0.0, 1.0);
      const double e2 = (pv + t * edge - q).squaredNorm();
      if (e2 < d2) d2 = e2, m.b = contour.other[j], m.t = t;
    }
    matches.push_back(m);
    energy += to_model * d2 / (level.scale * level.scale);
  }
}

Mat3 Skew(const Vec3& a) {
  Mat3 s;
  s << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return s;
}

void Fitter::Derivative(const Linear& lin, uint32_t v, VertexDerivative& out) {
  out.columns.clear();
  if (lin.unknowns == Unknowns::kShape) {
    for (Index i = 0; i < lin.count; ++i) out.columns.push_back(i);
    out.block = lin.columns->block(3 * static_cast<Index>(v), 0, 3, lin.count);
    return;
  }
  const PoseRig& rig = *lin.rig;
  const Eigen::Map<const Vec3> y(&lin.y[3 * size_t{v}]);
  out.block.resize(3, 3 * static_cast<Index>(rig.first[v + 1] - rig.first[v]));
  Index at = 0;
  for (uint32_t i = rig.first[v]; i < rig.first[v + 1]; ++i, at += 3) {
    const uint32_t j = rig.joints[i];
    for (Index c = 0; c < 3; ++c) out.columns.push_back(3 * static_cast<Index>(j) + c);
    out.block.middleCols<3>(at) = -Skew(y - lin.centres[j]) * lin.axes[j];
  }
}

bool Fitter::Step(State& s, const Linear& lin, std::span<const double> x, const std::vector<Match>& matches) const {
  const Index active = lin.count, n = active + 6;  // the stage's unknowns, rotation, translation
  MatrixXd h = MatrixXd::Zero(n, n);
  VectorXd g = VectorXd::Zero(n);
  VertexDerivative da, db;
  std::vector<Index> columns;      // of one match: the union of its vertices' unknowns, then the placement's
  std::vector<Index> slot(static_cast<size_t>(active), -1);  // an unknown's place in `columns`
  Eigen::Matrix<double, 2, Eigen::Dynamic> j;
  for (const Match& m : matches) {
    Derivative(lin, m.a, da);
    if (m.t != 0) Derivative(lin, m.b, db);
    columns = da.columns;
    if (m.t != 0 && db.columns != da.columns) {
      for (Index c : db.columns) {
        if (std::find(columns.begin(), columns.end(), c) == columns.end()) columns.push_back(c);
      }
    }
    const auto unknowns = static_cast<Index>(columns.size());
    for (Index c = 0; c < unknowns; ++c) slot[static_cast<size_t>(columns[static_cast<size_t>(c)])] = c;
    for (Index c = 0; c < 6; ++c) columns.push_back(active + c);
    j.setZero(2, unknowns + 6);
    Vec2 p = Vec2::Zero();
    for (const auto& [vertex, w, d] : {std::tuple{m.a, 1 - m.t, &da}, std::tuple{m.b, m.t, &db}}) {
      if (w == 0) continue;
      const Eigen::Map<const Vec3> placed(&x[3 * vertex]), body(&lin.y[3 * vertex]);
      const Mat34& P = m.camera->P;
      const Vec3 hom = P.leftCols<3>() * placed + P.col(3);
      const Vec2 pv(hom.x() / hom.z(), hom.y() / hom.z());
      Eigen::Matrix<double, 2, 3> jp;  // d pixel / d placed position
      jp.row(0) = (P.row(0).head<3>() - pv.x() * P.row(2).head<3>()) / hom.z();
      jp.row(1) = (P.row(1).head<3>() - pv.y() * P.row(2).head<3>()) / hom.z();
      const Eigen::Matrix<double, 2, Eigen::Dynamic> jd = (jp * s.rotation) * d->block;
      for (size_t c = 0; c < d->columns.size(); ++c)
        j.col(slot[static_cast<size_t>(d->columns[c])]) += w * jd.col(static_cast<Index>(c));
      j.middleCols<3>(unknowns) += w * (-jp * Skew(s.rotation * (body - centre_)));  // R <- exp([w]) R
      j.rightCols<3>() += w * jp;
      p += w * pv;
    }
    h(columns, columns) += m.weight * j.transpose() * j;
    g(columns) += m.weight * j.transpose() * (p - m.target);
  }
  const bool shape = lin.unknowns == Unknowns::kShape;
  VectorXd& values = shape ? s.beta : s.theta;
  for (Index i = 0; i < active; ++i) {
    const double weight = shape ? options_.prior_weight * inverse_variance_[i] : pose_prior_weight_;
    h(i, i) += weight;
    g(i) += weight * values[i];
  }
  h.diagonal() *= 1 + kDamping;
  h.diagonal().array() += 1e-12;
  VectorXd delta = -h.ldlt().solve(g);
  if (!delta.allFinite()) return false;
  double turn = delta.segment<3>(active).norm();
  if (!shape) {
    for (Index i = 0; i + 2 < active; i += 3) turn = std::max(turn, delta.segment<3>(i).norm());
  }
  if (turn > kMaxRotationStep) delta *= kMaxRotationStep / turn;
  values.head(active) += delta.head(active);
  const Vec3 w = delta.segment<3>(active);
  if (w.norm() > 0) s.rotation = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * s.rotation;
  s.translation += delta.tail<3>();
  return true;
}

std::vector<ViewLevel> MakeViewLevels(std::span<const SilhouetteView> views, int32_t factor) {
  std::vector<ViewLevel> level;
  for (const SilhouetteView& v : views) level.push_back(MakeViewLevel(v, factor));
  return level;
}

// The energy of the body `x` (placed) over the views of one resolution, per view (without the
// prior), and the matches.
double MatchViews(const Fitter& fitter, const std::vector<ViewLevel>& level, std::span<const double> x,
                  std::vector<Match>& matches, std::vector<double>& view_energy) {
  matches.clear();
  view_energy.assign(level.size(), 0.0);
  double energy = 0;
  for (size_t v = 0; v < level.size(); ++v) {
    fitter.MatchView(level[v], x, matches, view_energy[v]);
    energy += view_energy[v];
  }
  return energy;
}

// Gauss-Newton steps over one stage's unknowns and the placement at one resolution, until
// `iterations` steps or the best energy has not improved by kConverged for kPatience steps; `s`
// ends at the best state seen. body(s) gives the stage's Linear with y at s; derivatives(s, lin)
// fills its columns there (called only before a step).
template <class Body, class Derivatives>
void RunStage(const Fitter& fitter, const std::vector<ViewLevel>& level, int iterations, const Body& body,
              const Derivatives& derivatives, State& s, int& steps) {
  State best = s;
  double best_energy = std::numeric_limits<double>::infinity();
  int stalled = 0;  // steps since the best energy last improved by kConverged
  std::vector<Match> matches;
  std::vector<double> x, view_energy;
  for (int it = 0;; ++it) {
    Linear& lin = body(s);
    fitter.Place(s, lin.y, x);
    const double energy = fitter.Prior(s) + MatchViews(fitter, level, x, matches, view_energy);
    stalled = energy < (1 - kConverged) * best_energy ? 0 : stalled + 1;
    if (energy < best_energy) {
      best_energy = energy;
      best = s;
    }
    if (it == iterations || stalled > kPatience || matches.empty()) break;
    derivatives(s, lin);
    if (!fitter.Step(s, lin, x, matches)) break;
    ++steps;
  }
  s = best;
}

}  // namespace

std::vector<double> SilhouetteFitResult::Positions(const ScapeShapeSpace& space) const {
  std::vector<double> y = space.Positions(beta);
  for (size_t v = 0; 3 * v < y.size(); ++v) {
    Eigen::Map<Vec3> x(&y[3 * v]);
    x = rotation * (x - centre) + centre + translation;
  }
  return y;
}

std::string CheckSilhouetteView(const SilhouetteView& v) {
  if (v.mask.width != v.camera.width || v.mask.height != v.camera.height) {
    return "the image is " + std::to_string(v.mask.width) + " x " + std::to_string(v.mask.height) + ", its camera " +
           std::to_string(v.camera.width) + " x " + std::to_string(v.camera.height);
  }
  const size_t body = v.mask.CountNonzero();
  if (body == 0) return "the silhouette is empty (no nonzero pixel)";
  if (body == v.mask.pixels.size()) return "the silhouette fills the whole image (it has no outline)";
  return "";
}

std::string CheckSilhouetteViews(std::span<const SilhouetteView> views) {
  if (views.empty()) return "no views";
  for (size_t i = 0; i < views.size(); ++i) {
    if (std::string e = CheckSilhouetteView(views[i]); !e.empty()) return "view " + std::to_string(i + 1) + ": " + e;
  }
  return "";
}

namespace {

Vec2 MaskCentroid(const BodyImage& mask) {
  Vec2 sum = Vec2::Zero();
  size_t count = 0;
  for (int32_t y = 0; y < mask.height; ++y) {
    for (int32_t x = 0; x < mask.width; ++x) {
      if (!mask.at(x, y)) continue;
      sum += Vec2(x + 0.5, y + 0.5);
      ++count;
    }
  }
  return count ? Vec2(sum / static_cast<double>(count)) : Vec2(Vec2::Constant(std::numeric_limits<double>::quiet_NaN()));
}

// The translation moving the rendered body's silhouette centroids (or, for a view it misses, its
// projected vertex mean) onto the images': least squares over the views, linearized at the centre.
Vec3 InitialTranslation(std::span<const SilhouetteView> views, std::span<const double> x, std::span<const uint32_t> triangles,
                        const Vec3& centre, int32_t factor) {
  Mat3 normal = Mat3::Zero();
  Vec3 rhs = Vec3::Zero();
  for (const SilhouetteView& view : views) {
    const Camera coarse = view.camera.Scaled(1.0 / factor);
    const ProjectedMesh mesh = ProjectMesh(coarse, x);
    BodyImage rendered = BlankImage(coarse.width, coarse.height);
    RasterizeSilhouette(mesh, triangles, rendered);
    Vec2 model = MaskCentroid(rendered) * factor;
    if (!model.allFinite()) {
      model = Vec2::Zero();
      for (const Vec2& p : mesh.pixels) model += p * factor / static_cast<double>(mesh.pixels.size());
    }
    const Vec2 offset = MaskCentroid(view.mask) - model;
    const Mat34& P = view.camera.P;
    const Vec3 hom = P.leftCols<3>() * centre + P.col(3);
    const Vec2 p(hom.x() / hom.z(), hom.y() / hom.z());
    Eigen::Matrix<double, 2, 3> jp;
    jp.row(0) = (P.row(0).head<3>() - p.x() * P.row(2).head<3>()) / hom.z();
    jp.row(1) = (P.row(1).head<3>() - p.y() * P.row(2).head<3>()) / hom.z();
    if (!offset.allFinite() || !jp.allFinite()) continue;
    normal += jp.transpose() * jp;
    rhs += jp.transpose() * offset;
  }
  normal.diagonal().array() += 1e-9 * normal.trace() + 1e-300;  // one view: its depth stays
  const Vec3 t = normal.ldlt().solve(rhs);
  return t.allFinite() ? t : Vec3::Zero();
}

}  // namespace

namespace {

// Resolutions to use: `requested`, fewer when the coarsest would have below 32 pixels.
int LevelCount(std::span<const SilhouetteView> views, int requested) {
  int levels = std::clamp(requested, 1, 8);
  int32_t smallest = kMaxCameraPixels;
  for (const SilhouetteView& v : views) smallest = std::min(smallest, std::max(v.camera.width, v.camera.height));
  while (levels > 1 && (smallest >> (levels - 1)) < 32) --levels;
  return levels;
}

// Beta coefficients a resolution fits: the coarsest the first third, the finest all of them.
Index ActiveCoefficients(Index k, int level, int levels) {
  return level + 1 == levels ? k : (k * (level + 1) + levels - 1) / levels;
}

std::span<const double> Values(const VectorXd& v) { return {v.data(), static_cast<size_t>(v.size())}; }

// The mean of a body's vertices.
Vec3 VertexMean(std::span<const double> y) {
  const Eigen::Map<const MatrixXd> m(y.data(), 3, static_cast<Index>(y.size() / 3));
  return m.rowwise().mean();
}

// The result's state, per-view IoU (full resolution) and chamfer (at `finest`), and the checks
// that fail a fit; `x` is the state's placed body.
void Conclude(const Fitter& fitter, const State& s, std::span<const double> x, std::span<const SilhouetteView> views,
              const std::vector<ViewLevel>& finest, std::span<const uint32_t> triangles,
              const SilhouetteFitOptions& options, SilhouetteFitResult& result) {
  result.beta.assign(s.beta.data(), s.beta.data() + s.beta.size());
  result.rotation = s.rotation;
  result.translation = s.translation;
  result.centre = fitter.centre();
  std::vector<Match> matches;
  std::vector<double> view_energy;
  MatchViews(fitter, finest, x, matches, view_energy);
  for (size_t v = 0; v < views.size(); ++v) {
    result.iou.push_back(MaskIoU(RenderSilhouette(views[v].camera, x, triangles), views[v].mask));
    result.chamfer_px.push_back(std::sqrt(view_energy[v]));
  }
  for (size_t v = 0; v < views.size() && result.failure.empty(); ++v) {
    if (result.iou[v] < options.min_iou) {
      char text[160];
      std::snprintf(text, sizeof text, "view %zu: the fitted body's silhouette IoU %.3f is below %.3g", v + 1,
                    result.iou[v], options.min_iou);
      result.failure = std::string(text) + " (no body of the model explains the images)";
    }
  }
  for (Index i = 0; i < s.beta.size() && result.failure.empty(); ++i) {
    const double sigma = std::abs(s.beta[i]) * std::sqrt(fitter.InverseVariance(i));
    if (sigma > options.max_sigma) {
      char text[160];
      std::snprintf(text, sizeof text, "shape coefficient %lld lies %.3g standard deviations out (more than %.3g)",
                    static_cast<long long>(i + 1), sigma, options.max_sigma);
      result.failure = text;
    }
  }
  result.ok = result.failure.empty();
}

// The shape stage in `space`: beta's first `active` coefficients and the placement.
void ShapeStage(const Fitter& fitter, const ScapeShapeSpace& space, const std::vector<ViewLevel>& level,
                Index active, int iterations, State& s, int& steps) {
  Linear lin{Unknowns::kShape, active, {}, &space.basis(), nullptr, {}, {}};
  const auto body = [&](const State& state) -> Linear& {
    lin.y = space.Positions(Values(state.beta));
    return lin;
  };
  RunStage(fitter, level, iterations, body, [](const State&, Linear&) {}, s, steps);
}

}  // namespace

SilhouetteFitResult FitSilhouettes(const ScapeShapeSpace& space, std::span<const uint32_t> triangles,
                                   std::span<const double> variances, std::span<const SilhouetteView> views,
                                   const SilhouetteFitOptions& options) {
  SilhouetteFitResult result;
  result.failure = CheckSilhouetteViews(views);
  if (!result.failure.empty()) return result;
  const auto k = static_cast<Index>(space.component_count());
  const Fitter fitter(triangles, variances, k, VertexMean(space.Positions({})), options);
  const int levels = LevelCount(views, options.levels);
  State state;
  state.beta = VectorXd::Zero(k);
  std::vector<double> x;
  fitter.Place(state, space.Positions({}), x);
  state.translation = InitialTranslation(views, x, triangles, fitter.centre(), 1 << (levels - 1));
  std::vector<ViewLevel> level;
  for (int l = 0; l < levels; ++l) {
    level = MakeViewLevels(views, 1 << (levels - 1 - l));
    ShapeStage(fitter, space, level, ActiveCoefficients(k, l, levels), options.iterations, state, result.iterations);
  }
  fitter.Place(state, space.Positions(Values(state.beta)), x);
  Conclude(fitter, state, x, views, level, triangles, options, result);
  return result;
}

std::vector<int32_t> SilhouettePoseJoints(const ScapeModel& model, double min_joint_extent) {
  const Skeleton& skeleton = model.skeleton;
  const auto joints = static_cast<size_t>(skeleton.joint_count());
  // The joints at rest (the template's pose), parents before children.
  std::vector<Quat> rest;
  for (const Transform& t : skeleton.rest_local) rest.push_back(t.rotation);
  const std::vector<Mat3> world = WorldRotations(skeleton.parents, rest);
  std::vector<Vec3> at(joints, Vec3::Zero());
  for (size_t j = 0; j < joints; ++j) {
    const int32_t p = skeleton.parents[j];
    at[j] = p < 0 ? skeleton.rest_local[j].translation
                  : Vec3(at[static_cast<size_t>(p)] + world[static_cast<size_t>(p)] * skeleton.rest_local[j].translation);
  }
  std::vector<uint8_t> driving(joints, 0);
  for (const ScapePart& part : model.parts) driving[static_cast<size_t>(part.driving_joint)] = 1;
  // The template's size, and per joint the farthest vertex of the parts driven in its subtree.
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  std::vector<double> reach(joints, 0.0);
  for (size_t k = 0; k < model.triangle_count(); ++k) {
    const auto driver = model.parts[model.triangle_parts[k]].driving_joint;
    for (int c = 0; c < 3; ++c) {
      const Eigen::Map<const Vec3> v(&model.template_positions[3 * size_t{model.triangles[3 * k + static_cast<size_t>(c)]}]);
      lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
      for (int32_t j = driver; j >= 0; j = skeleton.parents[static_cast<size_t>(j)])
        reach[static_cast<size_t>(j)] = std::max(reach[static_cast<size_t>(j)], (v - at[static_cast<size_t>(j)]).norm());
    }
  }
  const double size = (hi - lo).maxCoeff();
  std::vector<int32_t> fitted;
  for (size_t j = 0; j < joints; ++j) {
    if (driving[j] && skeleton.parents[j] >= 0 && reach[j] >= min_joint_extent * size) fitted.push_back(static_cast<int32_t>(j));
  }
  return fitted;
}

namespace {

// The rig of `fitted` (skeleton order): a vertex follows the part of its first triangle.
PoseRig MakePoseRig(const ScapeModel& model, std::span<const int32_t> fitted) {
  const auto joints = static_cast<size_t>(model.skeleton.joint_count());
  const std::vector<int32_t>& parents = model.skeleton.parents;
  // in[j * F + i]: joint j lies in the subtree of fitted joint i (parents come before children).
  const size_t f = fitted.size();
  std::vector<uint8_t> in(joints * f, 0);
  for (size_t i = 0; i < f; ++i) in[static_cast<size_t>(fitted[i]) * f + i] = 1;
  for (size_t j = 0; j < joints; ++j) {
    if (parents[j] < 0) continue;
    for (size_t i = 0; i < f; ++i) in[j * f + i] |= in[static_cast<size_t>(parents[j]) * f + i];
  }
  const size_t vertices = model.vertex_count();
  std::vector<int32_t> vertex_joint(vertices, -1);  // the driving joint of its first triangle
  std::vector<uint32_t> inside(vertices * f, 0), around(vertices, 0);  // triangles in each subtree, in all
  for (size_t k = 0; k < model.triangle_count(); ++k) {
    const auto joint = static_cast<size_t>(model.parts[model.triangle_parts[k]].driving_joint);
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = model.triangles[3 * k + static_cast<size_t>(c)];
      if (vertex_joint[v] < 0) vertex_joint[v] = static_cast<int32_t>(joint);
      ++around[v];
      for (size_t i = 0; i < f; ++i) inside[v * f + i] += in[joint * f + i];
    }
  }
  PoseRig rig;
  rig.rings.resize(f);
  rig.first.push_back(0);
  for (uint32_t v = 0; v < vertices; ++v) {
    for (size_t i = 0; i < f; ++i) {
      if (vertex_joint[v] >= 0 && in[static_cast<size_t>(vertex_joint[v]) * f + i]) rig.joints.push_back(static_cast<uint32_t>(i));
      if (inside[v * f + i] > 0 && inside[v * f + i] < around[v]) rig.rings[i].push_back(v);
    }
    rig.first.push_back(static_cast<uint32_t>(rig.joints.size()));
  }
  // A subtree that shares no vertex with the rest turns about its own vertices' mean.
  for (size_t i = 0; i < f; ++i) {
    if (!rig.rings[i].empty()) continue;
    for (uint32_t v = 0; v < vertices; ++v) {
      if (inside[v * f + i] > 0) rig.rings[i].push_back(v);
    }
  }
  return rig;
}

}  // namespace

SilhouettePoseFitResult FitSilhouettesAndPose(const ScapeModel& model, const ScapeSolver& solver, const ScapePose& start,
                                              std::span<const SilhouetteView> views,
                                              const SilhouettePoseFitOptions& options) {
  SilhouettePoseFitResult out;
  SilhouetteFitResult& result = out.fit;
  const auto joints = static_cast<size_t>(model.skeleton.joint_count());
  if (start.local_rotations.size() != joints || (!start.local_translations.empty() && start.local_translations.size() != joints)) {
    result.failure = "the start pose has " + std::to_string(start.local_rotations.size()) +
                     " joints, the model's skeleton " + std::to_string(joints);
    return out;
  }
  result.failure = CheckSilhouetteViews(views);
  if (!result.failure.empty()) return out;
  out.fitted_joints = SilhouettePoseJoints(model, options.min_joint_extent);
  const std::vector<Quat> start_rotations(start.local_rotations.begin(), start.local_rotations.end());
  const std::span<const Vec3> translations = start.local_translations;
  const auto unknowns = static_cast<Index>(3 * out.fitted_joints.size());
  // The local rotations of the turns theta.
  const auto pose_of = [&](const VectorXd& theta, std::vector<Quat>& q) {
    q = start_rotations;
    for (size_t i = 0; i < out.fitted_joints.size(); ++i) {
      const Vec3 turn = theta.segment<3>(3 * static_cast<Index>(i));
      const auto j = static_cast<size_t>(out.fitted_joints[i]);
      if (turn.norm() > 0) q[j] = (Quat(Eigen::AngleAxisd(turn.norm(), turn.normalized())) * start_rotations[j]).normalized();
    }
  };
  std::string error;
  std::optional<ScapeShapeSpace> space = ScapeShapeSpace::Make(model, solver, start, &error);
  if (!space) {
    result.failure = error;
    return out;
  }
  const auto k = static_cast<Index>(space->component_count());
  Fitter fitter(model.triangles, model.shape.variances, k, VertexMean(space->Positions({})), options.fit,
                options.pose_prior_weight);
  const int levels = LevelCount(views, options.fit.levels);
  State state;
  state.beta = VectorXd::Zero(k);
  state.theta = VectorXd::Zero(unknowns);
  std::vector<double> x;
  fitter.Place(state, space->Positions({}), x);
  state.translation = InitialTranslation(views, x, model.triangles, fitter.centre(), 1 << (levels - 1));

  const PoseRig rig = MakePoseRig(model, out.fitted_joints);
  Linear pose_lin{Unknowns::kPose, unknowns, {}, nullptr, &rig, {}, {}};
  std::vector<Quat> rotations;
  std::vector<ViewLevel> level;
  for (int l = 0; l < levels; ++l) {
    level = MakeViewLevels(views, 1 << (levels - 1 - l));
    fitter.SetPosePriorWeight(options.pose_prior_weight * std::pow(kPosePriorPerLevel, levels - 1 - l));
    // Shape first: the placement and the body's size explain most of the start's error, which the
    // pose must not take on.
    ShapeStage(fitter, *space, level, ActiveCoefficients(k, l, levels), options.fit.iterations, state,
               result.iterations);
    for (int round = 0; round < options.rounds && unknowns > 0; ++round) {
      const std::optional<ScapeBody> bound = ScapeBody::Bind(model, solver, Values(state.beta), &error);
      if (!bound) {
        result.failure = error;
        return out;
      }
      ScapeSolver::Scratch scratch;
      const auto body = [&](const State& s) -> Linear& {
        pose_of(s.theta, rotations);
        pose_lin.y.resize(3 * model.vertex_count());
        bound->Evaluate({rotations, translations}, pose_lin.y, scratch);
        return pose_lin;
      };
      const auto derivatives = [&](const State&, Linear& lin) {
        const std::vector<Mat3> world = WorldRotations(model.skeleton.parents, rotations);
        lin.centres.assign(out.fitted_joints.size(), Vec3::Zero());
        lin.axes.resize(out.fitted_joints.size());
        for (size_t i = 0; i < out.fitted_joints.size(); ++i) {
          for (uint32_t v : rig.rings[i]) lin.centres[i] += Eigen::Map<const Vec3>(&lin.y[3 * size_t{v}]);
          lin.centres[i] /= static_cast<double>(rig.rings[i].size());
          lin.axes[i] = world[static_cast<size_t>(model.skeleton.parents[static_cast<size_t>(out.fitted_joints[i])])];
        }
      };
      RunStage(fitter, level, options.fit.iterations, body, derivatives, state, result.iterations);
      pose_of(state.theta, rotations);
      space = ScapeShapeSpace::Make(model, solver, {rotations, translations}, &error);
      if (!space) {
        result.failure = error;
        return out;
      }
      ShapeStage(fitter, *space, level, ActiveCoefficients(k, l, levels), options.fit.iterations, state,
                 result.iterations);
    }
  }
  pose_of(state.theta, out.local_rotations);  // the pose of the last shape stage's space
  fitter.Place(state, space->Positions(Values(state.beta)), x);
  Conclude(fitter, state, x, views, level, model.triangles, options.fit, result);
  out.positions = std::move(x);
  return out;
}

}  // namespace mocap::body
