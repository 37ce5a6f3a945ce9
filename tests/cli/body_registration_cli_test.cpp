// SPDX-License-Identifier: MIT
// mocap register and mocap deform-transfer as processes: outputs, --json, and located errors.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <numbers>

#include "cli_run.h"
#include "mocap/formats/vertex_cache.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

fs::path Sumner(const char* name) { return SharedData() / "body_models" / "sumner_deftransfer" / name; }
void WriteText(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

TEST(DeformTransferCli, HorseToCamelWritesACacheOfTheCamel) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("deform_transfer");
  const fs::path out = dir.path / "camel.pc2";
  const CliRun r = RunMocap("deform-transfer --source-ref " + ShellQuote(Sumner("horse_ref.obj")) + " --source-posed " +
                            ShellQuote(Sumner("horse-01.obj")) + " " + ShellQuote(Sumner("horse_ref.obj")) +
                            " --target-ref " + ShellQuote(Sumner("camel_ref.obj")) + " --markers " +
                            ShellQuote(Sumner("horse_camel.cons")) + " -o " + ShellQuote(out));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("2 frames of 21887 vertices"), std::string::npos) << r.out;
  // The camel's fins are reported once, located at the face of the first.
  EXPECT_NE(r.err.find("camel_ref.obj:56367:1: warning[BODY004]: triangle 12584: edge 6393-6416 is non-manifold"),
            std::string::npos)
      << r.err;
  const auto cache = formats::ReadPc2(out.string(), {});
  ASSERT_TRUE(cache.ok()) << cache.diagnostics.FormatAll();
  ASSERT_EQ(cache.value->frame_count(), 2u);
  // The second pose is the horse's rest pose: the camel's rest pose comes out.
  const auto camel = formats::ReadObj(Sumner("camel_ref.obj").string());
  ASSERT_TRUE(camel.ok());
  const std::span<const float> rest = cache.value->Frame(1);
  double worst = 0;
  for (size_t i = 0; i < rest.size(); ++i) worst = std::max(worst, double(std::abs(rest[i] - camel.value->mesh.positions[i])));
  EXPECT_LT(worst, 1e-5);
}

// The same meshes as PLY (ASCII, floats written to round-trip exactly) give the same cache.
TEST(DeformTransferCli, PlyMeshesTransferAsTheirObjs) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("deform_transfer_ply");
  const auto as_ply = [&](const char* name) {
    const auto obj = formats::ReadObj(Sumner(name).string());
    EXPECT_TRUE(obj.ok());
    const skin::Mesh& m = obj.value->mesh;
    std::string ply = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(m.vertex_count()) +
                      "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                      std::to_string(m.triangle_count()) + "\nproperty list uchar int vertex_indices\nend_header\n";
    char text[64];
    for (size_t v = 0; v < m.vertex_count(); ++v) {
      std::snprintf(text, sizeof text, "%.9g %.9g %.9g\n", m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]);
      ply += text;
    }
    for (size_t t = 0; t < m.triangle_count(); ++t) {
      ply += "3 " + std::to_string(m.triangles[3 * t]) + " " + std::to_string(m.triangles[3 * t + 1]) + " " +
             std::to_string(m.triangles[3 * t + 2]) + "\n";
    }
    const fs::path out = dir.path / (fs::path(name).stem().string() + ".ply");
    WriteText(out, ply);
    return out;
  };
  const fs::path horse = as_ply("horse_ref.obj"), posed = as_ply("horse-01.obj"), camel = as_ply("camel_ref.obj");
  const std::string markers = " --markers " + ShellQuote(Sumner("horse_camel.cons"));
  const CliRun a = RunMocap("deform-transfer --source-ref " + ShellQuote(Sumner("horse_ref.obj")) + " --source-posed " +
                            ShellQuote(Sumner("horse-01.obj")) + " --target-ref " + ShellQuote(Sumner("camel_ref.obj")) +
                            markers + " -o " + ShellQuote(dir.path / "a.pc2"));
  ASSERT_EQ(a.code, 0) << a.err;
  const CliRun b = RunMocap("deform-transfer --source-ref " + ShellQuote(horse) + " --source-posed " + ShellQuote(posed) +
                            " --target-ref " + ShellQuote(camel) + markers + " -o " + ShellQuote(dir.path / "b.pc2"));
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(ReadText(dir.path / "a.pc2"), ReadText(dir.path / "b.pc2"));
}

TEST(DeformTransferCli, LocatesBrokenInputs) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("deform_transfer_errors");
  WriteText(dir.path / "bad.cons", "2\n1, 2\n3 x\n");
  const std::string meshes = "--source-ref " + ShellQuote(Sumner("horse_ref.obj")) + " --target-ref " +
                             ShellQuote(Sumner("camel_ref.obj")) + " -o " + ShellQuote(dir.path / "o.obj");
  CliRun r = RunMocap("deform-transfer " + meshes + " --source-posed " + ShellQuote(Sumner("horse-01.obj")) +
                      " --markers " + ShellQuote(dir.path / "bad.cons"));
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("bad.cons:3:3: error[GEN005]: expected a vertex index, found 'x'"), std::string::npos) << r.err;
  WriteText(dir.path / "far.json", R"({"pairs": [[0, 1], [8431, 2]]})");
  r = RunMocap("deform-transfer " + meshes + " --source-posed " + ShellQuote(Sumner("horse-01.obj")) + " --markers " +
               ShellQuote(dir.path / "far.json"));
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("far.json: error[GEN005]: /pairs/1: source vertex 8431 out of range"), std::string::npos) << r.err;
  // A posed mesh of another topology; a degenerate triangle.
  WriteText(dir.path / "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 4\nf 1 2 3\n");
  r = RunMocap("deform-transfer " + meshes + " --source-posed " + ShellQuote(dir.path / "flat.obj") + " --markers " +
               ShellQuote(Sumner("horse_camel.cons")));
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("flat.obj:6:1: error[BODY004]: triangle 1 (vertices 0, 1, 2) is degenerate"), std::string::npos) << r.err;
  const std::string camel_posed = " --source-posed " + ShellQuote(Sumner("camel_ref.obj")) + " --markers " +
                                  ShellQuote(Sumner("horse_camel.cons"));
  r = RunMocap("deform-transfer " + meshes + camel_posed);
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("camel_ref.obj: error[BODY004]: has 21887 vertices, the reference"), std::string::npos) << r.err;
  // --strict: the camel's fins are errors.
  r = RunMocap("deform-transfer " + meshes + camel_posed + " --strict");
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("camel_ref.obj:56367:1: error[BODY004]: triangle 12584"), std::string::npos) << r.err;
}

// The horse registered onto a shuffled point cloud of itself, stretched and moved, with 6 markers.
TEST(RegisterCli, HorseOntoAShuffledStretchedCloud) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("register");
  const auto horse = formats::ReadObj(Sumner("horse_ref.obj").string());
  ASSERT_TRUE(horse.ok());
  const std::vector<float>& p = horse.value->mesh.positions;
  const size_t n = p.size() / 3;
  std::string cloud;
  std::vector<size_t> slot(n);
  for (size_t k = 0; k < n; ++k) {
    const size_t v = (k * 7919) % n;  // a permutation: 7919 is prime and does not divide n
    slot[v] = k;
    cloud += "v " + std::to_string(1.1 * p[3 * v] + 0.3) + " " + std::to_string(p[3 * v + 1]) + " " +
             std::to_string(0.95 * p[3 * v + 2] - 0.2) + "\n";
  }
  WriteText(dir.path / "cloud.obj", cloud);
  std::string markers = R"({"pairs": [)";
  for (size_t v : {0u, 1500u, 3000u, 4500u, 6000u, 7500u}) markers += (v ? ", [" : "[") + std::to_string(v) + ", " + std::to_string(slot[v]) + "]";
  WriteText(dir.path / "markers.json", markers + "]}");
  const fs::path out = dir.path / "out.obj";
  const CliRun r = RunMocap("register " + ShellQuote(Sumner("horse_ref.obj")) + " " + ShellQuote(dir.path / "cloud.obj") +
                            " -o " + ShellQuote(out) + " --markers " + ShellQuote(dir.path / "markers.json") + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = ParseJson(r.out);
  ASSERT_FALSE(j.is_discarded()) << r.out;
  EXPECT_EQ(j["vertices"], n);
  EXPECT_EQ(j["stages"].size(), 7u);
  for (const auto& stage : j["stages"]) {  // each stage factors at its first step, reuses it after
    EXPECT_GE(stage["factorizations"].get<int>(), 1) << stage;
    EXPECT_LE(stage["factorizations"].get<int>(), stage["iterations"].get<int>()) << stage;
  }
  EXPECT_LT(j["mean_distance"].get<double>(), 2e-3);  // the horse is about 1.8 units long
  const auto registered = formats::ReadObj(out.string());
  ASSERT_TRUE(registered.ok());
  EXPECT_EQ(registered.value->mesh.triangles, horse.value->mesh.triangles);
}

// The shortest text that reads back to the same float.
std::string FloatText(float x) {
  char b[32];
  return std::string(b, std::to_chars(b, b + sizeof b, x).ptr);
}

// A small closed template (a warped UV sphere) and a stretched, reordered cloud of it written both
// as an OBJ and as a binary PLY (with an unknown property before x) of the same floats: the two
// registrations must write the same bytes.
TEST(RegisterCli, APlyTargetRegistersAsItsObj) {
  TempDirGuard dir("register_ply");
  const int rings = 8, segments = 12;
  std::vector<float> p = {0, -1, 0};
  for (int r = 1; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const double theta = std::numbers::pi * r / rings, phi = 2 * std::numbers::pi * s / segments;
      p.insert(p.end(), {static_cast<float>(std::sin(theta) * std::cos(phi) * (1.3 - 0.3 * std::cos(theta))),
                         static_cast<float>(-std::cos(theta)), static_cast<float>(0.7 * std::sin(theta) * std::sin(phi))});
    }
  }
  p.insert(p.end(), {0, 1, 0});
  const size_t n = p.size() / 3;
  std::string obj;
  for (size_t v = 0; v < n; ++v) obj += "v " + FloatText(p[3 * v]) + " " + FloatText(p[3 * v + 1]) + " " + FloatText(p[3 * v + 2]) + "\n";
  const auto ring = [&](int r, int s) { return 2 + (r - 1) * segments + s % segments; };  // 1-based
  for (int s = 0; s < segments; ++s) {
    obj += "f 1 " + std::to_string(ring(1, s + 1)) + " " + std::to_string(ring(1, s)) + "\n";
    obj += "f " + std::to_string(n) + " " + std::to_string(ring(rings - 1, s)) + " " + std::to_string(ring(rings - 1, s + 1)) + "\n";
    for (int r = 1; r + 1 < rings; ++r) {
      obj += "f " + std::to_string(ring(r, s)) + " " + std::to_string(ring(r, s + 1)) + " " + std::to_string(ring(r + 1, s + 1)) +
             " " + std::to_string(ring(r + 1, s)) + "\n";
    }
  }
  WriteText(dir.path / "template.obj", obj);
  std::string cloud_obj;
  std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(n) +
                    "\nproperty uchar quality\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (size_t k = 0; k < n; ++k) {
    const size_t v = (k * 7) % n;  // a permutation: 7 does not divide n = 86
    const float q[3] = {1.2f * p[3 * v] + 0.1f, 0.9f * p[3 * v + 1], p[3 * v + 2] - 0.2f};
    cloud_obj += "v " + FloatText(q[0]) + " " + FloatText(q[1]) + " " + FloatText(q[2]) + "\n";
    ply += '\x7f';
    ply.append(reinterpret_cast<const char*>(q), sizeof q);  // little-endian on the machines we build on
  }
  WriteText(dir.path / "cloud.obj", cloud_obj);
  WriteText(dir.path / "cloud.ply", ply);
  const std::string tmpl = ShellQuote(dir.path / "template.obj");
  const CliRun from_obj = RunMocap("register " + tmpl + " " + ShellQuote(dir.path / "cloud.obj") + " -o " + ShellQuote(dir.path / "a.obj"));
  ASSERT_EQ(from_obj.code, 0) << from_obj.err;
  const CliRun from_ply = RunMocap("register " + tmpl + " " + ShellQuote(dir.path / "cloud.ply") + " -o " + ShellQuote(dir.path / "b.obj"));
  ASSERT_EQ(from_ply.code, 0) << from_ply.err;
  EXPECT_EQ(ReadText(dir.path / "a.obj"), ReadText(dir.path / "b.obj"));
  // A hostile PLY target is refused at its count.
  const CliRun hostile = RunMocap("register " + tmpl + " " + ShellQuote(OwnData() / "hostile" / "ply_billion_vertices.ply") +
                                  " -o " + ShellQuote(dir.path / "c.obj"));
  EXPECT_EQ(hostile.code, 3);
  EXPECT_NE(hostile.err.find("ply_billion_vertices.ply:3:16: error[GEN002]"), std::string::npos) << hostile.err;
  EXPECT_FALSE(fs::exists(dir.path / "c.obj"));
}

TEST(RegisterCli, LocatesBadMarkers) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("register_errors");
  WriteText(dir.path / "m.json", R"({"pairs": [[0, -1]]})");
  const CliRun r = RunMocap("register " + ShellQuote(Sumner("horse_ref.obj")) + " " + ShellQuote(Sumner("horse-01.obj")) +
                            " -o " + ShellQuote(dir.path / "o.obj") + " --markers " + ShellQuote(dir.path / "m.json"));
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("m.json: error[GEN005]: /pairs/0/1: expected a vertex index"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace mocap::test
