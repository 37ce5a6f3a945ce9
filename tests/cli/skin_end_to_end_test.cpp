// SPDX-License-Identifier: MIT
// End to end: the MakeHuman body driven through `mocap skin`, every cache format read back.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <unordered_map>

#ifdef MOCAP_HAVE_ASSIMP
#include "mocap/formats/assimp_io.h"
#endif
#include "mocap/formats/makehuman.h"
#include "mocap/formats/motion_io.h"
#ifdef MOCAP_HAVE_OPENEXR
#include "mocap/formats/vat.h"
#endif
#include "mocap/formats/vertex_cache.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skin/skinner.h"
#include "test_data.h"

namespace mocap {
namespace {

std::string MakeHumanDir() { return (test::SharedData() / "body_models" / "makehuman").string(); }

// Bends elbows and knees, twists the forearms, on the MakeHuman skeleton.
Motion BodyMotion(const Skeleton& s) {
  Motion m{s, Clip::AtRest(s, 12, 1.0 / 24.0)};
  m.clip.rate = FrameRate::Rational(24, 1);
  const auto axis_of = [&](const char* joint) {  // bone direction (world-aligned frames)
    const int32_t j = *s.FindJoint(joint);
    for (int32_t c : s.Children(j)) return Vec3(s.rest_local[static_cast<size_t>(c)].translation.normalized());
    return Vec3(Vec3::UnitY());
  };
  for (int64_t f = 0; f < m.clip.frame_count; ++f) {
    const double a = static_cast<double>(f) / 11.0;
    const auto set = [&](const char* joint, const Quat& q) {
      m.clip.rotations[m.clip.index(f, *s.FindJoint(joint))] = q;
    };
    for (const char* side : {".L", ".R"}) {
      const std::string lo1 = std::string("lowerarm01") + side, lo2 = std::string("lowerarm02") + side;
      const std::string leg = std::string("lowerleg01") + side;
      set(lo1.c_str(), Quat(Eigen::AngleAxisd(a * 1.8, Vec3::UnitZ())));
      set(lo2.c_str(), Quat(Eigen::AngleAxisd(a * 1.5, axis_of(lo2.c_str()))));
      set(leg.c_str(), Quat(Eigen::AngleAxisd(a * 1.6, Vec3::UnitX())));
    }
  }
  return m;
}

// Runs `mocap skin` and returns its exit status.
int Skin(const std::string& motion, const std::string& out, const std::string& extra = "") {
  std::string log;
  const int rc = test::RunCommand(test::CliPath() + " skin '" + motion + "' --mesh '" + MakeHumanDir() + "' -o '" + out +
                                      "' " + extra + " 2>&1",
                                  &log);
  EXPECT_EQ(rc, 0) << log;
  return rc;
}

void ExpectAllFormatsEqual(const std::string& motion, const std::filesystem::path& dir, const std::string& method,
                           formats::VertexCache* first_out = nullptr) {
  const std::string m = "--method " + method;
  ASSERT_EQ(Skin(motion, (dir / "a.pc2").string(), m), 0);
  ASSERT_EQ(Skin(motion, (dir / "a.mdd").string(), m), 0);
  ASSERT_EQ(Skin(motion, (dir / "a_####.obj").string(), m), 0);
#ifdef MOCAP_HAVE_OPENEXR
  ASSERT_EQ(Skin(motion, (dir / "a.exr").string(), m + " --vat-normals"), 0);
#endif
  auto pc2 = formats::ReadPc2((dir / "a.pc2").string(), {});
  auto mdd = formats::ReadMdd((dir / "a.mdd").string(), {});
  auto obj = formats::ReadObjSequence((dir / "a_####.obj").string(), 0, 0, {});
  ASSERT_TRUE(pc2.ok()) << pc2.diagnostics.FormatAll();
  ASSERT_TRUE(mdd.ok()) << mdd.diagnostics.FormatAll();
  ASSERT_TRUE(obj.ok()) << obj.diagnostics.FormatAll();
  ASSERT_GT(pc2.value->frame_count(), 1u);
  EXPECT_EQ(pc2.value->vertex_count, mdd.value->vertex_count);
  EXPECT_EQ(pc2.value->positions, mdd.value->positions);  // all float32: bit-identical
  EXPECT_EQ(pc2.value->positions, obj.value->positions);
#ifdef MOCAP_HAVE_OPENEXR
  auto exr = formats::ReadVat((dir / "a.exr").string(), {});
  ASSERT_TRUE(exr.ok()) << exr.diagnostics.FormatAll();
  EXPECT_EQ(pc2.value->positions, exr.value->positions);
  EXPECT_EQ(obj.value->normals, exr.value->normals);
#endif
  if (first_out) *first_out = std::move(*pc2.value);
}

TEST(SkinEndToEnd, MakeHumanBodyMotionInEveryCacheFormat) {
  MOCAP_REQUIRE_SHARED();
  auto body = formats::LoadMakeHuman(formats::MakeHumanFolderPaths(MakeHumanDir()), {});
  ASSERT_TRUE(body.ok()) << body.diagnostics.FormatAll();
  const Motion motion = BodyMotion(body.value->skeleton);
  const auto dir = test::TempDir("skin_e2e_body");
  const std::string bvh = (dir / "body.bvh").string();
  const auto saved = formats::SaveMotion(bvh, motion, {});
  ASSERT_FALSE(saved.HasErrors()) << saved.FormatAll();
  formats::VertexCache cache;
  ExpectAllFormatsEqual(bvh, dir, "dqs", &cache);
  ASSERT_EQ(cache.frame_count(), 12u);
  // All cores by default; one thread writes the same bytes, in either precision.
  ASSERT_EQ(Skin(bvh, (dir / "one.pc2").string(), "--method dqs --threads 1"), 0);
  EXPECT_EQ(test::ReadText(dir / "one.pc2"), test::ReadText(dir / "a.pc2"));
  ASSERT_EQ(Skin(bvh, (dir / "lbs_all.pc2").string(), "--method lbs"), 0);
  ASSERT_EQ(Skin(bvh, (dir / "lbs_one.pc2").string(), "--method lbs --threads 1"), 0);
  EXPECT_EQ(test::ReadText(dir / "lbs_one.pc2"), test::ReadText(dir / "lbs_all.pc2"));
  // The default precision (auto) runs this body, near the origin, in the float kernels: the
  // same bytes as --precision float, and not those of --precision double.
  ASSERT_EQ(Skin(bvh, (dir / "lbs_float.pc2").string(), "--method lbs --precision float"), 0);
  ASSERT_EQ(Skin(bvh, (dir / "lbs_double.pc2").string(), "--method lbs --precision double"), 0);
  EXPECT_EQ(test::ReadText(dir / "lbs_float.pc2"), test::ReadText(dir / "lbs_all.pc2"));
  EXPECT_NE(test::ReadText(dir / "lbs_double.pc2"), test::ReadText(dir / "lbs_all.pc2"));

  // The rest mesh beside the cache: the body's vertices in its order, and base.obj's uvs per
  // triangle corner (MakeHuman's have seams), in the cache's units and axes.
  const auto rest = formats::ReadObj((dir / "a_rest.obj").string());
  ASSERT_TRUE(rest.ok()) << rest.diagnostics.FormatAll();
  EXPECT_EQ(rest.value->mesh.positions, body.value->skinned.mesh.positions);
  EXPECT_EQ(rest.value->mesh.triangles, body.value->skinned.mesh.triangles);
  const auto base = formats::ReadObj(MakeHumanDir() + "/base.obj");
  ASSERT_TRUE(base.ok());
  ASSERT_FALSE(base.value->corner_uvs.empty());
  ASSERT_EQ(rest.value->corner_uvs.size(), 2 * rest.value->mesh.triangles.size());
  std::unordered_map<uint64_t, size_t> base_triangle;  // its three base vertices -> triangle
  const auto key = [](uint32_t a, uint32_t b, uint32_t c) { return (uint64_t{a} << 42) | (uint64_t{b} << 21) | c; };
  for (size_t t = 0; 3 * t < base.value->mesh.triangles.size(); ++t) {
    const uint32_t* v = &base.value->mesh.triangles[3 * t];
    base_triangle[key(v[0], v[1], v[2])] = t;
  }
  size_t same = 0;
  const std::vector<uint32_t>& source = body.value->source_vertex;
  for (size_t t = 0; 3 * t < rest.value->mesh.triangles.size(); ++t) {
    const uint32_t* v = &rest.value->mesh.triangles[3 * t];
    const auto it = base_triangle.find(key(source[v[0]], source[v[1]], source[v[2]]));
    ASSERT_NE(it, base_triangle.end()) << "triangle " << t;
    same += std::equal(&rest.value->corner_uvs[6 * t], &rest.value->corner_uvs[6 * t + 6],
                       &base.value->corner_uvs[6 * it->second]);
  }
  EXPECT_EQ(same, rest.value->mesh.triangles.size() / 3);
  // With --out-units m --out-up z the rest mesh is in those, as the cache is: the body's height
  // (decimetres along y) becomes metres along z.
  ASSERT_EQ(Skin(bvh, (dir / "z.pc2").string(), "--method dqs --out-units m --out-up z"), 0);
  const auto z_rest = formats::ReadObj((dir / "z_rest.obj").string());
  ASSERT_TRUE(z_rest.ok()) << z_rest.diagnostics.FormatAll();
  const auto extent = [](const std::vector<float>& p, int axis) {
    float lo = 1e30f, hi = -1e30f;
    for (size_t i = static_cast<size_t>(axis); i < p.size(); i += 3) lo = std::min(lo, p[i]), hi = std::max(hi, p[i]);
    return static_cast<double>(hi - lo);
  };
  const double height = extent(body.value->skinned.mesh.positions, 1);
  EXPECT_NEAR(extent(z_rest.value->mesh.positions, 2), height / 10, 1e-5 * height);
  EXPECT_EQ(z_rest.value->corner_uvs, rest.value->corner_uvs);

  // The CLI's result equals in-process skinning of the same motion (the BVH round trip of the
  // rotations costs at most ~1e-6 of the 17-unit body).
  skin::Skinner skinner;
  skin::SkinnerOptions so;
  so.method = skin::SkinningMethod::kDualQuat;
  so.max_influences = 8;
  skin::WeightReport report;
  std::string error;
  ASSERT_TRUE(skinner.Init(body.value->skinned, so, report, error)) << error;
  std::vector<float> out(body.value->skinned.mesh.positions.size());
  std::vector<Mat4> model = AnimatedModelTransforms(motion.skeleton, motion.clip, 11, 12);
  ASSERT_TRUE(skinner.Run(model, out, {}));
  const auto last = cache.Frame(11);
  double worst = 0, moved = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    worst = std::max(worst, std::abs(static_cast<double>(out[i]) - last[i]));
    moved = std::max(moved, std::abs(static_cast<double>(out[i]) - body.value->skinned.mesh.positions[i]));
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(moved, 1.0);  // elbows and knees really bent (decimetres)
}

TEST(SkinEndToEnd, MakeHumanFacePoseUnitsInEveryCacheFormat) {
  MOCAP_REQUIRE_SHARED();
  const std::string bvh = (test::SharedData() / "bvh" / "makehuman" / "face-poseunits.bvh").string();
  const auto dir = test::TempDir("skin_e2e_face");
  formats::VertexCache cache;
  ExpectAllFormatsEqual(bvh, dir, "lbs", &cache);
  EXPECT_EQ(cache.frame_count(), 60u);
  // Face pose units move face vertices only: the feet stay where frame 0 has them.
  size_t moved_low = 0, moved_high = 0;
  for (size_t f = 1; f < cache.frame_count(); ++f) {
    const auto a = cache.Frame(0), b = cache.Frame(f);
    for (size_t v = 0; v < cache.vertex_count; ++v) {
      const double d = std::hypot(a[3 * v] - b[3 * v], a[3 * v + 1] - b[3 * v + 1], a[3 * v + 2] - b[3 * v + 2]);
      if (d > 1e-3) (a[3 * v + 1] < 3.0 ? moved_low : moved_high)++;
    }
  }
  EXPECT_EQ(moved_low, 0u);
  EXPECT_GT(moved_high, 100u);
}

// Times shared by the body (12 frames at 24 fps) and the face pose units.
const char* kTimes = "0,0.04,0.08,0.12,0.16,0.2,0.24,0.28,0.32,0.36,0.4,0.44";

std::string Q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

double MaxAbsDiff(const formats::VertexCache& a, const formats::VertexCache& b) {
  EXPECT_EQ(a.positions.size(), b.positions.size());
  if (a.positions.size() != b.positions.size()) return INFINITY;
  double worst = 0;
  for (size_t i = 0; i < a.positions.size(); ++i) worst = std::max(worst, std::abs(static_cast<double>(a.positions[i]) - b.positions[i]));
  return worst;
}

// The .glb that `mocap skin` writes (skin + animation): validator-clean, and read back by
// skinning it with its own animation at the same times, it gives the .pc2 written directly
// (LBS, the skinning glTF defines) within float storage of rotations, matrices and weights.
void ExpectGlbReadsBack(const std::string& motion, const std::filesystem::path& dir) {
  ASSERT_EQ(Skin(motion, (dir / "direct.pc2").string(), std::string("--method lbs --times ") + kTimes), 0);
  ASSERT_EQ(Skin(motion, (dir / "skinned.glb").string(), "--method lbs"), 0);
  std::string log;
  ASSERT_EQ(test::RunCommand("node " + Q(std::filesystem::path(MOCAP_SOURCE_DIR) / "scripts" / "gltf_validate.mjs") + " " +
                                 Q(dir / "skinned.glb") + " 2>&1",
                             &log),
            0)
      << log;
  EXPECT_NE(log.find("\"numErrors\":0"), std::string::npos) << log;
  EXPECT_NE(log.find("\"numWarnings\":0"), std::string::npos) << log;
  // The .glb is metres; the body's decimetres come back with --out-units dm.
  ASSERT_EQ(test::RunCommand(test::CliPath() + " skin " + Q(dir / "skinned.glb") + " -o " + Q(dir / "back.pc2") +
                                 " --out-units dm --times " + kTimes + " 2>&1",
                             &log),
            0)
      << log;
  auto direct = formats::ReadPc2((dir / "direct.pc2").string(), {});
  auto back = formats::ReadPc2((dir / "back.pc2").string(), {});
  ASSERT_TRUE(direct.ok() && back.ok());
  ASSERT_EQ(direct.value->frame_count(), 12u);
  const double diff = MaxAbsDiff(*direct.value, *back.value);
  std::printf("[skin e2e] %s: .glb read back vs .pc2: max %.3g units\n", motion.c_str(), diff);
  EXPECT_LT(diff, 1e-4);  // the body is 17 units tall
}

// The MakeHuman body, and BodyMotion on its skeleton saved as `dir`/body.bvh.
struct BodyAndMotion {
  std::optional<formats::MakeHumanBody> body;
  std::string bvh;
};
BodyAndMotion LoadBodyAndMotion(const std::filesystem::path& dir) {
  BodyAndMotion out;
  auto body = formats::LoadMakeHuman(formats::MakeHumanFolderPaths(MakeHumanDir()), {});
  EXPECT_TRUE(body.ok()) << body.diagnostics.FormatAll();
  if (!body.ok()) return out;
  out.bvh = (dir / "body.bvh").string();
  const auto saved = formats::SaveMotion(out.bvh, BodyMotion(body.value->skeleton), {});
  EXPECT_FALSE(saved.HasErrors()) << saved.FormatAll();
  if (!saved.HasErrors()) out.body = std::move(*body.value);
  return out;
}

TEST(SkinEndToEnd, MakeHumanGlbIsValidAndReadsBackEqual) {
  MOCAP_REQUIRE_SHARED();
  const auto dir = test::TempDir("skin_e2e_glb");
  const BodyAndMotion fixture = LoadBodyAndMotion(dir);
  ASSERT_TRUE(fixture.body);
  ExpectGlbReadsBack(fixture.bvh, dir);
  ExpectGlbReadsBack((test::SharedData() / "bvh" / "makehuman" / "face-poseunits.bvh").string(), dir);
}

#ifdef MOCAP_HAVE_ASSIMP
// FBX (ASCII) and Collada meshes through Assimp: the MakeHuman body written by Assimp's
// exporters, skinned by `mocap skin --mesh body.dae|.fbx`, gives the same vertices as the
// MakeHuman folder itself. Assimp's importers may reorder vertices, so vertices are matched by
// their rest positions.
TEST(SkinEndToEnd, FbxAndColladaMeshesSkinLikeTheSource) {
  MOCAP_REQUIRE_SHARED();
  const auto dir = test::TempDir("skin_e2e_assimp");
  const BodyAndMotion fixture = LoadBodyAndMotion(dir);
  ASSERT_TRUE(fixture.body);
  const formats::MakeHumanBody& body = *fixture.body;
  const std::string& bvh = fixture.bvh;
  ASSERT_EQ(Skin(bvh, (dir / "direct.pc2").string(), std::string("--method lbs --times ") + kTimes), 0);
  auto direct = formats::ReadPc2((dir / "direct.pc2").string(), {});
  ASSERT_TRUE(direct.ok());
  const auto& rest = body.skinned.mesh.positions;
  const size_t n = rest.size() / 3;
  // Source vertices by rest position on a grid of 1 mm cells (the body is in decimetres).
  const double cell = 0.01;
  const auto key = [&](double x, double y, double z) {
    return std::to_string(std::llround(x / cell)) + "," + std::to_string(std::llround(y / cell)) + "," +
           std::to_string(std::llround(z / cell));
  };
  std::unordered_multimap<std::string, size_t> grid;
  for (size_t v = 0; v < n; ++v) grid.emplace(key(rest[3 * v], rest[3 * v + 1], rest[3 * v + 2]), v);

  for (const auto& [id, ext] : {std::pair{"fbxa", ".fbx"}, std::pair{"collada", ".dae"}}) {
    SCOPED_TRACE(id);
    const auto mesh_path = dir / (std::string("body") + ext);
    const auto d = formats::ExportWithAssimp(mesh_path.string(), id, body.skeleton, {},
                                             std::span<const skin::SkinnedMesh>(&body.skinned, 1));
    ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
    std::string log;
    // The exporters write metres (Collada) or centimetres (FBX); the BVH's values are the body's
    // decimetres, and the cache comes back in them.
    ASSERT_EQ(test::RunCommand(test::CliPath() + " skin " + Q(bvh) + " --units dm --mesh " + Q(mesh_path) +
                                   " --method lbs --out-units dm -o " + Q(dir / (std::string("via_") + id + ".pc2")) +
                                   " --times " + kTimes + " 2>&1",
                               &log),
              0)
        << log;
    formats::AssimpImportOptions ao;
    auto imported = formats::ImportWithAssimp(mesh_path.string(), ao);
    ASSERT_TRUE(imported.ok()) << imported.diagnostics.FormatAll();
    std::vector<float> imported_rest;
    const CoordinateChange to_body = ChangeBetween(imported.value->skeleton.coords, body.skeleton.coords);
    EXPECT_NEAR(to_body.scale, std::string(ext) == ".fbx" ? 0.1 : 10.0, 1e-12);
    for (skin::SkinnedMesh sm : imported.value->skinned_meshes) {
      skin::ChangeCoordinates(sm, to_body);
      imported_rest.insert(imported_rest.end(), sm.mesh.positions.begin(), sm.mesh.positions.end());
    }
    auto via = formats::ReadPc2((dir / (std::string("via_") + id + ".pc2")).string(), {});
    ASSERT_TRUE(via.ok());
    ASSERT_EQ(via.value->vertex_count * 3, imported_rest.size());
    ASSERT_EQ(via.value->frame_count(), direct.value->frame_count());
    // Match each imported vertex to the source vertex at its rest position (3x3x3 cells).
    size_t unmatched = 0;
    double worst = 0;
    for (size_t v = 0; v < via.value->vertex_count; ++v) {
      const double x = imported_rest[3 * v], y = imported_rest[3 * v + 1], z = imported_rest[3 * v + 2];
      size_t best = n;
      double best_d = 1e-4;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const auto range = grid.equal_range(key(x + dx * cell, y + dy * cell, z + dz * cell));
            for (auto it = range.first; it != range.second; ++it) {
              const size_t s = it->second;
              const double dd = std::hypot(rest[3 * s] - x, rest[3 * s + 1] - y, rest[3 * s + 2] - z);
              if (dd < best_d) best_d = dd, best = s;
            }
          }
      if (best == n) {
        ++unmatched;
        continue;
      }
      for (size_t f = 0; f < via.value->frame_count(); ++f) {
        const auto a = via.value->Frame(f), b = direct.value->Frame(f);
        for (size_t c = 0; c < 3; ++c) worst = std::max(worst, std::abs(static_cast<double>(a[3 * v + c]) - b[3 * best + c]));
      }
    }
    std::printf("[skin e2e] %s: %u vertices via Assimp (source %zu), unmatched %zu, max difference %.3g units\n", id,
                via.value->vertex_count, n, unmatched, worst);
    EXPECT_EQ(unmatched, 0u);
    EXPECT_LT(worst, 1e-4);  // text formats (measured: FBX 7e-6, Collada 1e-6 of a 17-unit body)
  }
}
#endif  // MOCAP_HAVE_ASSIMP

TEST(SkinEndToEnd, ExitCodesForBadInvocations) {
  MOCAP_REQUIRE_SHARED();
  const auto dir = test::TempDir("skin_e2e_bad");
  const std::string bvh = (test::SharedData() / "bvh" / "makehuman" / "face-poseunits.bvh").string();
  std::string log;
  EXPECT_EQ(test::RunCommand(test::CliPath() + " skin '" + bvh + "' --mesh '" + MakeHumanDir() + "' -o '" +
                                 (dir / "x.txt").string() + "' 2>&1", &log), 2) << log;
  EXPECT_EQ(test::RunCommand(test::CliPath() + " skin '" + bvh + "' --mesh '" + MakeHumanDir() + "' -o '" +
                                 (dir / "x.pc2").string() + "' --method wobble 2>&1", &log), 2) << log;
  EXPECT_EQ(test::RunCommand(test::CliPath() + " skin '" + (dir / "missing.bvh").string() + "' --mesh '" + MakeHumanDir() +
                                 "' -o '" + (dir / "x.pc2").string() + "' 2>&1", &log), 4) << log;
  // What an output cannot carry: a warning, and under --strict a failure before writing.
  const std::string base = test::CliPath() + " skin '" + bvh + "' --mesh '" + MakeHumanDir() + "' ";
  EXPECT_EQ(test::RunCommand(base + "--method dqs --influences 8 -o " + Q(dir / "dqs.glb") + " 2>&1", &log), 0) << log;
  EXPECT_NE(log.find("glTF skins are linear blend skinning"), std::string::npos) << log;
  EXPECT_EQ(test::RunCommand(base + "--method dqs --strict -o " + Q(dir / "strict.glb") + " 2>&1", &log), 3) << log;
  EXPECT_FALSE(std::filesystem::exists(dir / "strict.glb"));
  // The body has vertices with more than 8 influences: dropping them is a loss under --strict.
  EXPECT_EQ(test::RunCommand(base + "--strict -o " + Q(dir / "strict.pc2") + " 2>&1", &log), 3) << log;
  EXPECT_NE(log.find("truncated"), std::string::npos) << log;
  EXPECT_FALSE(std::filesystem::exists(dir / "strict.pc2"));
}

}  // namespace
}  // namespace mocap
