// SPDX-License-Identifier: MIT
#include "mocap/body/camera.h"

#include <Eigen/Dense>
#include <cmath>

#include "mocap/base/file_io.h"
#include "mocap/base/json_document.h"
#include "mocap/base/number_text.h"

namespace mocap::body {

double Camera::Depth(const Vec3& world) const {
  if (orthographic()) return P.row(0).head<3>().cross(P.row(1).head<3>()).normalized().dot(world);
  return P.row(2).head<3>().dot(world) + P(2, 3);
}

Vec3 Camera::ViewDirection(const Vec3& world) const {
  if (orthographic()) return Vec3(P.row(0).head<3>().cross(P.row(1).head<3>())).normalized();
  const Mat3 m = P.leftCols<3>();
  const Vec3 centre = -m.inverse() * P.col(3);
  return (world - centre).normalized();
}

Camera Camera::Scaled(double factor) const {
  Camera c = *this;
  c.P.topRows<2>() *= factor;
  c.width = static_cast<int32_t>(std::ceil(width * factor));
  c.height = static_cast<int32_t>(std::ceil(height * factor));
  return c;
}

std::string MakeCamera(const Mat34& P, int64_t width, int64_t height, Camera& camera) {
  if (width < 1 || height < 1 || width > kMaxCameraPixels || height > kMaxCameraPixels) {
    return "image size " + std::to_string(width) + " x " + std::to_string(height) + " is not within 1 to " +
           std::to_string(kMaxCameraPixels) + " pixels a side";
  }
  if (!P.allFinite()) return "P has a value that is not a finite number";
  Mat34 n = P;
  const double scale = n.norm();
  if (n(2, 0) == 0 && n(2, 1) == 0 && n(2, 2) == 0) {
    if (!(std::abs(n(2, 3)) > 1e-12 * scale)) return "P's last row is [0 0 0 0]: no point maps to a pixel";
    n /= n(2, 3);
    const Vec3 r0 = n.row(0).head<3>(), r1 = n.row(1).head<3>();
    if (!(r0.cross(r1).norm() > 1e-9 * r0.norm() * r1.norm()) || r0.norm() == 0 || r1.norm() == 0)
      return "orthographic P: its first two rows are not independent (the image would be a line)";
  } else {
    const double det = n.leftCols<3>().determinant();
    const double size = n.leftCols<3>().norm();
    if (!(std::abs(det) > 1e-12 * size * size * size)) return "perspective P: its left 3 x 3 block is singular";
    if (det < 0) n = -n;
  }
  camera.P = n;
  camera.width = static_cast<int32_t>(width);
  camera.height = static_cast<int32_t>(height);
  return "";
}

ParseResult<Camera> ParseCamera(std::string_view text, std::string_view file_name) {
  ParseResult<Camera> result;
  Diagnostics& d = result.diagnostics;
  const std::optional<JsonDocument> doc = ParseJsonObject(text, file_name, DiagCode::kBodyCamera, d);
  if (!doc) return result;
  auto fail = [&](const std::string& pointer, const std::string& message) {
    d.Error(DiagCode::kBodyCamera, SourceLocation::Json(file_name, pointer), message);
    return std::move(result);
  };
  int64_t size[2] = {0, 0};
  const char* names[2] = {"width", "height"};
  for (int i = 0; i < 2; ++i) {
    if (!doc->contains(names[i])) return fail(std::string("/") + names[i], std::string("missing member '") + names[i] + "'");
    const JsonDocument& v = (*doc)[names[i]];
    if (!v.is_number_integer() || v.get<int64_t>() < 1 || v.get<int64_t>() > kMaxCameraPixels)
      return fail(std::string("/") + names[i], "expected an integer from 1 to " + std::to_string(kMaxCameraPixels));
    size[i] = v.get<int64_t>();
  }
  if (!doc->contains("P")) return fail("/P", "missing member 'P'");
  const JsonDocument& p = (*doc)["P"];
  if (!p.is_array() || p.size() != 12) return fail("/P", "expected 12 numbers (the 3 x 4 matrix, row-major)");
  Mat34 P;
  for (size_t i = 0; i < 12; ++i) {
    if (!p[i].is_number()) return fail("/P/" + std::to_string(i), "expected a number");
    P(static_cast<int>(i / 4), static_cast<int>(i % 4)) = p[i].get<double>();
  }
  Camera camera;
  if (const std::string e = MakeCamera(P, size[0], size[1], camera); !e.empty()) return fail("/P", e);
  result.value = camera;
  return result;
}

ParseResult<Camera> LoadCamera(const std::string& path) {
  ParseResult<Camera> result;
  const std::optional<std::string> bytes = ReadFileBytes(path, 1 << 20, result.diagnostics);
  if (!bytes) return result;
  return ParseCamera(*bytes, path);
}

std::string CameraJsonText(const Camera& camera) {
  std::string out = "{\"width\": " + std::to_string(camera.width) + ", \"height\": " + std::to_string(camera.height) +
                    ", \"P\": [";
  for (int i = 0; i < 12; ++i) {
    if (i) out += ", ";
    AppendShortest(out, camera.P(i / 4, i % 4));
  }
  return out + "]}\n";
}

Camera OrthographicCamera(const Vec3& forward, const Vec3& up, const Vec3& centre, double pixels_per_unit,
                          int32_t width, int32_t height) {
  const Vec3 f = forward.normalized();
  const Vec3 down = (f * f.dot(up) - up).normalized();  // -up, made perpendicular to forward
  const Vec3 right = down.cross(f);                    // x right, y down, z forward
  Camera c;
  c.width = width;
  c.height = height;
  c.P.row(0) << pixels_per_unit * right.transpose(), 0.5 * width - pixels_per_unit * right.dot(centre);
  c.P.row(1) << pixels_per_unit * down.transpose(), 0.5 * height - pixels_per_unit * down.dot(centre);
  c.P.row(2) << 0, 0, 0, 1;
  return c;
}

}  // namespace mocap::body
