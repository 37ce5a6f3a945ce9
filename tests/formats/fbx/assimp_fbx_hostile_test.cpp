// SPDX-License-Identifier: MIT
// Hostile sizes written as .fbx and read back by Assimp's importer: a 10,000-joint skeleton, a
// 100,000-frame clip and a 1M-vertex skinned mesh (written to /tmp; each takes seconds). The
// 4 GiB limit of 7400's offsets is checked at the encoder (fbx_encoding_test.cpp): a real file
// that large is not written here.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "fbx_assimp_util.h"
#include "test_data.h"
#include "mocap/formats/fbx.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "test_math.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Writes with WriteFbx; the size and time are printed for the report.
void Write(const fs::path& path, const Skeleton& skeleton, const Clip& clip, std::span<const skin::SkinnedMesh> meshes,
           const char* what) {
  const auto start = std::chrono::steady_clock::now();
  const Diagnostics d = formats::WriteFbx(path.string(), skeleton, std::span<const Clip>(&clip, 1), meshes, {});
  ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
  std::printf("[fbx-hostile] %s: wrote %.1f MB in %.2f s\n", what, static_cast<double>(fs::file_size(path)) / 1e6,
              SecondsSince(start));
}

// World positions of `joints` at frame f: Assimp's vs our FK; the largest distance.
double WorstJoint(const AssimpFbxScene& file, const Skeleton& s, const Clip& clip, int64_t f,
                  const std::vector<int32_t>& joints) {
  const auto world = file.World(static_cast<double>(f) * clip.frame_time_s);
  const std::vector<Mat4> ours = AnimatedModelTransforms(s, clip, f, f + 1);
  double worst = 0;
  for (int32_t j : joints) {
    const aiNode* node = file.Node(s.names[static_cast<size_t>(j)]);
    if (!node) {
      ADD_FAILURE() << "no node " << s.names[static_cast<size_t>(j)];
      return INFINITY;
    }
    worst = std::max(
        worst, (world.at(node).topRightCorner<3, 1>() - ours[static_cast<size_t>(j)].topRightCorner<3, 1>()).norm());
  }
  return worst;
}

// 100 chains of 100 joints below one root, two frames.
TEST(AssimpFbxHostile, TenThousandJointSkeleton) {
  Skeleton s;
  s.coords.meters_per_unit = 0.01;
  s.AddJoint("root", -1, Transform{});
  for (int chain = 0; chain < 100; ++chain) {
    int32_t parent = 0;
    for (int k = 0; k < 100; ++k) {
      const Quat r(Eigen::AngleAxisd(0.01 * (k % 7), Vec3(0, 0, 1)));
      parent = s.AddJoint("c" + std::to_string(chain) + "_" + std::to_string(k), parent,
                          Transform{Vec3(0.1 * chain, 1.0, 0), r, Vec3::Ones()});
    }
  }
  ASSERT_EQ(s.joint_count(), 10001);
  Clip clip = Clip::AtRest(s, 2, 1.0 / 30);
  for (int32_t j = 1; j < s.joint_count(); ++j) {
    clip.rotations[clip.index(1, j)] = Quat(Eigen::AngleAxisd(0.02, Vec3(1, 0, 0))) * clip.rotations[clip.index(1, j)];
  }
  const TempDirGuard dir("fbx_hostile_joints");
  Write(dir.path / "joints.fbx", s, clip, {}, "10,001 joints x 2 frames");
  const auto start = std::chrono::steady_clock::now();
  const AssimpFbxScene file(dir.path / "joints.fbx");
  ASSERT_TRUE(file.scene()) << file.error();
  std::printf("[fbx-hostile] Assimp read it in %.2f s\n", SecondsSince(start));
  EXPECT_GE(file.node_count(), 10001u);
  std::vector<int32_t> sample;
  for (int32_t j = 0; j < s.joint_count(); j += 97) sample.push_back(j);
  sample.push_back(s.joint_count() - 1);  // the end of the last chain, 100 levels deep
  const double extent = MotionExtent(s, clip).diagonal;
  for (int64_t f : {0, 1}) EXPECT_LE(WorstJoint(file, s, clip, f, sample), 1e-4 * extent) << "frame " << f;
}

// Three joints, 100,000 frames at 120 fps (833 s).
TEST(AssimpFbxHostile, HundredThousandFrameClip) {
  Skeleton s;
  s.coords.meters_per_unit = 0.01;
  s.AddJoint("hips", -1, Transform{Vec3(0, 90, 0), QuatIdentity(), Vec3::Ones()});
  s.AddJoint("knee", 0, Transform{Vec3(0, -45, 0), QuatIdentity(), Vec3::Ones()});
  s.AddJoint("foot", 1, Transform{Vec3(0, -45, 0), QuatIdentity(), Vec3::Ones()});
  constexpr int64_t kFrames = 100000;
  Clip clip = Clip::AtRest(s, kFrames, 1.0 / 120);
  clip.rate = FrameRate::Rational(120, 1);
  clip.translation_animated[0] = 1;
  for (int64_t f = 0; f < kFrames; ++f) {
    const double t = static_cast<double>(f) / 120;
    clip.translation_key(f, 0) = Vec3(100 * std::sin(0.01 * t), 90, 0.5 * t);
    for (int32_t j = 0; j < 3; ++j) {
      clip.rotations[clip.index(f, j)] =
          Quat(Eigen::AngleAxisd(std::sin(t + j) * 1.5, Vec3(1, 0.2 * j, 0.1).normalized()));
    }
  }
  const TempDirGuard dir("fbx_hostile_frames");
  Write(dir.path / "frames.fbx", s, clip, {}, "3 joints x 100,000 frames");
  const auto start = std::chrono::steady_clock::now();
  const AssimpFbxScene file(dir.path / "frames.fbx");
  ASSERT_TRUE(file.scene()) << file.error();
  std::printf("[fbx-hostile] Assimp read it in %.2f s\n", SecondsSince(start));
  const aiNodeAnim* knee = file.Channel("knee");
  ASSERT_TRUE(knee);
  EXPECT_EQ(knee->mNumRotationKeys, static_cast<unsigned>(kFrames));
  const double extent = MotionExtent(s, clip).diagonal;
  for (int64_t f : {int64_t{0}, int64_t{1}, int64_t{54321}, kFrames - 1}) {
    EXPECT_LE(WorstJoint(file, s, clip, f, {0, 1, 2}), 1e-4 * extent) << "frame " << f;
  }
}

// 1,000,002 vertices in 333,334 separate triangles, each vertex weighted between two joints.
TEST(AssimpFbxHostile, MillionVertexSkinnedMesh) {
  Skeleton s;
  s.coords.meters_per_unit = 0.01;
  s.AddJoint("base", -1, Transform{});
  s.AddJoint("tip", 0, Transform{Vec3(0, 50, 0), QuatIdentity(), Vec3::Ones()});
  Clip clip = Clip::AtRest(s, 2, 1.0 / 30);
  clip.rotations[clip.index(1, 1)] = Quat(Eigen::AngleAxisd(0.8, Vec3(0, 0, 1)));
  constexpr uint32_t kVertices = 1000002;
  skin::SkinnedMesh sm;
  sm.mesh.name = "strip";
  std::vector<std::vector<std::pair<uint16_t, float>>> lists(kVertices);
  for (uint32_t v = 0; v < kVertices; ++v) {
    const float y = 100.0f * static_cast<float>(v) / kVertices;
    sm.mesh.positions.insert(sm.mesh.positions.end(), {static_cast<float>(v % 3), y, static_cast<float>(v % 5)});
    sm.mesh.triangles.push_back(v);
    const float w = y / 100.0f;
    lists[v] = {{uint16_t{1}, w}, {uint16_t{0}, 1.0f - w}};
  }
  sm.binding.joints = {0, 1};
  sm.binding.influences = skin::InfluencesFromLists(lists);
  const std::vector<Mat4> rest = RestModelTransforms(s);
  for (const Mat4& m : rest) sm.binding.inverse_bind.push_back(m.inverse());
  const TempDirGuard dir("fbx_hostile_mesh");
  Write(dir.path / "mesh.fbx", s, clip, std::span<const skin::SkinnedMesh>(&sm, 1), "1,000,002-vertex skinned mesh");
  const auto start = std::chrono::steady_clock::now();
  const AssimpFbxScene file(dir.path / "mesh.fbx");
  ASSERT_TRUE(file.scene()) << file.error();
  std::printf("[fbx-hostile] Assimp read it in %.2f s\n", SecondsSince(start));
  ASSERT_EQ(file.scene()->mNumMeshes, 1u);
  const aiMesh& mesh = *file.scene()->mMeshes[0];
  ASSERT_EQ(mesh.mNumVertices, kVertices);  // one per triangle corner, in the triangles' order
  ASSERT_EQ(mesh.mNumBones, 2u);
  // Assimp's skinning inputs at frame 1: sum over bones of weight x world(bone node) x offset.
  std::vector<Vec3> skinned(kVertices, Vec3::Zero());
  const auto world = file.World(clip.frame_time_s);
  for (unsigned b = 0; b < mesh.mNumBones; ++b) {
    const aiBone& bone = *mesh.mBones[b];
    const Mat4 m = world.at(file.Node(bone.mName.C_Str())) * FromAi(bone.mOffsetMatrix);
    for (unsigned i = 0; i < bone.mNumWeights; ++i) {
      const aiVector3D& p = mesh.mVertices[bone.mWeights[i].mVertexId];
      skinned[bone.mWeights[i].mVertexId] +=
          bone.mWeights[i].mWeight * (m * Vec3(p.x, p.y, p.z).homogeneous()).head<3>();
    }
  }
  const std::vector<Mat4> posed = AnimatedModelTransforms(s, clip, 1, 2);
  double worst = 0;
  for (uint32_t v = 0; v < kVertices; v += 1) {
    const Vec3 p(sm.mesh.positions[v * 3], sm.mesh.positions[v * 3 + 1], sm.mesh.positions[v * 3 + 2]);
    Vec3 ours = Vec3::Zero();
    for (const auto& [joint, w] : lists[v])
      ours += w * (posed[joint] * sm.binding.inverse_bind[joint] * p.homogeneous()).head<3>();
    worst = std::max(worst, (ours - skinned[v]).norm());
  }
  std::printf("[fbx-hostile] skinned by Assimp's bones vs our LBS: max %.3g units (mesh 100 units tall)\n", worst);
  EXPECT_LE(worst, 1e-4 * 100);
}

}  // namespace
}  // namespace mocap::test
