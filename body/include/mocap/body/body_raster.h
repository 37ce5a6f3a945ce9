// SPDX-License-Identifier: MIT
// Exact rasterization of a triangle mesh seen by a Camera (camera.h): silhouettes and a shaded
// preview.
//
// Coverage: vertices are projected to pixels and snapped to 1/256 pixel (as GPUs do); pixel
// (i, j) belongs to a triangle when its centre (i + 0.5, j + 0.5) lies inside it, decided on the
// snapped coordinates in 128-bit integers (no rounding), with the top-left rule on edges: of two
// triangles sharing an edge, exactly one covers a centre lying on it, so a closed mesh leaves no
// holes and counts no pixel twice. Degenerate (zero-area) triangles cover nothing. A triangle
// with a vertex that does not project (non-finite, beyond 2^40 pixels, or for a perspective
// camera at or behind the camera's plane) is not drawn: there is no clipping.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "mocap/body/body_image.h"
#include "mocap/body/camera.h"

namespace mocap::body {

// Vertex positions (#V x 3) in a camera's pixels.
struct ProjectedMesh {
  std::vector<Vec2> pixels;       // V: (u, v)
  std::vector<double> depth;      // V: Camera::Depth
  std::vector<uint8_t> drawable;  // V: 1 when the vertex projects (see above)
};

ProjectedMesh ProjectMesh(const Camera& camera, std::span<const double> positions);

// Sets to 1 every pixel of `mask` (of the camera's size) covered by a triangle (#F x 3 indices).
void RasterizeSilhouette(const ProjectedMesh& mesh, std::span<const uint32_t> triangles, BodyImage& mask);

// The silhouette (0 / 1) of a mesh.
BodyImage RenderSilhouette(const Camera& camera, std::span<const double> positions, std::span<const uint32_t> triangles);

// A flat-shaded preview (0 = background): each covered pixel takes the nearest triangle there
// (depth interpolated in screen space: linearly for orthographic cameras, its reciprocal for
// perspective ones) and the gray 40 + 215 |cos a|, a the angle between the triangle's normal and
// the viewing direction. Covers exactly the silhouette's pixels.
BodyImage RenderShaded(const Camera& camera, std::span<const double> positions, std::span<const uint32_t> triangles);

}  // namespace mocap::body
