// SPDX-License-Identifier: MIT
// Body measurements (body_measurements.h) on meshes whose figures are known by hand: a box and a
// prism with a concave (star) cross-section, which a tape measure bridges.
#include <gtest/gtest.h>

#include <cmath>

#include "mocap/body/body_measurements.h"

namespace mocap::body {
namespace {

constexpr double kTol = 1e-9;

struct Mesh {
  std::vector<double> positions;
  std::vector<uint32_t> triangles;
};

// A closed prism along `up` (y or z) over the polygon `outline` (counter-clockwise), from 0 to
// `height`, with its caps fanned from their first corner.
Mesh Prism(const std::vector<std::array<double, 2>>& outline, double height, bool z_up) {
  Mesh m;
  const auto n = static_cast<uint32_t>(outline.size());
  for (double h : {0.0, height}) {
    for (const auto& p : outline) {
      if (z_up)
        m.positions.insert(m.positions.end(), {p[0], p[1], h});
      else
        m.positions.insert(m.positions.end(), {p[0], h, p[1]});
    }
  }
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t j = (i + 1) % n;
    m.triangles.insert(m.triangles.end(), {i, j, n + j, i, n + j, n + i});
  }
  for (uint32_t i = 1; i + 1 < n; ++i) {
    m.triangles.insert(m.triangles.end(), {0, i + 1, i});
    m.triangles.insert(m.triangles.end(), {n, n + i, n + i + 1});
  }
  return m;
}

TEST(BodyMeasurements, BoxHasItsHeightVolumeAndPerimeter) {
  const Mesh box = Prism({{-1, -0.5}, {1, -0.5}, {1, 0.5}, {-1, 0.5}}, 3, false);
  const BodyMeasurements m = MeasureBody(box.positions, box.triangles, Vec3(0, 2, 0));
  EXPECT_TRUE(m.closed());
  EXPECT_NEAR(m[Measurement::kHeight], 3, kTol);
  EXPECT_NEAR(m[Measurement::kVolume], 2 * 1 * 3, kTol);
  for (Measurement c : {Measurement::kChest, Measurement::kWaist, Measurement::kHips}) EXPECT_NEAR(m[c], 6, kTol);
}

TEST(BodyMeasurements, TapeBridgesConcavities) {
  // A star of 5 points (outer radius 2, inner 0.8) along +z: the tape follows the hull of the 5
  // outer points, a regular pentagon of side 2 * 2 sin(pi / 5).
  std::vector<std::array<double, 2>> star;
  for (int i = 0; i < 10; ++i) {
    const double r = i % 2 ? 0.8 : 2.0, a = i * kPi / 5;
    star.push_back({r * std::cos(a), r * std::sin(a)});
  }
  const Mesh m = Prism(star, 1.5, true);
  EXPECT_NEAR(SectionCircumference(m.positions, m.triangles, Vec3::UnitZ(), 0.7), 5 * 4 * std::sin(kPi / 5), kTol);
  const BodyMeasurements all = MeasureBody(m.positions, m.triangles, Vec3::UnitZ());
  double area = 0;  // shoelace
  for (size_t i = 0; i < star.size(); ++i) {
    const auto& p = star[i];
    const auto& q = star[(i + 1) % star.size()];
    area += (p[0] * q[1] - q[0] * p[1]) / 2;
  }
  EXPECT_NEAR(all[Measurement::kVolume], area * 1.5, kTol);
  EXPECT_NEAR(all[Measurement::kHeight], 1.5, kTol);
}

TEST(BodyMeasurements, OpenMeshHasNoVolume) {
  Mesh box = Prism({{0, 0}, {1, 0}, {1, 1}, {0, 1}}, 1, false);
  box.triangles.resize(box.triangles.size() - 3);  // one cap triangle gone: three boundary edges
  const BodyMeasurements m = MeasureBody(box.positions, box.triangles, Vec3::UnitY());
  EXPECT_FALSE(m.closed());
  EXPECT_EQ(m.boundary_edges, 3u);
  EXPECT_TRUE(std::isnan(m[Measurement::kVolume]));
  EXPECT_NEAR(m[Measurement::kWaist], 4, kTol);  // the sides are all there
}

TEST(BodyMeasurements, NoCircumferenceWhereNothingEnclosesTheAxis) {
  // Two boxes side by side (legs): the vertical through the vertex mean runs between them.
  Mesh a = Prism({{-3, -1}, {-1, -1}, {-1, 1}, {-3, 1}}, 2, false);
  const Mesh b = Prism({{1, -1}, {3, -1}, {3, 1}, {1, 1}}, 2, false);
  const auto offset = static_cast<uint32_t>(a.positions.size() / 3);
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (uint32_t t : b.triangles) a.triangles.push_back(t + offset);
  EXPECT_TRUE(std::isnan(SectionCircumference(a.positions, a.triangles, Vec3::UnitY(), 1)));
  EXPECT_NEAR(MeasureBody(a.positions, a.triangles, Vec3::UnitY())[Measurement::kVolume], 16, kTol);
}

TEST(BodyMeasurements, NamesRoundTrip) {
  for (size_t i = 0; i < kMeasurementCount; ++i) {
    const auto m = static_cast<Measurement>(i);
    EXPECT_EQ(MeasurementByName(MeasurementName(m)), m);
  }
  EXPECT_FALSE(MeasurementByName("weight"));
}

}  // namespace
}  // namespace mocap::body
