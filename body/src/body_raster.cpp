// SPDX-License-Identifier: MIT
#include "mocap/body/body_raster.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace mocap::body {
namespace {

constexpr double kSubpixel = 256.0;         // 8 bits below the pixel
constexpr double kMaxPixels = 1099511627776;  // 2^40: snapped coordinates stay below 2^48
__extension__ typedef __int128 Wide;  // GCC and Clang; exact products of 49-bit values

struct Fixed {
  int64_t x = 0, y = 0;
};

Fixed Snap(const Vec2& p) { return {std::llround(p.x() * kSubpixel), std::llround(p.y() * kSubpixel)}; }

// Edge a -> b: E(p) = (b.x - a.x)(p.y - a.y) - (b.y - a.y)(p.x - a.x) = step_x p.x + step_y p.y + c,
// positive on the side of the triangle's interior (triangles are turned to positive area).
struct Edge {
  Wide step_x = 0, step_y = 0, c = 0;
  // The top-left rule (y down, triangles of positive area): a top edge runs to +x, a left edge to
  // -y; of a -> b and b -> a exactly one includes the points on it.
  bool inclusive = false;

  Edge(const Fixed& a, const Fixed& b) {
    const int64_t dx = b.x - a.x, dy = b.y - a.y;
    step_x = -Wide(dy);
    step_y = Wide(dx);
    c = Wide(dy) * a.x - Wide(dx) * a.y;
    inclusive = dy < 0 || (dy == 0 && dx > 0);
  }
  Wide At(int64_t x, int64_t y) const { return step_x * x + step_y * y + c; }
  bool Covers(Wide e) const { return e > 0 || (e == 0 && inclusive); }
};

int64_t FloorDiv(int64_t n, int64_t d) { return n / d - ((n % d != 0) && ((n < 0) != (d < 0))); }

// Calls fn(i, j, l0, l1, l2) for every pixel whose centre the triangle covers, with the centre's
// barycentric coordinates.
template <class Fn>
void ForEachCoveredPixel(Fixed a, Fixed b, Fixed c, int32_t width, int32_t height, const Fn& fn) {
  Wide area = Edge(a, b).At(c.x, c.y);
  bool swapped = false;
  if (area == 0) return;
  if (area < 0) {
    std::swap(b, c);
    area = -area;
    swapped = true;
  }
  const Edge e0(b, c), e1(c, a), e2(a, b);  // e0 is opposite a
  const auto half = static_cast<int64_t>(kSubpixel / 2), step = static_cast<int64_t>(kSubpixel);
  // Pixel i's centre is at step i + half: the first centre at or after min, the last at or before max.
  const int64_t i0 = std::max<int64_t>(0, -FloorDiv(half - std::min({a.x, b.x, c.x}), step));
  const int64_t i1 = std::min<int64_t>(width - 1, FloorDiv(std::max({a.x, b.x, c.x}) - half, step));
  const int64_t j0 = std::max<int64_t>(0, -FloorDiv(half - std::min({a.y, b.y, c.y}), step));
  const int64_t j1 = std::min<int64_t>(height - 1, FloorDiv(std::max({a.y, b.y, c.y}) - half, step));
  const double inverse_area = 1.0 / static_cast<double>(area);
  for (int64_t j = j0; j <= j1; ++j) {
    const int64_t y = step * j + half, x = step * i0 + half;
    Wide w0 = e0.At(x, y), w1 = e1.At(x, y), w2 = e2.At(x, y);
    for (int64_t i = i0; i <= i1; ++i) {
      if (e0.Covers(w0) && e1.Covers(w1) && e2.Covers(w2)) {
        const double l0 = static_cast<double>(w0) * inverse_area, l1 = static_cast<double>(w1) * inverse_area;
        const double l2 = static_cast<double>(w2) * inverse_area;
        if (swapped)
          fn(static_cast<int32_t>(i), static_cast<int32_t>(j), l0, l2, l1);
        else
          fn(static_cast<int32_t>(i), static_cast<int32_t>(j), l0, l1, l2);
      }
      w0 += e0.step_x * step;
      w1 += e1.step_x * step;
      w2 += e2.step_x * step;
    }
  }
}

// Calls fn(k, i, j, l0, l1, l2) for every drawable triangle k and pixel it covers.
template <class Fn>
void ForEachTrianglePixel(const ProjectedMesh& mesh, std::span<const uint32_t> triangles, int32_t width,
                          int32_t height, const Fn& fn) {
  for (size_t k = 0; 3 * k + 2 < triangles.size(); ++k) {
    const uint32_t* t = &triangles[3 * k];
    if (!mesh.drawable[t[0]] || !mesh.drawable[t[1]] || !mesh.drawable[t[2]]) continue;
    ForEachCoveredPixel(Snap(mesh.pixels[t[0]]), Snap(mesh.pixels[t[1]]), Snap(mesh.pixels[t[2]]), width, height,
                        [&](int32_t i, int32_t j, double l0, double l1, double l2) { fn(k, i, j, l0, l1, l2); });
  }
}

Vec3 Position(std::span<const double> positions, size_t v) {
  return {positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]};
}

}  // namespace

ProjectedMesh ProjectMesh(const Camera& camera, std::span<const double> positions) {
  const size_t n = positions.size() / 3;
  ProjectedMesh out;
  out.pixels.resize(n);
  out.depth.resize(n);
  out.drawable.resize(n);
  const bool orthographic = camera.orthographic();
  for (size_t v = 0; v < n; ++v) {
    const Vec3 x = Position(positions, v);
    out.pixels[v] = camera.Project(x);
    out.depth[v] = camera.Depth(x);
    const bool finite = out.pixels[v].allFinite() && std::isfinite(out.depth[v]);
    out.drawable[v] = finite && std::abs(out.pixels[v].x()) <= kMaxPixels && std::abs(out.pixels[v].y()) <= kMaxPixels &&
                      (orthographic || out.depth[v] > 0);
  }
  return out;
}

void RasterizeSilhouette(const ProjectedMesh& mesh, std::span<const uint32_t> triangles, BodyImage& mask) {
  const auto w = static_cast<size_t>(mask.width);
  ForEachTrianglePixel(mesh, triangles, mask.width, mask.height,
                       [&](size_t, int32_t i, int32_t j, double, double, double) {
                         mask.pixels[static_cast<size_t>(j) * w + static_cast<size_t>(i)] = 1;
                       });
}

BodyImage RenderSilhouette(const Camera& camera, std::span<const double> positions, std::span<const uint32_t> triangles) {
  BodyImage mask = BlankImage(camera.width, camera.height);
  RasterizeSilhouette(ProjectMesh(camera, positions), triangles, mask);
  return mask;
}

BodyImage RenderShaded(const Camera& camera, std::span<const double> positions, std::span<const uint32_t> triangles) {
  const ProjectedMesh mesh = ProjectMesh(camera, positions);
  BodyImage image = BlankImage(camera.width, camera.height);
  std::vector<double> nearest(image.pixels.size(), -std::numeric_limits<double>::infinity());
  const bool orthographic = camera.orthographic();
  std::vector<uint8_t> gray(triangles.size() / 3);
  for (size_t k = 0; k < gray.size(); ++k) {
    const Vec3 x0 = Position(positions, triangles[3 * k]), x1 = Position(positions, triangles[3 * k + 1]);
    const Vec3 x2 = Position(positions, triangles[3 * k + 2]);
    const Vec3 normal = (x1 - x0).cross(x2 - x0).normalized();
    const double cosine = std::abs(normal.dot(camera.ViewDirection((x0 + x1 + x2) / 3)));
    gray[k] = static_cast<uint8_t>(40 + std::lround(215 * (std::isfinite(cosine) ? std::min(cosine, 1.0) : 0.0)));
  }
  const auto w = static_cast<size_t>(image.width);
  ForEachTrianglePixel(mesh, triangles, image.width, image.height,
                       [&](size_t k, int32_t i, int32_t j, double l0, double l1, double l2) {
                         const uint32_t* t = &triangles[3 * k];
                         const double d0 = mesh.depth[t[0]], d1 = mesh.depth[t[1]], d2 = mesh.depth[t[2]];
                         // Larger = nearer; linear in screen space.
                         const double near = orthographic ? -(l0 * d0 + l1 * d1 + l2 * d2) : l0 / d0 + l1 / d1 + l2 / d2;
                         const size_t p = static_cast<size_t>(j) * w + static_cast<size_t>(i);
                         if (near <= nearest[p]) return;
                         nearest[p] = near;
                         image.pixels[p] = gray[k];
                       });
  return image;
}

}  // namespace mocap::body
