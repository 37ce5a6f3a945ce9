// SPDX-License-Identifier: MIT
// The exact Euclidean feature transform of a pixel grid (Felzenszwalb and Huttenlocher 2004,
// "Distance transforms of sampled functions", with the argument of each minimum kept): for every
// pixel, a seed at the smallest distance between pixel centres. Two separable passes, O(W H).
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace mocap::body::internal {

// `seeds`: width * height ids, -1 for a pixel without a seed. Returns, per pixel, the id of a
// nearest seed pixel (ties: any of them), or -1 everywhere when there is no seed.
inline std::vector<int32_t> NearestSeeds(int32_t width, int32_t height, std::span<const int32_t> seeds) {
  const auto w = static_cast<size_t>(width), h = static_cast<size_t>(height);
  // Pass 1, per column: the row of the nearest seed in that column (-1: none).
  std::vector<int32_t> row(w * h, -1);
  for (size_t x = 0; x < w; ++x) {
    int32_t last = -1;
    for (size_t y = 0; y < h; ++y) {
      if (seeds[y * w + x] >= 0) last = static_cast<int32_t>(y);
      row[y * w + x] = last;
    }
    last = -1;
    for (size_t y = h; y-- > 0;) {
      if (seeds[y * w + x] >= 0) last = static_cast<int32_t>(y);
      const int32_t above = row[y * w + x];
      const auto yy = static_cast<int32_t>(y);
      if (last >= 0 && (above < 0 || last - yy < yy - above)) row[y * w + x] = last;
    }
  }
  // Pass 2, per row: the lower envelope of the parabolas (x - q)^2 + f(q), f(q) = the squared
  // distance to column q's nearest seed.
  std::vector<int32_t> out(w * h, -1), v(w);
  std::vector<double> z(w + 1), f(w);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (size_t y = 0; y < h; ++y) {
    int k = -1;
    for (size_t q = 0; q < w; ++q) {
      const int32_t r = row[y * w + q];
      if (r < 0) continue;
      f[q] = static_cast<double>(r - static_cast<int32_t>(y)) * static_cast<double>(r - static_cast<int32_t>(y));
      const auto qd = static_cast<double>(q);
      double s = -kInf;
      while (k >= 0) {
        const auto p = static_cast<double>(v[static_cast<size_t>(k)]);
        s = ((f[q] + qd * qd) - (f[static_cast<size_t>(v[static_cast<size_t>(k)])] + p * p)) / (2 * (qd - p));
        if (s > z[static_cast<size_t>(k)]) break;
        --k;
      }
      ++k;
      v[static_cast<size_t>(k)] = static_cast<int32_t>(q);
      z[static_cast<size_t>(k)] = k == 0 ? -kInf : s;
      z[static_cast<size_t>(k) + 1] = kInf;
    }
    if (k < 0) continue;
    size_t e = 0;
    for (size_t x = 0; x < w; ++x) {
      while (z[e + 1] < static_cast<double>(x)) ++e;
      const auto q = static_cast<size_t>(v[e]);
      out[y * w + x] = seeds[static_cast<size_t>(row[y * w + q]) * w + q];
    }
  }
  return out;
}

}  // namespace mocap::body::internal
