// SPDX-License-Identifier: MIT
// glTF mesh sequences (WriteGltfMeshSequence): the Khronos glTF-Validator accepts them with no
// error or warning, our reader and three.js (scripts/gltf_readback.mjs) show exactly each frame's
// positions at its time and no other frame's, and hostile inputs are errors with nothing written.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>

#include "mocap/formats/gltf.h"
#include "mocap/skin/mesh_normals.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A strip of 2 x `columns` vertices waving along z, a different wave per frame, with the
// area-weighted normals of each frame; times 5..5+frames-1 frames of BVH's 0.0083333 s (values that
// float32 rounds both up and down) plus 1 ms on odd frames, so not on one grid.
GltfMeshSequence Wave(size_t frames, uint32_t columns) {
  GltfMeshSequence s;
  s.name = "wave";
  s.vertex_count = 2 * columns;
  for (uint32_t c = 0; c + 1 < columns; ++c) {
    s.triangles.insert(s.triangles.end(), {2 * c, 2 * c + 2, 2 * c + 1, 2 * c + 1, 2 * c + 2, 2 * c + 3});
  }
  for (size_t f = 0; f < frames; ++f) {
    s.times_s.push_back(static_cast<double>(5 + f) * 0.0083333 + (f % 2 ? 1e-3 : 0.0));
    skin::Mesh mesh;
    mesh.triangles = s.triangles;
    for (uint32_t v = 0; v < s.vertex_count; ++v) {
      const double x = 0.1 * (v / 2), y = 0.25 * (v % 2);
      mesh.positions.insert(mesh.positions.end(), {static_cast<float>(x), static_cast<float>(y),
                                                   static_cast<float>(0.05 * std::sin(3 * x + 0.7 * static_cast<double>(f)))});
    }
    skin::ComputeVertexNormals(mesh);
    s.positions.insert(s.positions.end(), mesh.positions.begin(), mesh.positions.end());
    s.normals.insert(s.normals.end(), mesh.normals.begin(), mesh.normals.end());
  }
  return s;
}

// Frame f's xyz triples of `values` (empty when `values` is).
std::vector<float> FrameValues(const std::vector<float>& values, uint32_t vertex_count, size_t f) {
  if (values.empty()) return {};
  const size_t n = 3 * static_cast<size_t>(vertex_count);
  return std::vector<float>(values.begin() + static_cast<std::ptrdiff_t>(f * n),
                            values.begin() + static_cast<std::ptrdiff_t>((f + 1) * n));
}
std::vector<float> FramePositions(const GltfMeshSequence& s, size_t f) { return FrameValues(s.positions, s.vertex_count, f); }

// The frame that should show at time t: the last whose time is at or before t (frame 0 before
// the first), from the times as given, not from the file.
size_t FrameAt(const GltfMeshSequence& s, double t) {
  size_t f = 0;
  while (f + 1 < s.times_s.size() && s.times_s[f + 1] <= t) ++f;
  return f;
}

// Every frame's time, the midpoints between them, a time before the first and one after the last.
std::vector<double> QueryTimes(const GltfMeshSequence& s) {
  std::vector<double> times = {s.times_s.front() / 2};
  for (size_t f = 0; f < s.times_s.size(); ++f) {
    times.push_back(s.times_s[f]);
    if (f + 1 < s.times_s.size()) times.push_back((s.times_s[f] + s.times_s[f + 1]) / 2);
  }
  times.push_back(s.times_s.back() + 1);
  return times;
}

// scripts/gltf_readback.mjs over `files`, each sampled at `times`: validator + three.js.
json ReadWithThreeJs(const fs::path& dir, const std::vector<fs::path>& files, const std::vector<double>& times) {
  json request = json::array();
  for (const fs::path& f : files) request.push_back({{"file", f.string()}, {"times", times}});
  const fs::path request_file = dir / "request.json";
  std::ofstream(request_file) << request.dump();
  std::string out;
  const int rc = test::RunCommand("node '" + std::string(MOCAP_SOURCE_DIR) + "/scripts/gltf_readback.mjs' '" +
                                  request_file.string() + "'", &out);
  EXPECT_EQ(rc, 0) << out.substr(0, 2000);
  const json readings = json::parse(out, nullptr, false);
  EXPECT_TRUE(readings.is_array() && readings.size() == files.size()) << out.substr(0, 2000);
  return readings;
}

// The validator finds nothing at all (no error, warning, info or hint), three.js loaded the file
// and, at every query time, shows exactly one mesh: the expected frame's, at its positions.
void ExpectThreeJsPlaysFrames(const json& reading, const GltfMeshSequence& s, const std::vector<double>& times) {
  SCOPED_TRACE(reading.value("file", ""));
  const json& v = reading["validator"];
  std::printf("validator: %s\n", v.dump().c_str());
  EXPECT_EQ(v["numErrors"], 0) << v["messages"].dump(1);
  EXPECT_EQ(v["numWarnings"], 0) << v["messages"].dump(1);
  EXPECT_EQ(v["numInfos"], 0) << v["messages"].dump(1);
  EXPECT_EQ(v["numHints"], 0) << v["messages"].dump(1);
  ASSERT_FALSE(reading.contains("error")) << reading.value("error", "");
  ASSERT_EQ(reading["visible_meshes"].size(), times.size());
  for (size_t i = 0; i < times.size(); ++i) {
    SCOPED_TRACE("t = " + std::to_string(times[i]));
    const json& shown = reading["visible_meshes"][i];
    ASSERT_EQ(shown.size(), 1u) << shown.dump().substr(0, 300);
    const size_t f = FrameAt(s, times[i]);
    EXPECT_EQ(shown[0]["node"], f);
    std::vector<float> positions;
    for (const json& x : shown[0]["positions"]) positions.push_back(static_cast<float>(x.get<double>()));
    EXPECT_EQ(positions, FramePositions(s, f));  // float equality: the file's values, untransformed
  }
}

// Our reader: one primitive per frame with the frame's positions, normals and the shared
// triangles; at every query time exactly one node has a non-singular world matrix, the identity,
// on the expected frame's mesh.
void ExpectOurReaderPlaysFrames(const fs::path& path, const GltfMeshSequence& s, const std::vector<double>& times) {
  SCOPED_TRACE(path.string());
  const auto read = ReadGltfFile(path.string(), GltfReadOptions{});
  ASSERT_TRUE(read.ok()) << read.diagnostics.FormatAll();
  EXPECT_EQ(read.diagnostics.warning_count(), 0u) << read.diagnostics.FormatAll();
  const GltfAsset& asset = *read.value;
  const size_t frames = s.times_s.size();
  ASSERT_EQ(asset.nodes.size(), frames);
  ASSERT_EQ(asset.primitives.size(), frames);
  ASSERT_EQ(asset.animations.size(), frames > 1 ? 1u : 0u);
  for (size_t f = 0; f < frames; ++f) {
    const skin::Mesh& g = asset.primitives[f].geometry;
    EXPECT_EQ(g.positions, FramePositions(s, f)) << "frame " << f;
    EXPECT_EQ(g.normals, FrameValues(s.normals, s.vertex_count, f)) << "frame " << f;
    EXPECT_EQ(g.triangles, s.triangles);
  }
  const std::vector<Mat4> world = SampleNodeWorld(asset, frames > 1 ? 0 : -1, times);
  for (size_t i = 0; i < times.size(); ++i) {
    std::vector<size_t> shown;
    for (size_t node = 0; node < frames; ++node) {
      if (world[i * frames + node].determinant() != 0) shown.push_back(node);
    }
    ASSERT_EQ(shown.size(), 1u) << "t = " << times[i];
    EXPECT_EQ(shown[0], FrameAt(s, times[i])) << "t = " << times[i];
    EXPECT_EQ(asset.nodes[shown[0]].mesh, static_cast<int32_t>(shown[0]));
    EXPECT_TRUE(world[i * frames + shown[0]].isIdentity(0)) << "t = " << times[i];
  }
}

TEST(GltfMeshSequence, ValidatorCleanAndPlayedFrameByFrameByThreeJsAndOurReader) {
  test::TempDirGuard dir("gltf_mesh_sequence");
  const GltfMeshSequence s = Wave(7, 9);
  const fs::path glb = dir.path / "wave.glb", gltf = dir.path / "wave.gltf";
  GltfWriteOptions options;
  options.source_file = "/somewhere/body.scape";
  options.options_text = "test";
  const Diagnostics written = WriteGltfMeshSequence(glb.string(), s, options);
  ASSERT_FALSE(written.HasErrors()) << written.FormatAll();
  options.binary = false;
  ASSERT_FALSE(WriteGltfMeshSequence(gltf.string(), s, options).HasErrors());
  ASSERT_TRUE(fs::exists(dir.path / "wave.bin"));
  const std::vector<double> times = QueryTimes(s);
  const json readings = ReadWithThreeJs(dir.path, {glb, gltf}, times);
  ASSERT_EQ(readings.size(), 2u);
  for (const json& reading : readings) {
    ExpectThreeJsPlaysFrames(reading, s, times);
    ASSERT_EQ(reading["animations"].size(), 1u);
    EXPECT_EQ(reading["animations"][0]["name"], "wave");
    EXPECT_EQ(reading["animations"][0]["tracks"].size(), s.times_s.size());
    EXPECT_EQ(reading["nodes"][3]["name"], "wave_3");
  }
  ExpectOurReaderPlaysFrames(glb, s, times);
  ExpectOurReaderPlaysFrames(gltf, s, times);
  const auto asset = ReadGltfFile(glb.string(), GltfReadOptions{});
  ASSERT_TRUE(asset.ok());
  EXPECT_EQ(asset.value->generator, "mocapkit");
}

TEST(GltfMeshSequence, OneFrameIsAStaticMeshAndManyVerticesTake32BitIndices) {
  test::TempDirGuard dir("gltf_mesh_sequence_one");
  const GltfMeshSequence one = Wave(1, 5);
  // 70,000 vertices: past what 16-bit indices can address.
  GltfMeshSequence big = Wave(2, 35000);
  const fs::path one_path = dir.path / "one.glb", big_path = dir.path / "big.glb";
  ASSERT_FALSE(WriteGltfMeshSequence(one_path.string(), one, GltfWriteOptions{}).HasErrors());
  ASSERT_FALSE(WriteGltfMeshSequence(big_path.string(), big, GltfWriteOptions{}).HasErrors());
  const std::vector<double> one_times = QueryTimes(one), big_times = QueryTimes(big);
  const json a = ReadWithThreeJs(dir.path, {one_path}, one_times);
  const json b = ReadWithThreeJs(dir.path, {big_path}, big_times);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  ExpectThreeJsPlaysFrames(a[0], one, one_times);
  EXPECT_TRUE(a[0]["animations"].empty());
  ExpectThreeJsPlaysFrames(b[0], big, big_times);
  ExpectOurReaderPlaysFrames(one_path, one, one_times);
  ExpectOurReaderPlaysFrames(big_path, big, big_times);
}

// Key times are float32 rounded down: a frame shows from its own double time even where float32
// rounds that time up (so a reader asking at exactly the time must not see the previous frame).
TEST(GltfMeshSequence, FrameShowsAtItsExactTimeWhereFloatRoundsUp) {
  test::TempDirGuard dir("gltf_mesh_sequence_round");
  GltfMeshSequence s = Wave(3, 4);
  s.normals.clear();
  s.times_s = {0.0, 0.1, 0.2};  // float32(0.1) = 0.100000001490116..., float32(0.2) likewise above
  ASSERT_GT(static_cast<double>(static_cast<float>(0.1)), 0.1);
  const fs::path path = dir.path / "round.glb";
  ASSERT_FALSE(WriteGltfMeshSequence(path.string(), s, GltfWriteOptions{}).HasErrors());
  const json r = ReadWithThreeJs(dir.path, {path}, s.times_s);
  ASSERT_EQ(r.size(), 1u);
  ExpectThreeJsPlaysFrames(r[0], s, s.times_s);
  ExpectOurReaderPlaysFrames(path, s, s.times_s);
}

// Each hostile sequence is refused with an error naming the problem; neither a new file nor a
// .bin appears, and an existing output stays as it was.
TEST(GltfMeshSequence, HostileInputsAreErrorsWithNothingWritten) {
  test::TempDirGuard dir("gltf_mesh_sequence_bad");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const float fnan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<std::pair<std::string, std::function<void(GltfMeshSequence&)>>> cases = {
      {"needs at least one vertex", [](GltfMeshSequence& s) { s.vertex_count = 0; }},
      {"needs at least one vertex and one frame", [](GltfMeshSequence& s) { s.times_s.clear(); s.positions.clear(); s.normals.clear(); }},
      {"expected a positive multiple of 3", [](GltfMeshSequence& s) { s.triangles.pop_back(); }},
      {"expected a positive multiple of 3", [](GltfMeshSequence& s) { s.triangles.clear(); }},
      {"not below the vertex count 8", [](GltfMeshSequence& s) { s.triangles[4] = 8; }},
      {"position values for 3 frames of 8 vertices", [](GltfMeshSequence& s) { s.positions.pop_back(); }},
      {"position values for 2 frames of 8 vertices", [](GltfMeshSequence& s) { s.times_s.pop_back(); }},
      {"is 7, not below the vertex count 7", [](GltfMeshSequence& s) { s.vertex_count = 7; }},
      {"normal values for", [](GltfMeshSequence& s) { s.normals.resize(s.normals.size() - 3); }},
      {"frame 2: time 0.05 s is not after the previous frame's 0.06 s", [](GltfMeshSequence& s) { s.times_s = {0, 0.06, 0.05}; }},
      {"frame 1: time 0 s is not after", [](GltfMeshSequence& s) { s.times_s = {0, 0, 1}; }},
      {"is not a finite time >= 0", [](GltfMeshSequence& s) { s.times_s[0] = -0.5; }},
      {"frame 1: time", [nan](GltfMeshSequence& s) { s.times_s[1] = nan; }},
      {"frame 2: time 1e+39 s is not a finite time >= 0 that float32 holds", [](GltfMeshSequence& s) { s.times_s[2] = 1e39; }},
      {"too close to the previous frame's for float32", [](GltfMeshSequence& s) { s.times_s = {1, 1 + 1e-12, 2}; }},
      {"frame 1, vertex 2: position is not finite", [fnan](GltfMeshSequence& s) { s.positions[3 * (8 + 2) + 1] = fnan; }},
      {"frame 2, vertex 0: position is not finite",
       [](GltfMeshSequence& s) { s.positions[3 * 16] = std::numeric_limits<float>::infinity(); }},
      {"frame 0, vertex 5: normal is not of unit length", [fnan](GltfMeshSequence& s) { s.normals[3 * 5] = fnan; }},
      {"frame 2, vertex 7: normal is not of unit length", [](GltfMeshSequence& s) { std::fill_n(s.normals.begin() + 3 * 23, 3, 0.0f); }},
      {"frame 1, vertex 1: normal is not of unit length", [](GltfMeshSequence& s) { s.normals[3 * 9 + 2] += 0.5f; }},
  };
  const fs::path existing = dir.path / "existing.glb";
  std::ofstream(existing) << "previous";
  for (const auto& [expected, mutate] : cases) {
    SCOPED_TRACE(expected);
    GltfMeshSequence s = Wave(3, 4);
    mutate(s);
    for (bool binary : {true, false}) {
      GltfWriteOptions options;
      options.binary = binary;
      const fs::path path = dir.path / (binary ? "bad.glb" : "bad.gltf");
      const Diagnostics d = WriteGltfMeshSequence(path.string(), s, options);
      ASSERT_TRUE(d.HasErrors());
      EXPECT_NE(d.FormatAll().find(expected), std::string::npos) << d.FormatAll();
      EXPECT_NE(d.FormatAll().find(path.filename().string()), std::string::npos) << d.FormatAll();
      EXPECT_FALSE(fs::exists(path));
      EXPECT_FALSE(fs::exists(dir.path / "bad.bin"));
    }
    EXPECT_TRUE(WriteGltfMeshSequence(existing.string(), s, GltfWriteOptions{}).HasErrors());
    EXPECT_EQ(test::ReadText(existing), "previous");
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()), 1);  // existing.glb only
}

}  // namespace
}  // namespace mocap::formats
