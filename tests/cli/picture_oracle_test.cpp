// SPDX-License-Identifier: MIT
// mocap preview and mocap plot on real motions: a CMU walk, the same walk retargeted onto the
// MakeHuman skeleton, and the MakeHuman body. Each drawn figure is measured in the PNG (decoded
// with stb_image) against positions computed elsewhere, projected with what `preview --json`
// reports: Blender's joint positions for the CMU walk (shared oracles), `mocap fk` for the
// retarget (fk itself is checked against the oracles in fk_oracle tests), and the vertices of
// `mocap skin` for the body. The curves' extrema are checked against the channel values read
// from the files by a parser of this test's own.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.h"
#include "png_probe.h"
#include "test_data.h"

namespace mocap::test {
namespace {

using Point = std::array<double, 3>;

// What `preview --json` says about where points go (README, "mocap preview").
struct Sheet {
  int columns = 0, cell_px = 0, caption_px = 0;
  double m[9] = {};  // to_view, row-major
  Point right{}, up{}, forward{}, eye{};
  bool perspective = false;
  double scale = 1, u0 = 0, v0 = 0, margin = 0, dot_radius = 0;

  static double Dot(const Point& a, const Point& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

  // Pixel (x, y) of input point p in cell `cell`.
  std::array<double, 2> Pixel(const Point& p, size_t cell) const {
    Point q{};
    for (int r = 0; r < 3; ++r) q[r] = m[3 * r] * p[0] + m[3 * r + 1] * p[1] + m[3 * r + 2] * p[2];
    double u = Dot(q, right), v = Dot(q, up);
    if (perspective) {
      const Point d{q[0] - eye[0], q[1] - eye[1], q[2] - eye[2]};
      const double depth = Dot(d, forward);
      u = Dot(d, right) / depth;
      v = Dot(d, up) / depth;
    }
    const double cx = static_cast<double>(static_cast<int>(cell) % columns * cell_px);
    const double cy = static_cast<double>(static_cast<int>(cell) / columns * cell_px);
    return {cx + margin + (u - u0) * scale, cy + margin + (v0 - v) * scale};
  }
};

Point ToPoint(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

Sheet ParseSheet(const std::string& text) {
  const auto j = ParseJson(text);
  Sheet s;
  if (j.is_discarded() || !j.contains("projection")) return s;
  s.columns = j["columns"];
  s.cell_px = j["cell_px"];
  s.caption_px = j["caption_px"];
  const auto& p = j["projection"];
  for (int i = 0; i < 9; ++i) s.m[i] = p["to_view"][static_cast<size_t>(i)];
  s.right = ToPoint(p["right"]);
  s.up = ToPoint(p["up"]);
  s.forward = ToPoint(p["forward"]);
  s.perspective = p["perspective"];
  if (s.perspective) s.eye = ToPoint(p["eye"]);
  s.scale = p["scale"];
  s.u0 = p["u0"];
  s.v0 = p["v0"];
  s.margin = p["margin"];
  s.dot_radius = p["dot_radius"];
  return s;
}

struct Box {
  double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min, y_min = x_min, y_max = -x_min;
  int count = 0;
  void Add(double x, double y) {
    x_min = std::min(x_min, x);
    x_max = std::max(x_max, x);
    y_min = std::min(y_min, y);
    y_max = std::max(y_max, y);
    ++count;
  }
};

// Every side of `drawn` within `tolerance` pixels of the same side of `expected` grown by `grow`;
// returns the largest difference.
double ExpectBoxesMatch(const Box& drawn, const Box& expected, double grow, double tolerance, const std::string& what) {
  EXPECT_GT(drawn.count, 0) << what << ": nothing drawn";
  EXPECT_NEAR(drawn.x_min, expected.x_min - grow, tolerance) << what << " left";
  EXPECT_NEAR(drawn.x_max, expected.x_max + grow, tolerance) << what << " right";
  EXPECT_NEAR(drawn.y_min, expected.y_min - grow, tolerance) << what << " top";
  EXPECT_NEAR(drawn.y_max, expected.y_max + grow, tolerance) << what << " bottom";
  return std::max({std::abs(drawn.x_min - expected.x_min + grow), std::abs(drawn.x_max - expected.x_max - grow),
                   std::abs(drawn.y_min - expected.y_min + grow), std::abs(drawn.y_max - expected.y_max - grow)});
}

// Pixels of a cell's drawing area (inside its border, above its caption) that pass `test`.
template <class Test>
Box CellPixels(const Image& image, const Sheet& sheet, size_t cell, Test test) {
  Box box;
  const int cx = static_cast<int>(cell) % sheet.columns * sheet.cell_px;
  const int cy = static_cast<int>(cell) / sheet.columns * sheet.cell_px;
  for (int y = cy + 1; y < cy + sheet.cell_px - sheet.caption_px; ++y) {
    for (int x = cx + 1; x < cx + sheet.cell_px - 1; ++x) {
      if (test(x, y, image.at(x, y))) box.Add(x + 0.5, y + 0.5);  // pixel centres
    }
  }
  return box;
}

// Joint positions per frame in the oracle schema (shared/oracles, `fk --schema oracle`).
struct Poses {
  std::vector<int64_t> frames;
  std::vector<std::vector<Point>> joints;  // [frame][joint]
};

Poses ParsePoses(const nlohmann::json& j) {
  Poses p;
  if (j.is_discarded()) return p;
  for (const auto& f : j["frames"]) p.frames.push_back(f.get<int64_t>());
  for (const auto& frame : j["positions"]) {
    p.joints.emplace_back();
    for (const auto& q : frame) p.joints.back().push_back(ToPoint(q));
  }
  return p;
}

std::string FrameList(const std::vector<int64_t>& frames) {
  std::string s;
  for (int64_t f : frames) s += (s.empty() ? "" : ",") + std::to_string(f);
  return s;
}

// The red joint dots of every cell against the projected joints: the drawn box is the joints'
// box grown by the dot radius (within 2 px), and every joint has red under it.
void ExpectJointsDrawnAt(const std::filesystem::path& motion, const Poses& poses, const std::string& what) {
  ASSERT_FALSE(poses.frames.empty()) << what;
  TempDirGuard dir("picture_oracle");
  const auto png = dir.path / "sheet.png";
  const CliRun run = RunMocap("preview " + ShellQuote(motion) + " -o " + ShellQuote(png) + " --frames " +
                              FrameList(poses.frames) + " --size 320 --json");
  ASSERT_EQ(run.code, 0) << run.err;
  const Sheet sheet = ParseSheet(run.out);
  ASSERT_GT(sheet.columns, 0) << run.out;
  const auto image = LoadPng(png);
  ASSERT_TRUE(image);
  double worst = 0;
  for (size_t c = 0; c < poses.frames.size(); ++c) {
    Box expected;
    size_t missing = 0;
    for (const Point& p : poses.joints[c]) {
      const auto [x, y] = sheet.Pixel(p, c);
      expected.Add(x, y);
      missing += !Near(*image, x, y, 1, Red);
    }
    const Box drawn = CellPixels(*image, sheet, c, [](int, int, const uint8_t* px) { return Red(px); });
    worst = std::max(worst, ExpectBoxesMatch(drawn, expected, sheet.dot_radius - 0.5, 2.0,
                                             what + " frame " + std::to_string(poses.frames[c])));
    EXPECT_EQ(missing, 0u) << what << " frame " << poses.frames[c];
  }
  std::printf("%s: joint boxes within %.2f px over %zu cells\n", what.c_str(), worst, poses.frames.size());
}

TEST(PictureOracle, CmuWalkJointsAreDrawnWhereBlenderPutsThem) {
  MOCAP_REQUIRE_SHARED();
  const auto oracle = ParseJson(ReadText(SharedOracles() / "bvh/cmu_cgspeed/01_01.bvh.json"));
  ASSERT_FALSE(oracle.is_discarded());
  const Poses poses = ParsePoses(oracle);
  ASSERT_EQ(poses.frames.size(), 12u);
  ExpectJointsDrawnAt(SharedData() / "bvh/cmu_cgspeed/01_01.bvh", poses, "01_01");
}

std::filesystem::path MakeHumanDir() { return SharedData() / "body_models/makehuman"; }

// CMU 01_01 retargeted onto the MakeHuman skeleton, written to `out` (decimetres, undeclared).
void RetargetWalkOntoMakeHuman(const std::filesystem::path& out) {
  const CliRun run = RunMocap("retarget " + ShellQuote(SharedData() / "bvh/cmu_cgspeed/01_01.bvh") + " --to " +
                              ShellQuote(MakeHumanDir() / "default.mhskel") + " -o " + ShellQuote(out));
  ASSERT_EQ(run.code, 0) << run.err;
}

TEST(PictureOracle, RetargetedWalkJointsAreDrawnWhereFkPutsThem) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("picture_retarget");
  const auto out = dir.path / "walk_mh.bvh";
  ASSERT_NO_FATAL_FAILURE(RetargetWalkOntoMakeHuman(out));
  const CliRun fk = RunMocap("fk " + ShellQuote(out) + " --schema oracle --frames 0,400,800,1200,1600,2000");
  ASSERT_EQ(fk.code, 0) << fk.err;
  const Poses poses = ParsePoses(ParseJson(fk.out));
  ASSERT_EQ(poses.frames.size(), 6u);
  ASSERT_GT(poses.joints[0].size(), 100u);  // the MakeHuman skeleton's 163 joints
  ExpectJointsDrawnAt(out, poses, "retarget");
}

// A PC2 file's frames (README, vertex caches).
std::vector<std::vector<Point>> ReadPc2(const std::filesystem::path& path) {
  const std::string bytes = ReadText(path);
  std::vector<std::vector<Point>> frames;
  if (bytes.size() < 32 || bytes.compare(0, 12, std::string("POINTCACHE2\0", 12)) != 0) return frames;
  int32_t points = 0, samples = 0;
  std::memcpy(&points, bytes.data() + 16, 4);
  std::memcpy(&samples, bytes.data() + 28, 4);
  if (bytes.size() != 32 + 12ull * static_cast<size_t>(points) * static_cast<size_t>(samples)) return frames;
  const char* at = bytes.data() + 32;
  for (int32_t s = 0; s < samples; ++s) {
    frames.emplace_back();
    for (int32_t v = 0; v < points; ++v, at += 12) {
      float xyz[3];
      std::memcpy(xyz, at, 12);
      frames.back().push_back({xyz[0], xyz[1], xyz[2]});
    }
  }
  return frames;
}

// A BVH's frame time and the values of one channel of one joint on every frame, read here.
struct Channel {
  double frame_time = 0;
  int64_t frames = 0;
  std::vector<double> values;
};

Channel ReadBvhChannel(const std::filesystem::path& path, const std::string& joint, const std::string& channel) {
  std::istringstream in(ReadText(path));
  std::string word, current;
  int column = 0, wanted = -1;
  Channel c;
  while (in >> word && word != "MOTION") {
    if (word == "ROOT" || word == "JOINT") in >> current;
    if (word == "End") current.clear();
    if (word == "CHANNELS") {
      int n = 0;
      in >> n;
      for (int i = 0; i < n; ++i, ++column) {
        in >> word;
        if (current == joint && word == channel) wanted = column;
      }
    }
  }
  in >> word >> c.frames >> word >> word >> c.frame_time;  // Frames: N  Frame Time: T
  if (wanted < 0) return c;
  for (int64_t f = 0; f < c.frames; ++f) {
    double v = 0;
    for (int i = 0; i < column; ++i) {
      in >> v;
      if (i == wanted) c.values.push_back(v);
    }
  }
  return c;
}

bool Green(const uint8_t* p) { return p[1] > p[0] + 60 && p[1] > p[2] + 40; }

// `plot` of one joint in the file's own channel order draws its three angle curves through the
// channels' values: each curve's highest and lowest points are where the file has them, and no
// pixel of its colour lies beyond them.
void ExpectCurvesThroughChannels(const std::filesystem::path& bvh, const std::string& joint,
                                 const std::string& order, const std::string& what) {
  TempDirGuard dir("picture_plot");
  const auto png = dir.path / "plot.png";
  const CliRun run = RunMocap("plot " + ShellQuote(bvh) + " --joint " + ShellQuote(joint) + " -o " + ShellQuote(png) + " --json");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_EQ(ParseJson(run.out)["order"], order) << what;
  const Axes a = ParseAxes(run.out);
  const auto image = LoadPng(png);
  ASSERT_TRUE(image);
  const struct {
    const char* channel;
    bool (*colour)(const uint8_t*);
  } curves[] = {{"Xrotation", Red}, {"Yrotation", Green}, {"Zrotation", Blue}};
  for (const auto& curve : curves) {
    const Channel c = ReadBvhChannel(bvh, joint, curve.channel);
    ASSERT_GT(c.values.size(), 10u) << what << " " << curve.channel;
    const auto hi = std::max_element(c.values.begin(), c.values.end());
    const auto lo = std::min_element(c.values.begin(), c.values.end());
    const double t_hi = c.frame_time * static_cast<double>(hi - c.values.begin());
    const double t_lo = c.frame_time * static_cast<double>(lo - c.values.begin());
    EXPECT_TRUE(Near(*image, a.Px(t_hi), a.Py(*hi), 2, curve.colour)) << what << " " << curve.channel << " max " << *hi;
    EXPECT_TRUE(Near(*image, a.Px(t_lo), a.Py(*lo), 2, curve.colour)) << what << " " << curve.channel << " min " << *lo;
    double top = std::numeric_limits<double>::infinity(), bottom = -top;
    for (int y = static_cast<int>(a.top) + 1; y < static_cast<int>(a.bottom); ++y) {
      for (int x = static_cast<int>(a.left) + 1; x < static_cast<int>(a.right); ++x) {
        if (!curve.colour(image->at(x, y))) continue;
        top = std::min(top, y + 0.5);
        bottom = std::max(bottom, y + 0.5);
      }
    }
    // The line is 2 px wide: its pixels reach about a pixel beyond the extremes' rows.
    EXPECT_NEAR(top, a.Py(*hi), 2.5) << what << " " << curve.channel;
    EXPECT_NEAR(bottom, a.Py(*lo), 2.5) << what << " " << curve.channel;
  }
}

TEST(PictureOracle, CmuWalkCurvesPeakWhereTheFileDoes) {
  MOCAP_REQUIRE_SHARED();
  // Channels Zrotation Yrotation Xrotation: R = Rz Ry Rx, order "XYZ" (x applied first).
  ExpectCurvesThroughChannels(SharedData() / "bvh/cmu_cgspeed/01_01.bvh", "LeftUpLeg", "XYZ", "01_01");
}

TEST(PictureOracle, RetargetedCurvesPeakWhereTheFileDoes) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("picture_retarget_plot");
  const auto out = dir.path / "walk_mh.bvh";
  ASSERT_NO_FATAL_FAILURE(RetargetWalkOntoMakeHuman(out));
  const std::string first = ReadText(out).substr(0, 4000);
  const size_t channels = first.find("CHANNELS 3", first.find("upperleg01.L"));
  ASSERT_NE(channels, std::string::npos);
  // The order plot reports is the file's: the channels' rotation letters, last applied first.
  std::istringstream names(first.substr(channels + 10, 60));
  std::string c0, c1, c2;
  names >> c0 >> c1 >> c2;
  const std::string order = {c2[0], c1[0], c0[0]};
  ExpectCurvesThroughChannels(out, "upperleg01.L", order, "retarget");
}

// The MakeHuman body skinned by the CMU walk retargeted onto its skeleton: the mesh's grey
// pixels against its vertices as `mocap skin` writes them at the cells' times, above the ground
// line (which is grey too). From the front, where the body is large in its cells; from the side
// the common framing of a walk 30 dm long makes the body small, and the skeleton's 163 joint dots
// cover its outline.
TEST(PictureOracle, MakeHumanBodyIsDrawnWhereSkinPutsItsVertices) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("picture_body");
  const auto walk = dir.path / "walk_mh.bvh";
  ASSERT_NO_FATAL_FAILURE(RetargetWalkOntoMakeHuman(walk));
  const Channel timing = ReadBvhChannel(walk, "", "");
  ASSERT_GT(timing.frames, 40);
  const int64_t n = timing.frames;
  const std::vector<int64_t> frames = {0, n / 3, 2 * n / 3};
  const auto png = dir.path / "body.png", cache = dir.path / "body.pc2";
  for (const char* view : {"front"}) {
    const CliRun run = RunMocap("preview " + ShellQuote(walk) + " --mesh " + ShellQuote(MakeHumanDir()) + " -o " +
                                ShellQuote(png) + " --frames " + FrameList(frames) + " --view " + view + " --size 320 --json");
    ASSERT_EQ(run.code, 0) << run.err;
    const Sheet sheet = ParseSheet(run.out);
    ASSERT_GT(sheet.columns, 0) << run.out;
    std::ostringstream times;
    times.precision(17);
    for (int64_t f : frames) times << (f ? "," : "") << timing.frame_time * static_cast<double>(f);
    const CliRun skin = RunMocap("skin " + ShellQuote(walk) + " --mesh " + ShellQuote(MakeHumanDir()) + " --times " +
                                 times.str() + " -o " + ShellQuote(cache));
    ASSERT_EQ(skin.code, 0) << skin.err;
    const auto vertices = ReadPc2(cache);
    ASSERT_EQ(vertices.size(), frames.size());
    const auto image = LoadPng(png);
    ASSERT_TRUE(image);
    for (size_t c = 0; c < frames.size(); ++c) {
      Box projected;
      std::vector<std::array<double, 2>> pixels;
      for (const Point& p : vertices[c]) pixels.push_back(sheet.Pixel(p, c));
      double ground = -std::numeric_limits<double>::infinity();  // the lowest point's row
      for (const auto& px : pixels) ground = std::max(ground, px[1]);
      for (const auto& px : pixels) {
        if (px[1] < ground - 4) projected.Add(px[0], px[1]);
      }
      const Box drawn = CellPixels(*image, sheet, c, [&](int, int y, const uint8_t* p) {
        const double row = y - static_cast<int>(c) / sheet.columns * sheet.cell_px;
        const double ground_row = ground - static_cast<int>(c) / sheet.columns * sheet.cell_px;
        const bool grey = std::abs(p[0] - p[1]) <= 6 && std::abs(p[1] - p[2]) <= 6 && p[0] >= 80 && p[0] <= 245;
        return grey && row + 0.5 < ground_row - 4;
      });
      const std::string what = std::string(view) + " frame " + std::to_string(frames[c]);
      EXPECT_GT(drawn.count, 2000) << what;
      EXPECT_NEAR(drawn.x_min, projected.x_min, 2.0) << what << " left";
      EXPECT_NEAR(drawn.x_max, projected.x_max, 2.0) << what << " right";
      EXPECT_NEAR(drawn.y_min, projected.y_min, 2.0) << what << " top";
      std::printf("body %s: left %+.2f right %+.2f top %+.2f px\n", what.c_str(), drawn.x_min - projected.x_min,
                  drawn.x_max - projected.x_max, drawn.y_min - projected.y_min);
    }
  }
}

}  // namespace
}  // namespace mocap::test
