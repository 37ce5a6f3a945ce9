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
constexpr int kPatience = 2;             // steps without one that end a level (matches change discretely)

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
  Mat3 rotation = Mat3::Identity();
  Vec3 translation = Vec3::Zero();
};

class Fitter {
 public:
  Fitter(const ScapeShapeSpace& space, std::span<const uint32_t> triangles, std::span<const double> variances,
         const SilhouetteFitOptions& options)
      : space_(space), triangles_(triangles), options_(options), edges_(MeshEdges(triangles)) {
    const Index k = static_cast<Index>(space.component_count());
    inverse_variance_.resize(k);
    for (Index i = 0; i < k; ++i) {
      const double v = static_cast<size_t>(i) < variances.size() ? variances[static_cast<size_t>(i)] : 0.0;
      inverse_variance_[i] = 1.0 / std::max(v, 1e-12);
    }
    const Eigen::Map<const MatrixXd> y0(space.mean().data(), 3, static_cast<Index>(space.vertex_count()));
    centre_ = y0.rowwise().mean();
  }

  const Vec3& centre() const { return centre_; }

  // The body of `s` (#V x 3) into `y` and placed into `x`.
  void Bodies(const State& s, std::vector<double>& y, std::vector<double>& x) const {
    y = space_.Positions(std::span<const double>(s.beta.data(), static_cast<size_t>(s.beta.size())));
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
  // One Gauss-Newton step over the first `active` coefficients and the placement, for the body
  // `y` (unplaced) placed at `x`; false when the step is not finite.
  bool Step(State& s, std::span<const double> y, std::span<const double> x, const std::vector<Match>& matches,
            Index active) const;
  double InverseVariance(Index i) const { return inverse_variance_[i]; }
  double Prior(const State& s) const {
    return options_.prior_weight * (s.beta.array().square() * inverse_variance_.array()).sum();
  }

 private:
  const ScapeShapeSpace& space_;
  std::span<const uint32_t> triangles_;
  const SilhouetteFitOptions& options_;
  std::vector<MeshEdge> edges_;
  VectorXd inverse_variance_;
  Vec3 centre_ = Vec3::Zero();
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

bool Fitter::Step(State& s, std::span<const double> y, std::span<const double> x, const std::vector<Match>& matches,
                  Index active) const {
  const Index n = active + 6;  // beta, rotation, translation
  MatrixXd h = MatrixXd::Zero(n, n);
  VectorXd g = VectorXd::Zero(n);
  Eigen::Matrix<double, 2, Eigen::Dynamic> j(2, n);
  const MatrixXd& d = space_.basis();
  Eigen::Matrix<double, 2, Eigen::Dynamic> jv(2, n);
  for (const Match& m : matches) {
    Vec2 p = Vec2::Zero();
    j.setZero();
    for (const auto& [vertex, w] : {std::pair{m.a, 1 - m.t}, std::pair{m.b, m.t}}) {
      if (w == 0) continue;
      const Eigen::Map<const Vec3> placed(&x[3 * vertex]), body(&y[3 * vertex]);
      const Mat34& P = m.camera->P;
      const Vec3 hom = P.leftCols<3>() * placed + P.col(3);
      const Vec2 pv(hom.x() / hom.z(), hom.y() / hom.z());
      Eigen::Matrix<double, 2, 3> jp;  // d pixel / d placed position
      jp.row(0) = (P.row(0).head<3>() - pv.x() * P.row(2).head<3>()) / hom.z();
      jp.row(1) = (P.row(1).head<3>() - pv.y() * P.row(2).head<3>()) / hom.z();
      jv.leftCols(active).noalias() = (jp * s.rotation) * d.block(3 * static_cast<Index>(vertex), 0, 3, active);
      jv.middleCols<3>(active) = -jp * Skew(s.rotation * (body - centre_));  // R <- exp([w]) R
      jv.rightCols<3>() = jp;
      j += w * jv;
      p += w * pv;
    }
    h.noalias() += m.weight * j.transpose() * j;
    g.noalias() += m.weight * j.transpose() * (p - m.target);
  }
  for (Index i = 0; i < active; ++i) {
    h(i, i) += options_.prior_weight * inverse_variance_[i];
    g(i) += options_.prior_weight * inverse_variance_[i] * s.beta[i];
  }
  h.diagonal() *= 1 + kDamping;
  h.diagonal().array() += 1e-12;
  VectorXd delta = -h.ldlt().solve(g);
  if (!delta.allFinite()) return false;
  const double turn = delta.segment<3>(active).norm();
  if (turn > kMaxRotationStep) delta *= kMaxRotationStep / turn;
  s.beta.head(active) += delta.head(active);
  const Vec3 w = delta.segment<3>(active);
  if (w.norm() > 0) s.rotation = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * s.rotation;
  s.translation += delta.tail<3>();
  return true;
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

SilhouetteFitResult FitSilhouettes(const ScapeShapeSpace& space, std::span<const uint32_t> triangles,
                                   std::span<const double> variances, std::span<const SilhouetteView> views,
                                   const SilhouetteFitOptions& options) {
  SilhouetteFitResult result;
  result.failure = CheckSilhouetteViews(views);
  if (!result.failure.empty()) return result;
  const Fitter fitter(space, triangles, variances, options);
  result.centre = fitter.centre();
  const auto k = static_cast<Index>(space.component_count());
  int levels = std::clamp(options.levels, 1, 8);
  int32_t smallest = kMaxCameraPixels;
  for (const SilhouetteView& v : views) smallest = std::min(smallest, std::max(v.camera.width, v.camera.height));
  while (levels > 1 && (smallest >> (levels - 1)) < 32) --levels;  // the coarsest at least 32 pixels
  State state;
  state.beta = VectorXd::Zero(k);
  std::vector<double> y, x;
  fitter.Bodies(state, y, x);
  state.translation = InitialTranslation(views, x, triangles, result.centre, 1 << (levels - 1));
  std::vector<Match> matches;
  std::vector<double> view_energy(views.size()), best_view_energy(views.size());
  for (int l = 0; l < levels; ++l) {
    const int32_t factor = 1 << (levels - 1 - l);
    std::vector<ViewLevel> level;
    for (const SilhouetteView& v : views) level.push_back(MakeViewLevel(v, factor));
    const Index active = l + 1 == levels ? k : (k * (l + 1) + levels - 1) / levels;
    State best = state;
    double best_energy = std::numeric_limits<double>::infinity();
    int stalled = 0;  // steps since the best energy last improved by kConverged
    for (int it = 0;; ++it) {
      fitter.Bodies(state, y, x);
      matches.clear();
      double energy = fitter.Prior(state);
      for (size_t v = 0; v < views.size(); ++v) {
        view_energy[v] = 0;
        fitter.MatchView(level[v], x, matches, view_energy[v]);
        energy += view_energy[v];
      }
      stalled = energy < (1 - kConverged) * best_energy ? 0 : stalled + 1;
      if (energy < best_energy) {
        best_energy = energy;
        best = state;
        best_view_energy = view_energy;
      }
      if (it == options.iterations || stalled > kPatience) break;
      if (matches.empty() || !fitter.Step(state, y, x, matches, active)) break;
      ++result.iterations;
    }
    state = best;
  }
  result.beta.assign(state.beta.data(), state.beta.data() + k);
  result.rotation = state.rotation;
  result.translation = state.translation;
  fitter.Bodies(state, y, x);
  for (size_t v = 0; v < views.size(); ++v) {
    result.iou.push_back(MaskIoU(RenderSilhouette(views[v].camera, x, triangles), views[v].mask));
    result.chamfer_px.push_back(std::sqrt(best_view_energy[v]));
  }
  for (size_t v = 0; v < views.size() && result.failure.empty(); ++v) {
    if (result.iou[v] < options.min_iou) {
      char text[160];
      std::snprintf(text, sizeof text, "view %zu: the fitted body's silhouette IoU %.3f is below %.3g", v + 1,
                    result.iou[v], options.min_iou);
      result.failure = std::string(text) + " (no body of the model explains the images)";
    }
  }
  for (Index i = 0; i < k && result.failure.empty(); ++i) {
    const double sigma = std::abs(state.beta[i]) * std::sqrt(fitter.InverseVariance(i));
    if (sigma > options.max_sigma) {
      char text[160];
      std::snprintf(text, sizeof text, "shape coefficient %lld lies %.3g standard deviations out (more than %.3g)",
                    static_cast<long long>(i + 1), sigma, options.max_sigma);
      result.failure = text;
    }
  }
  result.ok = result.failure.empty();
  return result;
}

}  // namespace mocap::body
