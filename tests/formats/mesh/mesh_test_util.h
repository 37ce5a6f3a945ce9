// SPDX-License-Identifier: MIT
// Test input shared by the vertex cache tests.
#pragma once

#include <random>

#include "mocap/formats/vertex_cache.h"

namespace mocap::formats::test_util {

// A random animation of `vertices` vertices over `frames` frames at 30 fps (normals optional).
inline VertexCache RandomCache(uint32_t vertices, size_t frames, bool normals, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-2.f, 2.f);
  VertexCache c;
  c.vertex_count = vertices;
  for (size_t f = 0; f < frames; ++f) {
    c.times_s.push_back(static_cast<double>(f) / 30.0);
    for (uint32_t i = 0; i < 3 * vertices; ++i) {
      c.positions.push_back(u(rng) * 1.2345678f);
      if (normals) c.normals.push_back(u(rng));
    }
  }
  return c;
}

}  // namespace mocap::formats::test_util
