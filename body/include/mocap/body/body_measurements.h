// SPDX-License-Identifier: MIT
// Measurements of a body mesh (#V x 3 positions, #F x 3 triangles), in the mesh's units:
//  - height: the extent of the vertices along `up` (highest minus lowest).
//  - volume: the enclosed volume by the divergence theorem, sum over triangles of
//    x0 . (x1 x x2) / 6 (about the vertex mean, against cancellation), its absolute value (either
//    winding); NaN unless the mesh is closed: every edge in exactly two triangles.
//  - chest, waist, hips: tape-measure circumferences of plane sections perpendicular to `up` at
//    fixed fractions of the height above the lowest vertex (chest 0.72: below the armpits; waist
//    0.65: the narrowest part of the torso; hips 0.50: the widest, above the crotch at 0.46; the
//    fractions measured on MakeHuman's base mesh). The section's closed curves are traced
//    through the mesh's edges; the torso's is the one enclosing the vertical through the vertex
//    mean (the largest of them when several do), and its circumference is the perimeter of its
//    convex hull, which a tape bridges concavities with. NaN when no section curve encloses that
//    vertical (a body bent over, a mesh that is not a body).
// All five vary continuously with the vertices, so reshaping (scape_reshape.h) can steer them.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "mocap/skeleton/conventions.h"

namespace mocap::body {

enum class Measurement : uint8_t { kHeight, kVolume, kChest, kWaist, kHips };
inline constexpr size_t kMeasurementCount = 5;

// "height", "volume", "chest", "waist", "hips".
const char* MeasurementName(Measurement m);
std::optional<Measurement> MeasurementByName(std::string_view name);
// The fraction of the height a circumference is taken at; nullopt for height and volume.
std::optional<double> SectionHeightFraction(Measurement m);

struct BodyMeasurements {
  std::array<double, kMeasurementCount> values{};  // in Measurement order; NaN when not measurable
  size_t boundary_edges = 0;                       // edges in one triangle
  size_t nonmanifold_edges = 0;                    // edges in three or more
  bool closed() const { return boundary_edges == 0 && nonmanifold_edges == 0; }
  double operator[](Measurement m) const { return values[static_cast<size_t>(m)]; }
};

// `up` need not be unit length. Indices must be below the vertex count.
BodyMeasurements MeasureBody(std::span<const double> positions, std::span<const uint32_t> triangles, const Vec3& up);

// The tape-measure circumference of the torso's section (as above) at `height` along `up` (unit)
// above the lowest vertex; NaN when no section curve encloses the vertical through the vertex mean.
double SectionCircumference(std::span<const double> positions, std::span<const uint32_t> triangles, const Vec3& up,
                            double height);

}  // namespace mocap::body
