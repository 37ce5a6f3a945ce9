// SPDX-License-Identifier: MIT
// Assimp interchange: export with Assimp's FBX/Collada exporters and read back; the shared glTF
// samples read through Assimp give the same joint positions as through tinygltf.
#include <gtest/gtest.h>

#include <algorithm>
#include <tuple>
#include <fstream>
#include <vector>
#include <iostream>

#include "mocap/formats/assimp_io.h"
#include "mocap/formats/motion_io.h"
#include "mocap/formats/gltf.h"
#include "mocap/skeleton/coordinate_system.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "test_data.h"
#include "test_math.h"

namespace mocap::formats {
namespace {

namespace fs = std::filesystem;

// Assimp stores float32 and its FBX/Collada writers print ~9 significant digits.
constexpr double kAssimpRel = 1e-5;

struct Rig {
  Skeleton skeleton;
  Clip clip;
  skin::SkinnedMesh mesh;
};

Rig MakeRig() {
  Rig rig;
  Transform t;
  rig.skeleton.AddJoint("Hips", -1, t);
  t.translation = Vec3(0, 10, 0);
  rig.skeleton.AddJoint("Spine", 0, t);
  t.translation = Vec3(3, 8, 1);
  t.rotation = Quat(Eigen::AngleAxisd(0.4, Vec3::UnitX()));
  rig.skeleton.AddJoint("Head", 1, t);
  rig.clip = Clip::AtRest(rig.skeleton, 10, 1.0 / 30);
  rig.clip.name = "move";
  rig.clip.translation_animated[0] = 1;
  for (int64_t f = 0; f < 10; ++f) {
    rig.clip.translation_key(f, 0) = Vec3(0.5 * f, 90, 0);
    rig.clip.rotations[rig.clip.index(f, 1)] = Quat(Eigen::AngleAxisd(0.1 * f, Vec3(0, 1, 0.2).normalized()));
    rig.clip.rotations[rig.clip.index(f, 2)] = Quat(Eigen::AngleAxisd(0.4 + 0.05 * f, Vec3::UnitX()));
  }
  rig.mesh.mesh.name = "skin";
  rig.mesh.mesh.positions = {0, 0, 0, 1, 10, 0, 0, 18, 1};
  rig.mesh.mesh.triangles = {0, 1, 2};
  rig.mesh.binding.joints = {0, 1, 2};
  rig.mesh.binding.influences.offsets = {0, 1, 3, 4};
  rig.mesh.binding.influences.joints = {0, 1, 0, 2};
  rig.mesh.binding.influences.weights = {1.0f, 0.75f, 0.25f, 1.0f};
  return rig;
}

// Joint world positions of `b` (matched by name) against `a`, every frame.
double MaxFkError(const Skeleton& a, const Clip& ca, const Skeleton& b, const Clip& cb) {
  double worst = 0;
  const int64_t frames = std::min(ca.frame_count, cb.frame_count);
  for (int64_t f = 0; f < frames; ++f) {
    std::vector<Vec3> ja, sa, jb, sb;
    FramePositions(a, ca, f, ja, sa);
    FramePositions(b, cb, f, jb, sb);
    for (int32_t j = 0; j < a.joint_count(); ++j) {
      const auto k = b.FindJoint(a.names[static_cast<size_t>(j)]);
      if (!k) return INFINITY;
      worst = std::max(worst, (ja[static_cast<size_t>(j)] - jb[static_cast<size_t>(*k)]).norm());
    }
  }
  return worst;
}

TEST(AssimpIo, FbxAndColladaRoundTripKeepFk) {
  const Rig rig = MakeRig();
  const fs::path dir = test::TempDir("assimp_rt");
  const Extent extent = MotionExtent(rig.skeleton, rig.clip);
  for (const auto& [id, ext] : {std::pair{"fbxa", ".fbx"}, std::pair{"collada", ".dae"}}) {
    SCOPED_TRACE(id);
    const fs::path path = dir / (std::string("rig") + ext);
    const Diagnostics d = ExportWithAssimp(path.string(), id, rig.skeleton, std::span<const Clip>(&rig.clip, 1),
                                           std::span<const skin::SkinnedMesh>(&rig.mesh, 1));
    ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
    AssimpImportOptions options;
    options.sample_rate = FrameRate::Rational(30, 1);
    auto back = ImportWithAssimp(path.string(), options);
    ASSERT_TRUE(back.ok()) << back.diagnostics.FormatAll();
    ASSERT_EQ(back.value->clips.size(), 1u);
    EXPECT_EQ(back.value->clips[0].frame_count, rig.clip.frame_count);
    const double err = MaxFkError(rig.skeleton, rig.clip, back.value->skeleton, back.value->clips[0]);
    std::cout << "[assimp] " << id << " round trip max FK error " << err << " (extent " << extent.diagonal << ")\n";
    EXPECT_LE(err, kAssimpRel * extent.diagonal);
    ASSERT_EQ(back.value->skinned_meshes.size(), 1u);
    const auto& sm = back.value->skinned_meshes[0];
    EXPECT_EQ(sm.mesh.vertex_count(), 3u);
    EXPECT_EQ(sm.binding.joints.size(), 3u);
    EXPECT_EQ(sm.binding.influences.vertex_count(), 3u);
  }
  // Binary FBX: Assimp 5.2 cannot re-import its own binary FBX, so check the container only.
  const Diagnostics binary = ExportWithAssimp((dir / "rig_bin.fbx").string(), "fbx", rig.skeleton,
                                              std::span<const Clip>(&rig.clip, 1), std::span<const skin::SkinnedMesh>(&rig.mesh, 1));
  ASSERT_FALSE(binary.HasErrors()) << binary.FormatAll();
  EXPECT_EQ(test::ReadText(dir / "rig_bin.fbx").substr(0, 18), "Kaydara FBX Binary");
  // And through the generic entry points.
  Motion motion{rig.skeleton, rig.clip};
  ASSERT_FALSE(SaveMotion((dir / "m.dae").string(), motion, SaveOptions{}).HasErrors());
  LoadOptions lo;
  lo.sample_rate = FrameRate::Rational(30, 1);
  auto loaded = LoadMotion((dir / "m.dae").string(), lo);
  ASSERT_TRUE(loaded.ok()) << loaded.value.has_value() << " errors " << loaded.diagnostics.error_count() << " "
                           << loaded.diagnostics.FormatAll();
  EXPECT_LE(MaxFkError(rig.skeleton, rig.clip, loaded.value->motion.skeleton, loaded.value->motion.clip), kAssimpRel * extent.diagonal);
  fs::remove_all(dir);
}

// A rig in centimetres with Z up written through Assimp: FBX declares (in GlobalSettings, read
// back from Assimp's metadata) centimetres, Y up, Z front; Collada metres and Y_UP; the values
// come back converted exactly. A Collada <unit> other than 1 is applied by Assimp.
TEST(AssimpIo, UnitsAndAxesAreDeclaredAndReadBack) {
  Rig rig = MakeRig();
  rig.skeleton.coords.meters_per_unit = 0.01;
  rig.skeleton.coords.unit_origin = Origin::kOption;
  rig.skeleton.coords.axes = AxisSystem{Axis::kPosZ, Axis::kNegY, Handedness::kRight};
  rig.skeleton.coords.axes_origin = Origin::kOption;
  const fs::path dir = test::TempDir("assimp_units");
  const Mat3 c = AxisChange(rig.skeleton.coords.axes, kGltfAxes);
  for (const auto& [id, ext, mpu] : {std::tuple{"fbxa", ".fbx", 0.01}, std::tuple{"collada", ".dae", 1.0}}) {
    SCOPED_TRACE(id);
    const fs::path path = dir / (std::string("rig") + ext);
    const Diagnostics d = ExportWithAssimp(path.string(), id, rig.skeleton, std::span<const Clip>(&rig.clip, 1), {});
    ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
    EXPECT_NE(d.FormatAll().find("axes converted from +z up, -y forward"), std::string::npos) << d.FormatAll();
    AssimpImportOptions options;
    auto back = ImportWithAssimp(path.string(), options);
    ASSERT_TRUE(back.ok()) << back.diagnostics.FormatAll();
    const CoordinateSystem& coords = back.value->skeleton.coords;
    EXPECT_DOUBLE_EQ(coords.meters_per_unit, mpu);
    EXPECT_EQ(coords.unit_origin, Origin::kDeclared);
    EXPECT_EQ(coords.axes, kGltfAxes);
    EXPECT_EQ(coords.axes_origin, Origin::kDeclared);
    std::vector<Vec3> ja, sa, jb, sb;
    double worst = 0;
    for (int64_t f = 0; f < rig.clip.frame_count; ++f) {
      FramePositions(rig.skeleton, rig.clip, f, ja, sa);
      FramePositions(back.value->skeleton, back.value->clips[0], f, jb, sb);
      for (int32_t j = 0; j < rig.skeleton.joint_count(); ++j) {
        const auto k = back.value->skeleton.FindJoint(rig.skeleton.names[static_cast<size_t>(j)]);
        ASSERT_TRUE(k.has_value());
        const Vec3 expected = (0.01 / mpu) * (c * ja[static_cast<size_t>(j)]);
        worst = std::max(worst, (jb[static_cast<size_t>(*k)] - expected).norm() / (0.01 / mpu));
      }
    }
    EXPECT_LE(worst, 1e-4) << "in the rig's centimetres";
  }
  // A Collada file declaring centimetres: Assimp scales the root, the scene reads as metres.
  std::string text = test::ReadText(dir / "rig.dae");
  const std::string metre = "<unit name=\"meter\" meter=\"1\" />";
  ASSERT_NE(text.find(metre), std::string::npos) << text.substr(0, 600);
  text.replace(text.find(metre), metre.size(), "<unit name=\"centimeter\" meter=\"0.01\" />");
  std::ofstream(dir / "cm.dae") << text;
  auto metres = ImportWithAssimp((dir / "rig.dae").string(), {});
  auto centimetres = ImportWithAssimp((dir / "cm.dae").string(), {});
  ASSERT_TRUE(metres.ok() && centimetres.ok());
  Motion m{metres.value->skeleton, metres.value->clips[0]}, cm{centimetres.value->skeleton, centimetres.value->clips[0]};
  EXPECT_NEAR(RestHeight(cm), 0.01 * RestHeight(m), 1e-9);
  EXPECT_GT(RestHeight(m), 0.005);  // the rig is 1 cm tall along its +z up
  fs::remove_all(dir);
}

// Files an import opens by name (here OBJ's mtllib) resolve inside the input's folder only.
TEST(AssimpIo, ImportOpensNoFileOutsideTheInputFolder) {
  const fs::path dir = test::TempDir("assimp_jail");
  fs::create_directories(dir / "model");
  std::ofstream(dir / "secret.mtl") << "newmtl secret\nKd 1 0 0\n";
  std::ofstream(dir / "model" / "inside.mtl") << "newmtl inside\nKd 0 1 0\n";
  const auto write_obj = [&](const std::string& mtllib) {
    std::ofstream(dir / "model" / "m.obj") << "mtllib " << mtllib << "\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  };
  // "..", and a symbolic link inside the folder that points out of it. (Assimp's OBJ reader
  // puts the folder before an absolute mtllib name, so that one never leaves the folder.)
  std::error_code ec;
  fs::create_symlink(dir / "secret.mtl", dir / "model" / "link.mtl", ec);
  std::vector<std::string> outside_names = {"../secret.mtl"};
  if (!ec) outside_names.push_back("link.mtl");
  for (const std::string& name : outside_names) {
    SCOPED_TRACE(name);
    write_obj(name);
    auto r = ImportWithAssimp((dir / "model" / "m.obj").string(), {});
    ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();  // the geometry still loads
    EXPECT_NE(r.diagnostics.FormatAll().find("refused to open"), std::string::npos) << r.diagnostics.FormatAll();
    EXPECT_NE(r.diagnostics.FormatAll().find(name), std::string::npos) << r.diagnostics.FormatAll();
  }
  write_obj("inside.mtl");
  auto ok = ImportWithAssimp((dir / "model" / "m.obj").string(), {});
  ASSERT_TRUE(ok.ok()) << ok.diagnostics.FormatAll();
  EXPECT_EQ(ok.diagnostics.FormatAll().find("refused"), std::string::npos) << ok.diagnostics.FormatAll();
  // The input itself may be a link to a file elsewhere.
  fs::create_directories(dir / "links");
  fs::create_symlink(dir / "model" / "m.obj", dir / "links" / "m.obj", ec);
  if (!ec) {
    auto linked = ImportWithAssimp((dir / "links" / "m.obj").string(), {});
    EXPECT_TRUE(linked.ok()) << linked.diagnostics.FormatAll();
  }
  fs::remove_all(dir);
}

TEST(AssimpIo, ReportsUnreadableInput) {
  const fs::path dir = test::TempDir("assimp_bad");
  std::ofstream(dir / "junk.fbx") << "this is not an FBX file";
  auto r = ImportWithAssimp((dir / "junk.fbx").string(), AssimpImportOptions{});
  EXPECT_FALSE(r.value.has_value());
  EXPECT_TRUE(r.diagnostics.HasErrors());
  auto missing = ImportWithAssimp((dir / "none.dae").string(), AssimpImportOptions{});
  EXPECT_FALSE(missing.value.has_value());
  fs::remove_all(dir);
}

// The same glTF through tinygltf (ours) and through Assimp: same world joint positions.
TEST(AssimpIo, SharedGltfSamplesAgreeWithTinygltf) {
  MOCAP_REQUIRE_SHARED();
  size_t files = 0;
  for (const char* name : {"gltf/RiggedSimple/RiggedSimple.glb", "gltf/CesiumMan/CesiumMan.glb", "gltf/Fox/glTF-Binary/Fox.glb",
                           "gltf/asset_generator/Animation_Skin/Animation_Skin_01.gltf", "gltf/RiggedFigure/RiggedFigure.glb"}) {
    SCOPED_TRACE(name);
    const std::string path = (test::SharedData() / name).string();
    auto ours = ReadGltfFile(path, GltfReadOptions{});
    ASSERT_TRUE(ours.ok()) << ours.diagnostics.FormatAll();
    AssimpImportOptions options;
    options.sample_rate = FrameRate::Rational(30, 1);
    auto theirs = ImportWithAssimp(path, options);
    ASSERT_TRUE(theirs.ok()) << theirs.diagnostics.FormatAll();
    const AssimpScene& scene = *theirs.value;
    ASSERT_FALSE(scene.clips.empty());
    const Clip& clip = scene.clips[0];
    const std::vector<Mat4> model = AnimatedModelTransforms(scene.skeleton, clip, 0, clip.frame_count);
    const size_t joints = static_cast<size_t>(scene.skeleton.joint_count());
    const double duration = ours.value->animations[0].duration_s;
    test::ErrorStats err;
    double size = 0;
    for (int64_t f = 0; f < clip.frame_count; f += 5) {
      const double t = std::min(f / 30.0, duration);
      const auto world = SampleNodeWorld(*ours.value, 0, std::span<const double>(&t, 1));
      for (size_t n = 0; n < ours.value->nodes.size(); ++n) {
        const std::string& node_name = ours.value->nodes[n].name;
        if (node_name.empty()) continue;
        const auto j = scene.skeleton.FindJoint(node_name);
        if (!j) continue;  // Assimp renames or drops some nodes
        // Assimp's root node may add a transform above the glTF roots: compare relative to it.
        const bool root_is_gltf_node = std::any_of(ours.value->nodes.begin(), ours.value->nodes.end(),
                                                   [&](const GltfNode& g) { return g.name == scene.skeleton.names[0]; });
        const Mat4 root = root_is_gltf_node ? Mat4::Identity() : Mat4(model[static_cast<size_t>(f) * joints]);
        const Vec3 a = (root.inverse() * model[static_cast<size_t>(f) * joints + static_cast<size_t>(*j)]).topRightCorner<3, 1>();
        const Vec3 b = world[n].topRightCorner<3, 1>();
        err.Add((a - b).norm(), node_name + " frame " + std::to_string(f));
        size = std::max(size, b.norm());
      }
    }
    std::cout << "[assimp] " << name << " vs tinygltf " << err.Summary() << "\n";
    EXPECT_GT(err.count, 0u);
    EXPECT_LE(err.max, 1e-4 * std::max(size, 1.0)) << err.Summary();
    ++files;
  }
  EXPECT_EQ(files, 5u);
}

}  // namespace
}  // namespace mocap::formats
