// SPDX-License-Identifier: MIT
// A camera of a silhouette view: a 3 x 4 projection matrix P and an image size, read from JSON
//   {"width": W, "height": H, "P": [p00, p01, p02, p03, p10, ..., p23]}   (row-major)
// P maps a homogeneous world point [X; 1] (the model's units and axes) to [a; b; c], the pixel
// (u, v) = (a / c, b / c): u grows to the right, v downwards, and pixel (i, j) (column i, row j)
// covers [i, i + 1) x [j, j + 1), so its centre is (i + 0.5, j + 0.5).
//
// Two kinds, told apart by P's last row:
//  - orthographic (affine): the last row is [0 0 0 s], s != 0; the first two rows' 3 x 3 parts
//    must be independent. The viewing direction (from the camera into the scene) is
//    row0 x row1 of the normalized P (x right, y down, z forward: OpenCV's camera axes), and a
//    point's depth is its coordinate along it (larger = farther).
//  - perspective: the left 3 x 3 block M is invertible; the camera sits at -M^-1 p3 and a point's
//    depth is c after P is scaled so that det M > 0 (then c > 0 in front of the camera).
// Parsing normalizes P (affine: s = 1; perspective: det M > 0); everything below assumes that.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>

#include "mocap/base/diagnostics.h"
#include "mocap/skeleton/conventions.h"

namespace mocap::body {

using Vec2 = Eigen::Vector2d;
using Mat34 = Eigen::Matrix<double, 3, 4>;

inline constexpr int32_t kMaxCameraPixels = 16384;  // per side: larger images are refused

struct Camera {
  Mat34 P = Mat34::Zero();  // normalized as above
  int32_t width = 0, height = 0;

  bool orthographic() const { return P(2, 0) == 0 && P(2, 1) == 0 && P(2, 2) == 0; }
  Vec2 Project(const Vec3& world) const {
    const Vec3 h = P.leftCols<3>() * world + P.col(3);
    return {h.x() / h.z(), h.y() / h.z()};
  }
  // Larger = farther; perspective: > 0 in front of the camera.
  double Depth(const Vec3& world) const;
  // Unit vector from the camera towards `world`.
  Vec3 ViewDirection(const Vec3& world) const;
  // The same camera for an image `factor` times as large (factor < 1: coarser), pixel centres
  // kept at integer + 0.5: rows 0 and 1 of P and the size scaled (the size rounded up).
  Camera Scaled(double factor) const;
};

// Normalizes `P` and checks it (finite, of one of the two kinds above) and the size (1 to
// kMaxCameraPixels); empty on success, else what is wrong.
std::string MakeCamera(const Mat34& P, int64_t width, int64_t height, Camera& camera);

// The camera in `text` (JSON above); errors (kBodyCamera) at the member's JSON pointer.
ParseResult<Camera> ParseCamera(std::string_view text, std::string_view file_name);
// Reads `path` (kIo when it cannot be read) and parses it.
ParseResult<Camera> LoadCamera(const std::string& path);
// The camera as JSON text ({"width", "height", "P"}, shortest round-trip numbers).
std::string CameraJsonText(const Camera& camera);

// An orthographic camera looking along `forward` with `up` towards the top of the image,
// `pixels_per_unit` pixels per model unit, `centre` at the image's centre.
Camera OrthographicCamera(const Vec3& forward, const Vec3& up, const Vec3& centre, double pixels_per_unit,
                          int32_t width, int32_t height);

}  // namespace mocap::body
