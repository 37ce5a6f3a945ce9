// SPDX-License-Identifier: MIT
// Cameras of silhouette views (camera.h): the JSON, its refusals at their JSON pointers, the two
// kinds and their normalization, and the pixel convention.
#include <gtest/gtest.h>

#include "mocap/body/camera.h"

namespace mocap::body {
namespace {

constexpr double kTol = 1e-12;

std::string FirstError(const ParseResult<Camera>& r) {
  return r.diagnostics.items().empty() ? "" : r.diagnostics.items()[0].where.json_pointer + ": " + r.diagnostics.items()[0].message;
}

TEST(Camera, ParsesOrthographicAndNormalizesItsLastRow) {
  const auto r = ParseCamera(R"({"width": 64, "height": 32, "P": [2, 0, 0, 10, 0, -2, 0, 20, 0, 0, 0, 2]})", "c.json");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_TRUE(r.value->orthographic());
  EXPECT_EQ(r.value->width, 64);
  EXPECT_EQ(r.value->height, 32);
  EXPECT_DOUBLE_EQ(r.value->P(2, 3), 1.0);
  const Vec2 p = r.value->Project(Vec3(1, 2, 3));
  EXPECT_NEAR(p.x(), (2 * 1 + 10) / 2.0, kTol);
  EXPECT_NEAR(p.y(), (-2 * 2 + 20) / 2.0, kTol);
  // x right, y down: the viewing direction is row0 x row1 = (1, 0, 0) x (0, -1, 0) = -z.
  EXPECT_NEAR((r.value->ViewDirection(Vec3::Zero()) - Vec3(0, 0, -1)).norm(), 0, kTol);
  EXPECT_NEAR(r.value->Depth(Vec3(0, 0, -5)), 5, kTol);
}

TEST(Camera, PerspectiveDepthIsPositiveInFrontWhateverTheSignOfP) {
  // K [I | t] with the camera at the origin looking along +z, given negated.
  Mat34 P;
  P << 100, 0, 32, 0, 0, 100, 16, 0, 0, 0, 1, 0;
  Camera c;
  ASSERT_EQ(MakeCamera(-P, 64, 32, c), "");
  EXPECT_FALSE(c.orthographic());
  EXPECT_GT(c.Depth(Vec3(0, 0, 2)), 0);
  EXPECT_LT(c.Depth(Vec3(0, 0, -2)), 0);
  const Vec2 p = c.Project(Vec3(0.1, -0.2, 2));
  EXPECT_NEAR(p.x(), 100 * 0.1 / 2 + 32, kTol);
  EXPECT_NEAR(p.y(), -100 * 0.2 / 2 + 16, kTol);
  EXPECT_NEAR((c.ViewDirection(Vec3(0, 0, 5)) - Vec3(0, 0, 1)).norm(), 0, kTol);
}

TEST(Camera, ScaledKeepsPixelCentresAtHalfIntegers) {
  const Camera c = OrthographicCamera(Vec3(0, 0, -1), Vec3(0, 1, 0), Vec3(0, 0, 0), 10, 512, 256);
  const Camera quarter = c.Scaled(0.25);
  EXPECT_EQ(quarter.width, 128);
  EXPECT_EQ(quarter.height, 64);
  // The corner of pixel 0 of the full image is the corner of pixel 0 of the reduced one.
  const Vec3 corner(-25.6, 12.8, 0);  // 256 and 128 pixels from the centre at 10 pixels a unit
  EXPECT_NEAR((c.Project(corner) - Vec2(0, 0)).norm(), 0, 1e-9);
  EXPECT_NEAR((quarter.Project(corner) - Vec2(0, 0)).norm(), 0, 1e-9);
  EXPECT_NEAR((quarter.Project(Vec3(0, 0, 0)) - Vec2(64, 32)).norm(), 0, 1e-9);
}

TEST(Camera, OrthographicCameraPutsUpAtTheTopAndLooksAlongForward) {
  const Vec3 forward = Vec3(1, 0, -1).normalized();
  const Camera c = OrthographicCamera(forward, Vec3(0, 1, 0), Vec3(1, 2, 3), 50, 200, 100);
  EXPECT_NEAR((c.Project(Vec3(1, 2, 3)) - Vec2(100, 50)).norm(), 0, 1e-9);
  EXPECT_NEAR((c.Project(Vec3(1, 3, 3)) - Vec2(100, 0)).norm(), 0, 1e-9);  // one unit up: 50 pixels higher
  EXPECT_NEAR((c.ViewDirection(Vec3::Zero()) - forward).norm(), 0, 1e-12);
  const auto back = ParseCamera(CameraJsonText(c), "c.json");
  ASSERT_TRUE(back.ok()) << back.diagnostics.FormatAll();
  EXPECT_EQ(back.value->P, c.P);  // shortest round-trip numbers
}

TEST(Camera, RefusalsAreLocatedAtTheirMember) {
  const std::string p = R"("P": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 1])";
  const std::pair<std::string, std::string> cases[] = {
      {R"({"height": 4, )" + p + "}", "/width: missing member 'width'"},
      {R"({"width": 0, "height": 4, )" + p + "}", "/width: expected an integer from 1 to 16384"},
      {R"({"width": 4, "height": 1.5, )" + p + "}", "/height: expected an integer from 1 to 16384"},
      {R"({"width": 4, "height": 4, "P": [1, 2]})", "/P: expected 12 numbers (the 3 x 4 matrix, row-major)"},
      {R"({"width": 4, "height": 4, "P": [1, 0, 0, "x", 0, 1, 0, 0, 0, 0, 0, 1]})", "/P/3: expected a number"},
      {R"({"width": 4, "height": 4, "P": [1, 0, 0, 0, 2, 0, 0, 0, 0, 0, 0, 1]})",
       "/P: orthographic P: its first two rows are not independent (the image would be a line)"},
      {R"({"width": 4, "height": 4, "P": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0]})",
       "/P: P's last row is [0 0 0 0]: no point maps to a pixel"},
      {R"({"width": 4, "height": 4, "P": [1, 0, 0, 0, 0, 1, 0, 0, 1, 1, 0, 1]})",
       "/P: perspective P: its left 3 x 3 block is singular"},
  };
  for (const auto& [text, expected] : cases) {
    const auto r = ParseCamera(text, "c.json");
    EXPECT_FALSE(r.ok()) << text;
    EXPECT_EQ(FirstError(r), expected) << text;
    ASSERT_FALSE(r.diagnostics.items().empty()) << text;
    EXPECT_EQ(r.diagnostics.items()[0].code, DiagCode::kBodyCamera);
  }
  const auto syntax = ParseCamera(R"({"width": 4,})", "c.json");
  ASSERT_FALSE(syntax.ok());
  EXPECT_TRUE(syntax.diagnostics.items()[0].where.has_byte_offset);
}

}  // namespace
}  // namespace mocap::body
