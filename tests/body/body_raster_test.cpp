// SPDX-License-Identifier: MIT
// The silhouette rasterizer (body_raster.h): pixel centres, the top-left rule on edges through
// centres, no holes along shared edges, and the shaded preview's depth order.
#include <gtest/gtest.h>

#include <random>

#include "mocap/body/body_raster.h"

namespace mocap::body {
namespace {

// A camera whose pixels are the world's x and y (orthographic; x right and y down make it look
// along +z, so smaller z is nearer).
Camera PixelCamera(int32_t width, int32_t height) {
  Mat34 P;
  P << 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 1;
  Camera c;
  EXPECT_EQ(MakeCamera(P, width, height, c), "");
  return c;
}

// A grid of (n x n) squares, each split into two triangles along a diagonal, corners at `origin` +
// `step` (i, j): a closed tiling of the square [origin, origin + n step]^2.
struct Grid {
  std::vector<double> positions;
  std::vector<uint32_t> triangles;
};
Grid MakeGrid(int n, double origin, double step, std::mt19937* flip = nullptr) {
  Grid g;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) g.positions.insert(g.positions.end(), {origin + step * i, origin + step * j, 0.0});
  }
  auto v = [&](int i, int j) { return static_cast<uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      if (flip && (*flip)() % 2) {
        g.triangles.insert(g.triangles.end(), {v(i, j), v(i + 1, j), v(i, j + 1), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)});
      } else {
        g.triangles.insert(g.triangles.end(), {v(i, j), v(i + 1, j + 1), v(i + 1, j), v(i, j), v(i, j + 1), v(i + 1, j + 1)});
      }
    }
  }
  return g;
}

TEST(BodyRaster, SquareWithEdgesThroughCentresTakesItsTopAndLeftEdges) {
  // [2.5, 6.5]^2 tiled by 4 x 4 unit squares whose corners are all pixel centres: centres 2.5 to
  // 5.5 on both axes are in (16), those on the right and bottom edges (6.5) are not; the inner
  // edges and corners, all through centres, lose none and the mask has no hole.
  std::mt19937 rng(3);
  const Grid g = MakeGrid(4, 2.5, 1.0, &rng);
  const BodyImage mask = RenderSilhouette(PixelCamera(10, 10), g.positions, g.triangles);
  for (int32_t y = 0; y < 10; ++y) {
    for (int32_t x = 0; x < 10; ++x) EXPECT_EQ(mask.at(x, y), x >= 2 && x <= 5 && y >= 2 && y <= 5) << x << "," << y;
  }
}

TEST(BodyRaster, WindingDoesNotMatter) {
  Grid g = MakeGrid(3, 1.2, 2.1);
  const BodyImage a = RenderSilhouette(PixelCamera(12, 12), g.positions, g.triangles);
  for (size_t k = 0; k < g.triangles.size(); k += 3) std::swap(g.triangles[k + 1], g.triangles[k + 2]);
  EXPECT_EQ(RenderSilhouette(PixelCamera(12, 12), g.positions, g.triangles).pixels, a.pixels);
  EXPECT_EQ(a.CountNonzero(), 36u);  // [1.2, 7.5]: centres 1.5 to 6.5 on each axis
}

TEST(BodyRaster, TriangleCoversTheCentresInsideIt) {
  // Against an independent inside test in doubles, for centres away from the edges.
  const std::vector<double> p = {3.3, 1.7, 0, 27.9, 9.2, 0, 8.1, 30.6, 0};
  const std::vector<uint32_t> t = {0, 1, 2};
  const BodyImage mask = RenderSilhouette(PixelCamera(32, 32), p, t);
  auto side = [&](int a, int b, double x, double y) {
    return (p[3 * b] - p[3 * a]) * (y - p[3 * a + 1]) - (p[3 * b + 1] - p[3 * a + 1]) * (x - p[3 * a]);
  };
  int checked = 0;
  for (int32_t y = 0; y < 32; ++y) {
    for (int32_t x = 0; x < 32; ++x) {
      const double cx = x + 0.5, cy = y + 0.5;
      const double s[3] = {side(0, 1, cx, cy), side(1, 2, cx, cy), side(2, 0, cx, cy)};
      const bool inside = (s[0] > 0.5 && s[1] > 0.5 && s[2] > 0.5) || (s[0] < -0.5 && s[1] < -0.5 && s[2] < -0.5);
      const bool outside = (s[0] < -0.5 || s[1] < -0.5 || s[2] < -0.5) && (s[0] > 0.5 || s[1] > 0.5 || s[2] > 0.5);
      if (inside || outside) {
        EXPECT_EQ(mask.at(x, y), inside ? 1 : 0) << x << "," << y;
      }
      checked += inside || outside;
    }
  }
  EXPECT_GT(checked, 900);
}

TEST(BodyRaster, VerticesThatDoNotProjectAreNotDrawn) {
  const std::vector<double> p = {1, 1, 0, 9, 1, 0, 1, std::numeric_limits<double>::quiet_NaN(), 0, 9, 9, 0};
  const std::vector<uint32_t> t = {0, 1, 2, 0, 1, 3};
  const BodyImage mask = RenderSilhouette(PixelCamera(10, 10), p, t);
  EXPECT_EQ(mask.at(7, 2), 1);  // the second triangle
  EXPECT_EQ(mask.at(1, 7), 0);  // where the first would have been
  // Perspective: a vertex behind the camera drops its triangle.
  Mat34 P;
  P << 10, 0, 5, 0, 0, 10, 5, 0, 0, 0, 1, 0;
  Camera c;
  ASSERT_EQ(MakeCamera(P, 10, 10, c), "");
  const std::vector<double> q = {-0.2, -0.2, 1, 0.3, -0.2, 1, 0, 0.3, -1};
  EXPECT_EQ(RenderSilhouette(c, q, std::vector<uint32_t>{0, 1, 2}).CountNonzero(), 0u);
}

TEST(BodyRaster, ShadedPreviewShowsTheNearestTriangleOnTheSilhouette) {
  // Two overlapping squares, the second nearer and tilted: its gray is darker than that of a
  // triangle facing the camera (255).
  std::vector<double> p = {0, 0, 0, 8, 0, 0, 8, 8, 0, 0, 8, 0,           // far, facing: gray 255
                           2, 2, -1, 10, 2, -5, 10, 10, -5, 2, 10, -1};  // near, tilted atan(1/2)
  const std::vector<uint32_t> t = {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7};
  const Camera c = PixelCamera(12, 12);
  const BodyImage shaded = RenderShaded(c, p, t);
  const BodyImage mask = RenderSilhouette(c, p, t);
  for (size_t i = 0; i < mask.pixels.size(); ++i) EXPECT_EQ(shaded.pixels[i] != 0, mask.pixels[i] != 0) << i;
  const int tilted = 40 + static_cast<int>(std::lround(215 * std::cos(std::atan2(4.0, 8.0))));
  EXPECT_EQ(shaded.at(1, 1), 255);     // only the far square
  EXPECT_EQ(shaded.at(5, 5), tilted);  // both: the near one wins
  EXPECT_EQ(shaded.at(9, 9), tilted);
}

}  // namespace
}  // namespace mocap::body
