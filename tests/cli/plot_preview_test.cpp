// SPDX-License-Identifier: MIT
// mocap plot and mocap preview: the PNGs decoded with stb_image (not cairo, which wrote them) and
// measured against the motions the tests write, whose rotations and translations are known.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <optional>
#include <sstream>
#include <vector>

#include "cli_run.h"
#include "png_probe.h"

namespace mocap::test {
namespace {

// A BVH whose joint Arm (channels Zrotation Xrotation Yrotation) turns about z by z0 + f * z_step
// degrees at frame f, written as given or, with `wrap`, in (-180, 180] as many files do.
void WriteArmBvh(const std::filesystem::path& path, int frames, double frame_time, double z0, double z_step,
                 bool wrap = false) {
  std::ostringstream s;
  s << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    << "  JOINT Arm\n  {\n    OFFSET 10 0 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    << "    End Site\n    {\n      OFFSET 10 0 0\n    }\n  }\n}\nMOTION\nFrames: " << frames << "\nFrame Time: " << frame_time << "\n";
  for (int f = 0; f < frames; ++f) {
    const double z = z0 + z_step * f;
    s << "0 0 0 0 0 0 " << (wrap && z > 180 ? z - 360 : z) << " 0 0\n";
  }
  std::ofstream(path) << s.str();
}

// A stick figure (centimetres, +Y up, facing +Z): hips at 100, legs to the ground, a spine and
// an arm stretched along +X (its left). The root moves 10 units along +X per frame.
void WriteWalkerBvh(const std::filesystem::path& path, int frames) {
  std::ostringstream s;
  s << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 100 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    << "  JOINT LeftUpLeg\n  {\n    OFFSET 10 0 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    << "    JOINT LeftFoot\n    {\n      OFFSET 0 -50 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n"
    << "      End Site\n      {\n        OFFSET 0 -50 0\n      }\n    }\n  }\n"
    << "  JOINT RightUpLeg\n  {\n    OFFSET -10 0 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    << "    JOINT RightFoot\n    {\n      OFFSET 0 -50 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n"
    << "      End Site\n      {\n        OFFSET 0 -50 0\n      }\n    }\n  }\n"
    << "  JOINT Spine\n  {\n    OFFSET 0 30 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    << "    JOINT LeftArm\n    {\n      OFFSET 0 20 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n"
    << "      End Site\n      {\n        OFFSET 40 0 0\n      }\n    }\n  }\n}\n"
    << "MOTION\nFrames: " << frames << "\nFrame Time: 0.04\n";
  for (int f = 0; f < frames; ++f) {
    s << 10 * f << " 0 0 0 0 0";
    for (int j = 0; j < 6; ++j) s << " 0 0 0";
    s << "\n";
  }
  std::ofstream(path) << s.str();
}

// The plot area's frame (1 pixel inside its edges) is drawn where --json says: the reported
// geometry is the image's.
void ExpectFrameAt(const Image& image, const Axes& a) {
  const int left = static_cast<int>(a.left), top = static_cast<int>(a.top);
  const int right = static_cast<int>(a.right), bottom = static_cast<int>(a.bottom);
  int dark_left = 0, dark_top = 0;  // not the bottom edge: under the curves at 0 degrees
  for (int y = top + 2; y < bottom - 2; ++y) dark_left += Dark(image.at(left, y));
  for (int x = left + 2; x < right - 2; ++x) dark_top += Dark(image.at(x, top));
  EXPECT_GT(dark_left, 0.9 * (a.bottom - a.top - 4));
  EXPECT_GT(dark_top, 0.9 * (a.right - a.left - 4));
}

TEST(CliPlot, ZRampPastHalfATurnIsDrawnContinuouslyWhereTheAxesPutIt) {
  TempDirGuard dir("plot_ramp");
  const auto bvh = dir.path / "ramp.bvh", png = dir.path / "ramp.png";
  // 120 to 240 degrees in 4-degree steps, written from 184 on as -176 and up: the plot must not
  // follow the file's (or a decomposition's) jump from 180 to -176.
  WriteArmBvh(bvh, 31, 0.04, 120, 4, true);
  const CliRun run = RunMocap("plot " + ShellQuote(bvh) + " --joint Arm -o " + ShellQuote(png) + " --width 800 --height 500 --json");
  ASSERT_EQ(run.code, 0) << run.err;
  const auto image = LoadPng(png);
  ASSERT_TRUE(image);
  EXPECT_EQ(image->width, 800);
  EXPECT_EQ(image->height, 500);
  EXPECT_EQ(ParseJson(run.out)["order"], "YXZ");  // Zrotation Xrotation Yrotation: R = Rz Rx Ry
  const Axes a = ParseAxes(run.out);
  ExpectFrameAt(*image, a);
  EXPECT_LE(a.y_min, 120);
  EXPECT_GE(a.y_max, 240);
  EXPECT_LE(a.x_min, 0);
  EXPECT_GE(a.x_max, 1.2);
  // Every frame's z angle lies on the blue curve, at the row its degrees give.
  int missing = 0;
  for (int f = 0; f < 31; ++f) missing += !Near(*image, a.Px(0.04 * f), a.Py(120 + 4.0 * f), 2, Blue);
  EXPECT_EQ(missing, 0);
  // Between frames too: the rows from 130 to 230 degrees are crossed where the ramp reaches them.
  for (double deg = 130; deg <= 230; deg += 10) {
    EXPECT_TRUE(Near(*image, a.Px((deg - 120) / 4 * 0.04), a.Py(deg), 2, Blue)) << deg;
  }
  // The x and y angles stay 0: drawn on the zero row, not on the ramp's.
  EXPECT_TRUE(Near(*image, a.Px(0.6), a.Py(0), 2, [](const uint8_t* p) { return p[1] > p[0] + 40 && p[1] > p[2] + 40; }));
  EXPECT_FALSE(Near(*image, a.Px(0.6), a.Py(0), 3, Blue));
}

TEST(CliPlot, CompareWithItselfResampledDrawsOnTheFirstCurveAndAShiftedOneElsewhere) {
  TempDirGuard dir("plot_compare");
  const auto a = dir.path / "a.bvh", b = dir.path / "b60.bvh", c = dir.path / "c.bvh";
  WriteArmBvh(a, 26, 0.04, 10, 4);   // 10 to 110 degrees over 1 s at 25 fps
  WriteArmBvh(c, 26, 0.04, -40, 4);  // the same ramp 50 degrees lower
  ASSERT_EQ(RunMocap("convert " + ShellQuote(a) + " " + ShellQuote(b) + " --fps 100").code, 0);
  const auto same = dir.path / "same.png", shifted = dir.path / "shifted.png";
  const std::string plot_a = "plot " + ShellQuote(a) + " --joint Arm --json --compare ";
  const CliRun run = RunMocap(plot_a + ShellQuote(b) + " -o " + ShellQuote(same));
  ASSERT_EQ(run.code, 0) << run.err;
  const CliRun run2 = RunMocap(plot_a + ShellQuote(c) + " -o " + ShellQuote(shifted));
  ASSERT_EQ(run2.code, 0) << run2.err;
  const auto image = LoadPng(same), image2 = LoadPng(shifted);
  ASSERT_TRUE(image && image2);
  const Axes ax = ParseAxes(run.out), ax2 = ParseAxes(run2.out);
  ExpectFrameAt(*image, ax);
  // The resampled motion (101 frames at 100 fps) spans the same second: its curve, in seconds
  // from its start, lies on the first. Every blue pixel in the plot area is within 3 pixels of
  // the ramp's line.
  int blue = 0, off_line = 0;
  const double x0 = ax.Px(0), y0 = ax.Py(10), x1 = ax.Px(1.0), y1 = ax.Py(110);
  const double length = std::hypot(x1 - x0, y1 - y0);
  for (int y = static_cast<int>(ax.top) + 2; y < static_cast<int>(ax.bottom) - 2; ++y) {
    for (int x = static_cast<int>(ax.left) + 2; x < static_cast<int>(ax.right) - 2; ++x) {
      if (!Blue(image->at(x, y))) continue;
      ++blue;
      off_line += std::abs((x - x0) * (y1 - y0) - (y - y0) * (x1 - x0)) / length > 3;
    }
  }
  EXPECT_GT(blue, 100);
  EXPECT_EQ(off_line, 0);
  EXPECT_NE(ParseJson(run.out)["curves"][5].get<std::string>().find("b60.bvh"), std::string::npos);
  // The shifted motion's curve is drawn 50 degrees below the first, dashed: some of its pixels.
  int dashes = 0, gaps = 0;
  for (int f = 0; f < 26; ++f) {
    const bool on_first = Near(*image2, ax2.Px(0.04 * f), ax2.Py(10 + 4.0 * f), 2, Blue);
    const bool on_second = Near(*image2, ax2.Px(0.04 * f), ax2.Py(-40 + 4.0 * f), 1, Blue);
    EXPECT_TRUE(on_first) << f;
    dashes += on_second;
    gaps += !on_second;
  }
  EXPECT_GT(dashes, 10);
  EXPECT_GT(gaps, 0);  // dashed, not solid
}

TEST(CliPlot, QuaternionComponentsAreHemisphereContinuous) {
  TempDirGuard dir("plot_quat");
  const auto bvh = dir.path / "ramp.bvh", png = dir.path / "q.png";
  // 0 to 300 degrees about z, written from 190 on as -170 and up (the BVH reader already keeps
  // the track in one hemisphere; the AMC test below has one that changes): continuous, z =
  // sin(a/2) stays positive while w = cos(a/2) goes from 1 through 0 to -0.87.
  WriteArmBvh(bvh, 31, 0.04, 0, 10, true);
  const CliRun run = RunMocap("plot " + ShellQuote(bvh) + " --joint Arm --order quat -o " + ShellQuote(png) + " --json");
  ASSERT_EQ(run.code, 0) << run.err;
  const auto image = LoadPng(png);
  ASSERT_TRUE(image);
  const Axes a = ParseAxes(run.out);
  EXPECT_LE(a.y_min, -0.866);
  for (int f = 0; f < 31; f += 3) {
    const double half = 10.0 * f * std::acos(-1.0) / 360.0;
    EXPECT_TRUE(Near(*image, a.Px(0.04 * f), a.Py(std::sin(half)), 2, Blue)) << f;  // z
  }
}

// An ASF/AMC pair whose bone "arm" turns about z by 10 degrees a frame, from 0 to 300, written
// in (-180, 180]. The AMC reader keeps each frame's quaternion as its angles give it, so at the
// wrap the track changes hemisphere: only the plot makes it continuous.
void WriteArmAsfAmc(const std::filesystem::path& asf, const std::filesystem::path& amc, int frames) {
  std::ofstream(asf) << ":version 1.10\n:name arm\n:units\n  length 1\n  angle deg\n:root\n  order tx ty tz rx ry rz\n"
                        "  axis xyz\n  position 0 0 0\n  orientation 0 0 0\n:bonedata\n  begin\n    id 1\n    name arm\n"
                        "    direction 1 0 0\n    length 10\n    axis 0 0 0 xyz\n    dof rz\n  end\n"
                        ":hierarchy\n  begin\n    root arm\n  end\n";
  std::ostringstream s;
  s << ":fully-specified\n:degrees\n";
  for (int f = 0; f < frames; ++f) {
    const double z = 10.0 * f;
    s << f + 1 << "\nroot 0 0 0 0 0 0\narm " << (z > 180 ? z - 360 : z) << "\n";
  }
  std::ofstream(amc) << s.str();
}

TEST(CliPlot, QuaternionsOfAnAmcTrackThatChangesHemisphereAreDrawnContinuous) {
  TempDirGuard dir("plot_quat_amc");
  const auto asf = dir.path / "arm.asf", amc = dir.path / "arm.amc", png = dir.path / "q.png";
  WriteArmAsfAmc(asf, amc, 31);
  const CliRun run = RunMocap("plot " + ShellQuote(amc) + " --skeleton " + ShellQuote(asf) +
                              " --fps 25 --joint arm --order quat -o " + ShellQuote(png) + " --json");
  ASSERT_EQ(run.code, 0) << run.err;
  const auto image = LoadPng(png);
  ASSERT_TRUE(image);
  const Axes a = ParseAxes(run.out);
  // z = sin(a/2) rises to 1 at 180 degrees and falls to 0.5 at 300, never below 0.
  for (int f = 0; f < 31; f += 2) {
    const double half = 10.0 * f * std::acos(-1.0) / 360.0;
    EXPECT_TRUE(Near(*image, a.Px(0.04 * f), a.Py(std::sin(half)), 2, Blue)) << f;
  }
}

// Per cell of a preview grid: the box of its drawn (bone or joint) pixels; empty when none.
struct CellBox {
  int count = 0, x_min = 1 << 30, x_max = -1, y_min = 1 << 30, y_max = -1;
  double x_centre() const { return 0.5 * (x_min + x_max); }
  int width() const { return x_max - x_min + 1; }
};

std::vector<CellBox> CellBoxes(const Image& image, int columns, int rows, int cell) {
  std::vector<CellBox> boxes(static_cast<size_t>(columns * rows));
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (!Blue(image.at(x, y)) && !Red(image.at(x, y))) continue;
      CellBox& b = boxes[static_cast<size_t>(y / cell * columns + x / cell)];
      ++b.count;
      b.x_min = std::min(b.x_min, x % cell);
      b.x_max = std::max(b.x_max, x % cell);
      b.y_min = std::min(b.y_min, y % cell);
      b.y_max = std::max(b.y_max, y % cell);
    }
  }
  return boxes;
}

TEST(CliPreview, OneDrawnCellPerFrameAndTheRootMovesAcrossCells) {
  TempDirGuard dir("preview_cells");
  const auto bvh = dir.path / "walker.bvh", front = dir.path / "front.png", side = dir.path / "side.png";
  WriteWalkerBvh(bvh, 11);
  // 11 frames (at most 12: all of them) -> 4 columns x 3 rows of 160 pixels.
  const CliRun run = RunMocap("preview " + ShellQuote(bvh) + " -o " + ShellQuote(front) + " --size 160");
  ASSERT_EQ(run.code, 0) << run.err;
  auto image = LoadPng(front);
  ASSERT_TRUE(image);
  EXPECT_EQ(image->width, 4 * 160);
  EXPECT_EQ(image->height, 3 * 160);
  std::vector<CellBox> boxes = CellBoxes(*image, 4, 3, 160);
  EXPECT_EQ(std::count_if(boxes.begin(), boxes.end(), [](const CellBox& b) { return b.count > 20; }), 11);
  EXPECT_EQ(boxes[11].count, 0);

  // Three frames, 5 apart: the root moves 50 units right (+X is screen right from the front),
  // as far as the figure is wide (hips -10 to arm tip 40, one common scale).
  ASSERT_EQ(RunMocap("preview " + ShellQuote(bvh) + " -o " + ShellQuote(front) + " --frames 0,5,10 --size 200").code, 0);
  ASSERT_EQ(RunMocap("preview " + ShellQuote(bvh) + " -o " + ShellQuote(side) + " --frames 0,5,10 --size 200 --view side").code, 0);
  image = LoadPng(front);
  const auto side_image = LoadPng(side);
  ASSERT_TRUE(image && side_image);
  EXPECT_EQ(image->width, 400);
  EXPECT_EQ(image->height, 400);
  boxes = CellBoxes(*image, 2, 2, 200);
  ASSERT_GT(boxes[0].count, 0);
  ASSERT_GT(boxes[1].count, 0);
  ASSERT_GT(boxes[2].count, 0);
  EXPECT_EQ(boxes[3].count, 0);
  const double shift1 = boxes[1].x_centre() - boxes[0].x_centre(), shift2 = boxes[2].x_centre() - boxes[1].x_centre();
  EXPECT_GT(shift1, 10);
  EXPECT_NEAR(shift1, shift2, 2);
  EXPECT_NEAR(shift1, boxes[0].width(), 0.15 * boxes[0].width());
  EXPECT_NEAR(boxes[0].width(), boxes[2].width(), 2);

  // From the side the figure is edge-on (every joint at z = 0) and the root moves along the
  // line of sight: narrow, and in the same place in every cell.
  const std::vector<CellBox> side_boxes = CellBoxes(*side_image, 2, 2, 200);
  EXPECT_LT(side_boxes[0].width(), 8);
  EXPECT_GT(boxes[0].width(), 3 * side_boxes[0].width());
  EXPECT_NEAR(side_boxes[0].x_centre(), side_boxes[2].x_centre(), 1);
  EXPECT_NE(image->rgb, side_image->rgb);
}

TEST(CliPreview, TopAndPerspectiveViewsDrawEveryCell) {
  TempDirGuard dir("preview_views");
  const auto bvh = dir.path / "walker.bvh";
  WriteWalkerBvh(bvh, 30);
  for (const std::string view : {"top", "persp"}) {
    const auto png = dir.path / (view + ".png");
    const CliRun run = RunMocap("preview " + ShellQuote(bvh) + " -o " + ShellQuote(png) + " --view " + view + " --names --json");
    ASSERT_EQ(run.code, 0) << run.err;
    const auto j = ParseJson(run.out);
    EXPECT_EQ(j["frames"].size(), 12u);  // the fk default: 12 frames spread over 30
    EXPECT_EQ(j["frames"][11], 29);
    const auto image = LoadPng(png);
    ASSERT_TRUE(image);
    EXPECT_EQ(image->width, 4 * 240);
    EXPECT_EQ(image->height, 3 * 240);
    const std::vector<CellBox> boxes = CellBoxes(*image, 4, 3, 240);
    EXPECT_EQ(std::count_if(boxes.begin(), boxes.end(), [](const CellBox& b) { return b.count > 10; }), 12) << view;
  }
}

// A closed box around the walker's spine, for automatic weights: x -8..8, y 95..145, z -6..6.
void WriteBoxObj(const std::filesystem::path& path) {
  std::ostringstream s;
  for (int i = 0; i < 8; ++i) s << "v " << (i & 1 ? 8 : -8) << " " << (i & 2 ? 145 : 95) << " " << (i & 4 ? 6 : -6) << "\n";
  // Faces of the cube (1-based), counter-clockwise from outside.
  s << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
  std::ofstream(path) << s.str();
}

TEST(CliPreview, MeshIsDrawnUnderTheBonesAndMovesWithTheRoot) {
  TempDirGuard dir("preview_mesh");
  const auto bvh = dir.path / "walker.bvh", obj = dir.path / "box.obj";
  const auto bones = dir.path / "bones.png", mesh = dir.path / "mesh.png";
  WriteWalkerBvh(bvh, 11);
  WriteBoxObj(obj);
  ASSERT_EQ(RunMocap("preview " + ShellQuote(bvh) + " -o " + ShellQuote(bones) + " --frames 0,5,10 --size 200").code, 0);
  const CliRun run = RunMocap("preview " + ShellQuote(bvh) + " --mesh " + ShellQuote(obj) + " -o " + ShellQuote(mesh) +
                              " --frames 0,5,10 --size 200");
  ASSERT_EQ(run.code, 0) << run.err;
  const auto a = LoadPng(bones), b = LoadPng(mesh);
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->width, b->width);
  ASSERT_EQ(a->height, b->height);
  // The mesh's pixels: grey where the skeleton-only sheet is white. The box is as wide as the
  // hips plus 6 units, 16 of the figure's 50: its centre moves with the root as the bones do.
  std::vector<CellBox> grey(4);
  for (int y = 0; y < a->height; ++y) {
    for (int x = 0; x < a->width; ++x) {
      const uint8_t* p = b->at(x, y);
      const uint8_t* q = a->at(x, y);
      if (!(q[0] == 255 && q[1] == 255 && q[2] == 255)) continue;
      if (!(std::abs(p[0] - p[1]) < 8 && std::abs(p[1] - p[2]) < 8 && p[0] < 240)) continue;
      CellBox& c = grey[static_cast<size_t>(y / 200 * 2 + x / 200)];
      ++c.count;
      c.x_min = std::min(c.x_min, x % 200);
      c.x_max = std::max(c.x_max, x % 200);
    }
  }
  const std::vector<CellBox> skeleton = CellBoxes(*a, 2, 2, 200);
  for (int i = 0; i < 3; ++i) EXPECT_GT(grey[static_cast<size_t>(i)].count, 200) << i;
  EXPECT_EQ(grey[3].count, 0);
  const double bone_shift = skeleton[1].x_centre() - skeleton[0].x_centre();
  EXPECT_NEAR(grey[1].x_centre() - grey[0].x_centre(), bone_shift, 3);
  EXPECT_NEAR(grey[2].x_centre() - grey[1].x_centre(), bone_shift, 3);
  // 16 units wide against the skeleton's 50 (same scale in both sheets: the box lies inside
  // the figure's extent).
  EXPECT_NEAR(grey[0].width(), 16.0 / 50.0 * skeleton[0].width(), 4);
}

// Pixels whose colour differs between two pictures of one size.
size_t DifferentPixels(const Image& a, const Image& b) {
  size_t n = 0;
  for (size_t i = 0; i + 2 < a.rgb.size() && i + 2 < b.rgb.size(); i += 3) {
    n += a.rgb[i] != b.rgb[i] || a.rgb[i + 1] != b.rgb[i + 1] || a.rgb[i + 2] != b.rgb[i + 2];
  }
  return n;
}

TEST(CliPreview, ViewsFollowTheMotionsAxes) {
  TempDirGuard dir("preview_axes");
  const auto y_up = dir.path / "walker.bvh", z_up = dir.path / "walker_z.bvh";
  WriteWalkerBvh(y_up, 11);
  // The same motion re-expressed with +Z up (forward -Y): told so, every view draws it as before.
  ASSERT_EQ(RunMocap("convert " + ShellQuote(y_up) + " " + ShellQuote(z_up) + " --out-up z").code, 0);
  for (const std::string view : {"front", "side", "persp"}) {
    const auto a = dir.path / ("y_" + view + ".png"), b = dir.path / ("z_" + view + ".png"), c = dir.path / ("n_" + view + ".png");
    ASSERT_EQ(RunMocap("preview " + ShellQuote(y_up) + " --view " + view + " -o " + ShellQuote(a)).code, 0);
    ASSERT_EQ(RunMocap("preview " + ShellQuote(z_up) + " --up z --view " + view + " -o " + ShellQuote(b)).code, 0);
    ASSERT_EQ(RunMocap("preview " + ShellQuote(z_up) + " --view " + view + " -o " + ShellQuote(c)).code, 0);
    const auto ia = LoadPng(a), ib = LoadPng(b), ic = LoadPng(c);
    ASSERT_TRUE(ia && ib && ic);
    const size_t pixels = static_cast<size_t>(ia->width) * static_cast<size_t>(ia->height);
    EXPECT_LT(DifferentPixels(*ia, *ib), pixels / 1000) << view;
    // Taken as +Y up, the z-up file lies on its back: a different picture.
    EXPECT_GT(DifferentPixels(*ia, *ic), pixels / 100) << view;
  }
}

TEST(CliPlotPreview, ErrorsAreUsageOrIoAndLeaveNoOutput) {
  TempDirGuard dir("plot_preview_errors");
  const auto bvh = dir.path / "walker.bvh", png = dir.path / "out.png";
  WriteWalkerBvh(bvh, 3);
  CliRun run = RunMocap("plot " + ShellQuote(bvh) + " --joint LeftFot -o " + ShellQuote(png));
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("no joint named 'LeftFot'"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("close names: LeftFoot"), std::string::npos) << run.err;
  EXPECT_FALSE(std::filesystem::exists(png));

  // The joint must be in --compare's motion too.
  const auto arm = dir.path / "arm.bvh";
  WriteArmBvh(arm, 3, 0.04, 0, 1);
  run = RunMocap("plot " + ShellQuote(bvh) + " --joint Spine --compare " + ShellQuote(arm) + " -o " + ShellQuote(png));
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find(arm.string() + ": no joint named 'Spine'"), std::string::npos) << run.err;
  EXPECT_FALSE(std::filesystem::exists(png));

  for (const std::string command : {"preview", "plot --joint Hips"}) {
    run = RunMocap(command + " " + ShellQuote(dir.path / "absent.bvh") + " -o " + ShellQuote(png));
    EXPECT_EQ(run.code, 4) << command << ": " << run.err;
  }

  run = RunMocap("plot " + ShellQuote(bvh) + " --joint Spine --order QXZ -o " + ShellQuote(png));
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("--order"), std::string::npos) << run.err;

  run = RunMocap("preview " + ShellQuote(bvh) + " --view back -o " + ShellQuote(png));
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("--view: expected front, side, top or persp, got 'back'"), std::string::npos) << run.err;
  EXPECT_FALSE(std::filesystem::exists(png));

  run = RunMocap("preview " + ShellQuote(bvh) + " -o " + ShellQuote(dir.path / "out.jpg"));
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("PNG"), std::string::npos) << run.err;

  const auto unwritable = dir.path / "no such dir" / "out.png";
  for (const std::string& command : {"preview " + ShellQuote(bvh), "plot " + ShellQuote(bvh) + " --joint Hips"}) {
    run = RunMocap(command + " -o " + ShellQuote(unwritable));
    EXPECT_EQ(run.code, 4) << command;
    EXPECT_NE(run.err.find(unwritable.string()), std::string::npos) << run.err;
  }

  // A failed run leaves an earlier picture as it was.
  ASSERT_EQ(RunMocap("preview " + ShellQuote(bvh) + " -o " + ShellQuote(png)).code, 0);
  const std::string before = ReadText(png);
  EXPECT_EQ(RunMocap("plot " + ShellQuote(bvh) + " --joint Nope -o " + ShellQuote(png)).code, 2);
  EXPECT_EQ(ReadText(png), before);
}

}  // namespace
}  // namespace mocap::test
