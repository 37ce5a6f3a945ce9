// SPDX-License-Identifier: MIT
// glTF writer: every file written here passes the Khronos glTF-Validator with 0 errors and 0
// warnings, and reads back to the same FK (BVH -> glTF, glTF -> glTF, glTF -> BVH).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <fstream>
#include <initializer_list>
#include <map>
#include <nlohmann/json.hpp>

#include "mocap/base/sha256.h"
#include "mocap/formats/gltf.h"
#include "mocap/formats/motion_io.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "test_data.h"
#include "test_math.h"

namespace mocap::formats {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Cross-format FK agreement (robustness.md G4): float32 storage in glTF limits it.
constexpr double kCrossFormatRel = 1e-5;

// Runs the Khronos validator on `path`; returns its report.
json Validate(const fs::path& path) {
  const std::string command = "node '" + std::string(MOCAP_SOURCE_DIR) + "/scripts/gltf_validate.mjs' '" +
                              path.string() + "' 2>&1";
  std::string out;
  const int status = test::RunCommand(command, &out);
  EXPECT_EQ(status, 0) << out;
  const json report = json::parse(out, nullptr, false);
  EXPECT_FALSE(report.is_discarded()) << out;
  return report;
}

void ExpectValidatorClean(const fs::path& path) {
  const json report = Validate(path);
  if (report.is_discarded()) return;
  EXPECT_EQ(report["numErrors"], 0) << path << "\n" << report["messages"].dump(1);
  EXPECT_EQ(report["numWarnings"], 0) << path << "\n" << report["messages"].dump(1);
}

ParseResult<GltfAsset> ReadBack(const fs::path& path) { return ReadGltfFile(path.string(), GltfReadOptions{}); }

// Calls check(name, dir) for each of `names` (paths below shared/data), under its trace, with
// one fresh temporary folder `dir`; stops at the first fatal failure (as an ASSERT in a loop of
// the test would), else expects every file checked and removes the folder.
template <class Check>
void ForEachSharedFile(const std::string& temp_name, std::initializer_list<const char*> names, Check check) {
  const fs::path dir = test::TempDir(temp_name);
  size_t files = 0;
  for (const char* name : names) {
    SCOPED_TRACE(name);
    check(name, dir);
    if (::testing::Test::HasFatalFailure()) return;
    ++files;
  }
  EXPECT_EQ(files, names.size());
  fs::remove_all(dir);
}

// A small skinned rig: 3 joints, 2 clips, a mesh with up to 6 influences and a morph target.
struct Rig {
  Skeleton skeleton;
  std::vector<Clip> clips;
  std::vector<skin::SkinnedMesh> meshes;
};

Rig MakeRig() {
  Rig rig;
  Transform t;
  rig.skeleton.AddJoint("hips", -1, t);
  t.translation = Vec3(0, 0.5, 0);
  t.rotation = Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ()));
  rig.skeleton.AddJoint("spine", 0, t);
  t.translation = Vec3(0.2, 0.4, 0);
  t.rotation = QuatIdentity();
  t.scale = Vec3(1, 2, 1);
  rig.skeleton.AddJoint("head", 1, t);
  rig.skeleton.end_sites.push_back({2, Vec3(0, 0.3, 0), ""});
  for (int c = 0; c < 2; ++c) {
    Clip clip = Clip::AtRest(rig.skeleton, 20, 1.0 / 24);
    clip.name = c == 0 ? "wave" : "nod";
    clip.translation_animated[0] = 1;
    clip.scales.assign(clip.rotations.size(), Vec3::Ones());
    for (int64_t f = 0; f < clip.frame_count; ++f) {
      clip.translation_key(f, 0) = Vec3(0.01 * f, 1.0, 0);
      // Rotations flip sign every frame: the writer must keep one hemisphere.
      const Quat q = Quat(Eigen::AngleAxisd(0.2 * f * (c + 1), Vec3(0.3, 1, 0.1).normalized()));
      clip.rotations[clip.index(f, 1)] = (f % 2) ? Quat(-q.coeffs()) : q;
      for (int32_t j = 0; j < 3; ++j) clip.scales[clip.index(f, j)] = rig.skeleton.rest_local[static_cast<size_t>(j)].scale;
      if (c == 1) clip.scales[clip.index(f, 2)] = Vec3(1, 2 + 0.05 * f, 1);
    }
    rig.clips.push_back(std::move(clip));
  }
  skin::SkinnedMesh sm;
  sm.mesh.name = "body";
  const int vertices = 6;
  for (int v = 0; v < vertices; ++v) {
    sm.mesh.positions.insert(sm.mesh.positions.end(), {0.1f * v, 0.2f * v, 0.05f});
    sm.mesh.normals.insert(sm.mesh.normals.end(), {0.0f, 0.0f, 1.0f});
  }
  sm.mesh.triangles = {0, 1, 2, 3, 4, 5};
  sm.mesh.morph_position_deltas.push_back(std::vector<float>(vertices * 3, 0.01f));
  sm.mesh.morph_default_weights = {0.5f};
  sm.binding.joints = {0, 1, 2};
  auto& inf = sm.binding.influences;
  inf.offsets = {0};
  for (int v = 0; v < vertices; ++v) {
    const int count = v == 5 ? 6 : 1 + v % 3;  // vertex 5: six influences over 3 joints (repeats)
    for (int k = 0; k < count; ++k) {
      inf.joints.push_back(static_cast<uint16_t>(k % 3));
      inf.weights.push_back(0.1f + 0.3f * static_cast<float>(k));
    }
    inf.offsets.push_back(static_cast<uint32_t>(inf.joints.size()));
  }
  rig.meshes.push_back(std::move(sm));
  return rig;
}

TEST(GltfWriter, RigIsValidatorCleanAsGlbAndGltf) {
  const Rig rig = MakeRig();
  const fs::path dir = test::TempDir("gltf_writer_rig");
  for (bool binary : {true, false}) {
    SCOPED_TRACE(binary ? "glb" : "gltf");
    GltfWriteOptions options;
    options.binary = binary;
    options.options_text = "test";
    const fs::path path = dir / (binary ? "rig.glb" : "rig.gltf");
    const Diagnostics d = WriteGltf(path.string(), rig.skeleton, rig.clips, rig.meshes, options);
    ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
    if (!binary) {
      EXPECT_TRUE(fs::exists(dir / "rig.bin"));
    }
    ExpectValidatorClean(path);
    auto back = ReadBack(path);
    ASSERT_TRUE(back.ok()) << back.diagnostics.FormatAll();
    const GltfAsset& a = *back.value;
    ASSERT_EQ(a.animations.size(), 2u);
    EXPECT_EQ(a.animations[0].name, "wave");
    for (const auto& anim : a.animations) {
      for (const auto& track : anim.tracks) {
        EXPECT_EQ(track.times.front(), 0.0);
        for (size_t k = 1; k < track.times.size(); ++k) EXPECT_GT(track.times[k], track.times[k - 1]);
        if (track.path == GltfPath::kRotation) {
          for (size_t k = 1; k < track.times.size(); ++k) {
            double dot = 0;
            for (int c = 0; c < 4; ++c) dot += track.values[(k - 1) * 4 + c] * track.values[k * 4 + c];
            EXPECT_GE(dot, 0) << "hemisphere at key " << k;
          }
        }
        // Scale only where it is not 1 / differs from rest; translation only where animated.
        if (track.path == GltfPath::kScale) {
          EXPECT_EQ(track.node, 2);
        }
        if (track.path == GltfPath::kTranslation) {
          EXPECT_EQ(track.node, 0);
        }
      }
    }
    // Canonical round trip: joints, end sites, every frame.
    GltfCanonicalOptions co;
    co.sample_rate = FrameRate::Rational(24, 1);
    auto canonical = ToCanonical(a, co);
    ASSERT_TRUE(canonical.ok()) << canonical.diagnostics.FormatAll();
    const GltfCanonical& m = *canonical.value;
    // Every node is a joint: the rig's joints, then the skinned-mesh node (a root).
    ASSERT_EQ(m.skeleton.joint_count(), rig.skeleton.joint_count() + 1);
    for (int32_t j = 0; j < rig.skeleton.joint_count(); ++j) {
      EXPECT_EQ(m.skeleton.names[static_cast<size_t>(j)], rig.skeleton.names[static_cast<size_t>(j)]);
      EXPECT_EQ(m.skeleton.parents[static_cast<size_t>(j)], rig.skeleton.parents[static_cast<size_t>(j)]);
    }
    EXPECT_EQ(m.skeleton.names.back(), "body");
    ASSERT_EQ(m.skeleton.end_sites.size(), 1u);
    ASSERT_EQ(m.clips.size(), 2u);
    for (size_t c = 0; c < 2; ++c) {
      ASSERT_EQ(m.clips[c].frame_count, rig.clips[c].frame_count);
      const Extent extent = MotionExtent(rig.skeleton, rig.clips[c]);
      for (int64_t f = 0; f < rig.clips[c].frame_count; ++f) {
        std::vector<Vec3> ja, sa, jb, sb;
        FramePositions(rig.skeleton, rig.clips[c], f, ja, sa);
        FramePositions(m.skeleton, m.clips[c], f, jb, sb);
        for (size_t j = 0; j < ja.size(); ++j) EXPECT_LE((ja[j] - jb[j]).norm(), kCrossFormatRel * extent.diagonal);
        EXPECT_LE((sa[0] - sb[0]).norm(), kCrossFormatRel * extent.diagonal);
      }
    }
    // Skin: 6 influences -> JOINTS_0/1, weights renormalized in float32, IBM = inverse rest.
    ASSERT_EQ(m.skinned.size(), 1u);
    EXPECT_EQ(a.primitives[0].influence_sets, 2);
    const auto& binding = m.skinned[0].skinned.binding;
    for (size_t v = 0; v + 1 < binding.influences.offsets.size(); ++v) {
      float sum = 0;
      for (uint32_t i = binding.influences.offsets[v]; i < binding.influences.offsets[v + 1]; ++i) sum += binding.influences.weights[i];
      EXPECT_NEAR(sum, 1.0f, 2e-7f);
    }
    const auto rest = RestModelTransforms(m.skeleton);
    for (size_t j = 0; j < binding.joints.size(); ++j) {
      EXPECT_LE((binding.inverse_bind[j] * rest[static_cast<size_t>(binding.joints[j])] - Mat4::Identity()).norm(), 1e-5);
    }
    EXPECT_EQ(m.skinned[0].skinned.mesh.morph_position_deltas.size(), 1u);
  }
  fs::remove_all(dir);
}

TEST(GltfWriter, StepInterpolationOnRequest) {
  const Rig rig = MakeRig();
  Diagnostics d;
  GltfWriteOptions options;
  options.step = true;
  const std::string glb = WriteGlbBytes(rig.skeleton, rig.clips, {}, options, d);
  ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
  auto r = ParseGltf(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(glb.data()), glb.size()), "m.glb", {}, {});
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  for (const auto& track : r.value->animations[0].tracks) EXPECT_EQ(track.interpolation, GltfInterpolation::kStep);
}

// Vertices of more than four influences are written as two JOINTS/WEIGHTS sets, renormalized
// across both (in float32, summing to 1), each weight in proportion to its source.
TEST(GltfWriter, EightInfluenceSetsAreNormalizedAcrossBothSets) {
  Skeleton skeleton;
  Transform up;
  up.translation = Vec3(0, 0.3, 0);
  for (int32_t j = 0; j < 7; ++j) skeleton.AddJoint("j" + std::to_string(j), j - 1, j == 0 ? Transform{} : up);
  const Clip clip = Clip::AtRest(skeleton, 2, 1.0 / 30);
  skin::SkinnedMesh sm;
  sm.mesh.name = "body";
  const int vertices = 6;
  for (int v = 0; v < vertices; ++v) sm.mesh.positions.insert(sm.mesh.positions.end(), {0.1f * v, 0.2f * v, 0.05f});
  sm.mesh.triangles = {0, 1, 2, 3, 4, 5};
  sm.binding.joints = {0, 1, 2, 3, 4, 5, 6};
  auto& inf = sm.binding.influences;
  inf.offsets = {0};
  for (int v = 0; v < vertices; ++v) {
    const int count = 3 + v;  // 3 to 8 distinct joints
    for (int k = 0; k < count; ++k) {
      inf.joints.push_back(static_cast<uint16_t>((k + v) % 7));
      inf.weights.push_back(0.05f + 0.13f * static_cast<float>(k));  // sums other than 1
    }
    inf.offsets.push_back(static_cast<uint32_t>(inf.joints.size()));
  }
  Diagnostics d;
  const std::string glb = WriteGlbBytes(skeleton, std::span<const Clip>(&clip, 1), std::span<const skin::SkinnedMesh>(&sm, 1), GltfWriteOptions{}, d);
  ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
  auto r = ParseGltf(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(glb.data()), glb.size()), "m.glb", {}, {});
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  ASSERT_EQ(r.value->primitives.size(), 1u);
  const GltfPrimitive& p = r.value->primitives[0];
  EXPECT_EQ(p.influence_sets, 2);
  const auto& in = sm.binding.influences;
  const auto& out = p.influences;
  ASSERT_EQ(out.vertex_count(), in.vertex_count());
  for (size_t v = 0; v < in.vertex_count(); ++v) {
    SCOPED_TRACE(v);
    // Per skin joint (a joint listed twice counts once, with both weights).
    std::map<uint16_t, double> source, written;
    double source_sum = 0, sum = 0;
    for (uint32_t i = in.offsets[v]; i < in.offsets[v + 1]; ++i) {
      source[in.joints[i]] += in.weights[i];
      source_sum += in.weights[i];
    }
    for (uint32_t i = out.offsets[v]; i < out.offsets[v + 1]; ++i) {
      written[out.joints[i]] += out.weights[i];
      sum += out.weights[i];
    }
    ASSERT_EQ(written.size(), source.size());
    for (const auto& [joint, w] : source) EXPECT_NEAR(written[joint], w / source_sum, 1e-6) << "joint " << joint;
    EXPECT_NEAR(sum, 1.0, 2e-7);
  }
}

// Animation tracks are computed as the buffer is written, a window at a time: a clip longer than
// a window (200 000 frames, windows of 49 152 rotations or 65 536 translations) reads back as
// each frame's float32 value, the rotations in one hemisphere across the window seams.
TEST(GltfWriter, LongTracksAreWrittenWholeAcrossWindows) {
  Skeleton skeleton;
  Transform up;
  up.translation = Vec3(0, 1, 0);
  skeleton.AddJoint("root", -1, Transform{});
  skeleton.AddJoint("arm", 0, up);
  const int64_t frames = 200000;
  Clip clip = Clip::AtRest(skeleton, frames, 1.0 / 1000);
  clip.translation_animated[0] = 1;
  for (int64_t f = 0; f < frames; ++f) {
    clip.translation_key(f, 0) = Vec3(1e-4 * static_cast<double>(f), std::sin(1e-3 * f), -0.5);
    const Quat q(Eigen::AngleAxisd(2e-4 * static_cast<double>(f), Vec3(0.3, 1, 0.1).normalized()));
    clip.rotations[clip.index(f, 1)] = (f % 3 == 1) ? Quat(-q.coeffs()) : q;  // flipped now and then
    clip.rotations[clip.index(f, 0)] = Quat(Eigen::AngleAxisd(0.5, Vec3::UnitY()));
  }
  Diagnostics d;
  const std::string glb = WriteGlbBytes(skeleton, std::span<const Clip>(&clip, 1), {}, GltfWriteOptions{}, d);
  ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
  auto r = ParseGltf(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(glb.data()), glb.size()), "m.glb", {}, {});
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  ASSERT_EQ(r.value->animations.size(), 1u);
  int checked = 0;
  for (const GltfTrack& track : r.value->animations[0].tracks) {
    ASSERT_EQ(track.values.size(), static_cast<size_t>(frames) * static_cast<size_t>(track.components));
    if (track.path == GltfPath::kTranslation) {
      ASSERT_EQ(track.node, 0);
      for (int64_t f = 0; f < frames; ++f) {
        const Vec3& t = clip.translation(f, 0);
        for (int k = 0; k < 3; ++k) ASSERT_EQ(track.values[static_cast<size_t>(f * 3 + k)], static_cast<double>(static_cast<float>(t[k]))) << f;
      }
      ++checked;
    } else if (track.path == GltfPath::kRotation && track.node == 1) {
      for (int64_t f = 0; f < frames; ++f) {
        // The source's frames are continuous apart from the flips: undone, each is the unflipped one.
        const Quat q(Eigen::AngleAxisd(2e-4 * static_cast<double>(f), Vec3(0.3, 1, 0.1).normalized()));
        for (int k = 0; k < 4; ++k) {
          ASSERT_EQ(track.values[static_cast<size_t>(f * 4 + k)], static_cast<double>(static_cast<float>(q.coeffs()[k]))) << f;
        }
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 2);
}

// A skeleton of two trees gets a skin per tree (a skin's joints must have a common root), which
// the reader (which checks that) and the validator accept; --no-skin (skeleton_skin = false)
// writes none.
TEST(GltfWriter, ASkinPerRootTree) {
  Skeleton skeleton;
  Transform up;
  up.translation = Vec3(0, 1, 0);
  skeleton.AddJoint("a", -1, Transform{});
  skeleton.AddJoint("b", -1, up);
  skeleton.AddJoint("a1", 0, up);
  skeleton.AddJoint("b1", 1, up);
  skeleton.AddJoint("a2", 2, up);
  const Clip clip = Clip::AtRest(skeleton, 2, 1.0 / 30);
  for (bool with_skin : {true, false}) {
    Diagnostics d;
    GltfWriteOptions options;
    options.skeleton_skin = with_skin;
    const std::string glb = WriteGlbBytes(skeleton, std::span<const Clip>(&clip, 1), {}, options, d);
    ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
    auto r = ParseGltf(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(glb.data()), glb.size()), "m.glb", {}, {});
    ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
    if (!with_skin) {
      EXPECT_TRUE(r.value->skins.empty());
      continue;
    }
    ASSERT_EQ(r.value->skins.size(), 2u);
    EXPECT_EQ(r.value->skins[0].joints, (std::vector<int32_t>{0, 2, 4}));
    EXPECT_EQ(r.value->skins[1].joints, (std::vector<int32_t>{1, 3}));
    const fs::path dir = test::TempDir("gltf_writer_two_trees");
    std::ofstream(dir / "two.glb", std::ios::binary) << glb;
    ExpectValidatorClean(dir / "two.glb");
    fs::remove_all(dir);
  }
}

TEST(GltfWriter, RefusesTimesThatCollapseInFloat32) {
  Skeleton skeleton;
  skeleton.AddJoint("root", -1, Transform{});
  // 1e-46 s is below the smallest float32: every key time would round to 0.
  const Clip clip = Clip::AtRest(skeleton, 3, 1e-46);
  const fs::path dir = test::TempDir("gltf_writer_times");
  const Diagnostics d = WriteGltf((dir / "x.glb").string(), skeleton, std::span<const Clip>(&clip, 1), {}, GltfWriteOptions{});
  EXPECT_TRUE(d.HasErrors());
  EXPECT_FALSE(fs::exists(dir / "x.glb"));
  fs::remove_all(dir);
}

// BVH -> glTF: FK of every node of the written file at every key time equals BVH FK.
TEST(GltfWriter, BvhToGltfKeepsFkForEverySharedBvh) {
  MOCAP_REQUIRE_SHARED();
  const fs::path dir = test::TempDir("gltf_writer_bvh");
  size_t files = 0;
  for (const auto& path : test::FilesWithExtension(test::SharedData() / "bvh", ".bvh")) {
    SCOPED_TRACE(path.string());
    auto loaded = LoadMotion(path.string(), LoadOptions{});
    if (!loaded.ok()) {
      ADD_FAILURE() << "BVH reader: " << loaded.diagnostics.FormatAll();
      continue;
    }
    const Motion& motion = loaded.value->motion;
    const fs::path out = dir / (path.stem().string() + ".glb");
    const Diagnostics d = SaveMotion(out.string(), motion, SaveOptions{});
    ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
    if (files < 4) ExpectValidatorClean(out);
    auto back = ReadBack(out);
    ASSERT_TRUE(back.ok()) << back.diagnostics.FormatAll();
    const GltfAsset& a = *back.value;
    ASSERT_EQ(a.animations.size(), 1u);
    // Key times as written (float32): sample exactly there.
    std::vector<double> times;
    for (int64_t f = 0; f < motion.clip.frame_count; ++f) times.push_back(static_cast<float>(f * motion.clip.frame_time_s));
    const auto world = SampleNodeWorld(a, 0, times);
    const size_t n = a.nodes.size();
    ASSERT_EQ(n, static_cast<size_t>(motion.skeleton.joint_count()) + motion.skeleton.end_sites.size());
    const Extent extent = MotionExtent(motion.skeleton, motion.clip);
    test::ErrorStats err;
    std::vector<Vec3> joints, sites;
    for (int64_t f = 0; f < motion.clip.frame_count; ++f) {
      FramePositions(motion.skeleton, motion.clip, f, joints, sites);
      for (size_t j = 0; j < joints.size(); ++j) {
        err.Add((world[static_cast<size_t>(f) * n + j].topRightCorner<3, 1>() - joints[j]).norm() / extent.diagonal);
      }
      for (size_t e = 0; e < sites.size(); ++e) {
        err.Add((world[static_cast<size_t>(f) * n + joints.size() + e].topRightCorner<3, 1>() - sites[e]).norm() / extent.diagonal);
      }
    }
    EXPECT_LE(err.max, kCrossFormatRel) << err.Summary();
    // And the canonical reading restores the skeleton (names, parents, end sites).
    LoadOptions lo;
    lo.sample_rate = motion.clip.rate;
    auto reread = LoadMotion(out.string(), lo);
    ASSERT_TRUE(reread.ok()) << reread.diagnostics.FormatAll();
    EXPECT_EQ(reread.value->motion.skeleton.names, motion.skeleton.names);
    EXPECT_EQ(reread.value->motion.skeleton.parents, motion.skeleton.parents);
    EXPECT_EQ(reread.value->motion.skeleton.end_sites.size(), motion.skeleton.end_sites.size());
    EXPECT_EQ(reread.value->motion.clip.frame_count, motion.clip.frame_count);
    ++files;
  }
  EXPECT_GE(files, 10u);
  fs::remove_all(dir);
}

// glTF -> glTF with skins: the rewritten samples skin to the same positions.
TEST(GltfWriter, SharedSkinnedSamplesRoundTripThroughWriter) {
  MOCAP_REQUIRE_SHARED();
  const auto check = [](const char* name, const fs::path& dir) {
    auto src = ReadGltfFile((test::SharedData() / name).string(), GltfReadOptions{});
    ASSERT_TRUE(src.ok()) << src.diagnostics.FormatAll();
    GltfCanonicalOptions co;
    co.sample_rate = FrameRate::Rational(30, 1);
    auto canonical = ToCanonical(*src.value, co);
    ASSERT_TRUE(canonical.ok()) << canonical.diagnostics.FormatAll();
    const GltfCanonical& m = *canonical.value;
    std::vector<skin::SkinnedMesh> meshes;
    for (const auto& sp : m.skinned) meshes.push_back(sp.skinned);
    const fs::path out = dir / (fs::path(name).stem().string() + ".glb");
    GltfWriteOptions options;
    options.source_file = (test::SharedData() / name).string();
    const Diagnostics d = WriteGltf(out.string(), m.skeleton, m.clips, meshes, options);
    ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
    ExpectValidatorClean(out);
    auto back = ReadBack(out);
    ASSERT_TRUE(back.ok()) << back.diagnostics.FormatAll();
    const GltfAsset& b = *back.value;
    ASSERT_EQ(b.animations.size(), m.clips.size());
    // Skinned positions at grid times: original (continuous) vs rewritten (sampled at 30 fps).
    test::ErrorStats err;
    double size = 0;
    for (size_t k = 0; k < m.skinned.size(); ++k) {
      const auto& sp = m.skinned[k];
      const int32_t written_node = static_cast<int32_t>(m.skeleton.joint_count() + m.skeleton.end_sites.size() + k);
      std::vector<int32_t> vertices;
      for (size_t v = 0; v < sp.skinned.mesh.vertex_count(); v += 7) vertices.push_back(static_cast<int32_t>(v));
      const int32_t anim = m.clips.empty() ? -1 : 0;
      const int64_t frames = m.clips.empty() ? 1 : m.clips[0].frame_count;
      for (int64_t f = 0; f < frames; f += 3) {
        const double t = static_cast<float>(f / 30.0);
        std::vector<Vec3> pa, pb;
        ASSERT_TRUE(SkinPrimitiveVertices(*src.value, anim, std::min(t, src.value->animations.empty() ? 0.0 : src.value->animations[0].duration_s),
                                          sp.node_index, sp.primitive_index, vertices, pa));
        ASSERT_TRUE(SkinPrimitiveVertices(b, anim, t, written_node, 0, vertices, pb));
        for (size_t v = 0; v < pa.size(); ++v) {
          err.Add((pa[v] - pb[v]).norm());
          size = std::max(size, pa[v].norm());
        }
      }
    }
    EXPECT_LE(err.max, 1e-5 * std::max(size, 1.0)) << err.Summary();
  };
  ASSERT_NO_FATAL_FAILURE(ForEachSharedFile("gltf_writer_skinned",
                                            {"gltf/CesiumMan/CesiumMan.glb", "gltf/Fox/glTF-Binary/Fox.glb",
                                             "gltf/RiggedFigure/RiggedFigure.glb",
                                             "gltf/asset_generator/Animation_Skin/Animation_Skin_06.gltf"},
                                            check));
}

// glTF -> BVH: FK of the BVH equals the canonical glTF motion (skeletons without scale).
TEST(GltfWriter, GltfToBvhKeepsFk) {
  MOCAP_REQUIRE_SHARED();
  const auto check = [](const char* name, const fs::path& dir) {
    auto loaded = LoadMotion((test::SharedData() / name).string(), LoadOptions{});
    ASSERT_TRUE(loaded.ok()) << loaded.diagnostics.FormatAll();
    const Motion& motion = loaded.value->motion;
    const fs::path out = dir / (fs::path(name).stem().string() + ".bvh");
    const Diagnostics d = SaveMotion(out.string(), motion, SaveOptions{});
    ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
    auto back = LoadMotion(out.string(), LoadOptions{});
    ASSERT_TRUE(back.ok()) << back.diagnostics.FormatAll();
    const Motion& bvh = back.value->motion;
    ASSERT_EQ(bvh.clip.frame_count, motion.clip.frame_count);
    const Extent extent = MotionExtent(motion.skeleton, motion.clip);
    test::ErrorStats err;
    for (int64_t f = 0; f < motion.clip.frame_count; ++f) {
      std::vector<Vec3> ja, sa, jb, sb;
      FramePositions(motion.skeleton, motion.clip, f, ja, sa);
      FramePositions(bvh.skeleton, bvh.clip, f, jb, sb);
      for (int32_t j = 0; j < motion.skeleton.joint_count(); ++j) {
        const auto k = bvh.skeleton.FindJoint(motion.skeleton.names[static_cast<size_t>(j)]);
        ASSERT_TRUE(k.has_value()) << motion.skeleton.names[static_cast<size_t>(j)];
        err.Add((ja[static_cast<size_t>(j)] - jb[static_cast<size_t>(*k)]).norm() / std::max(extent.diagonal, 1e-9));
      }
    }
    EXPECT_LE(err.max, kCrossFormatRel) << err.Summary();
  };
  ASSERT_NO_FATAL_FAILURE(ForEachSharedFile("gltf_to_bvh",
                                            {"gltf/Fox/glTF-Binary/Fox.glb", "gltf/SimpleSkin/SimpleSkin.gltf",
                                             "gltf/AnimatedCube/AnimatedCube.gltf",
                                             "gltf/asset_generator/Animation_Skin/Animation_Skin_01.gltf"},
                                            check));
}

// The source's SHA-256 is taken by the reader from the bytes it read (LoadOptions::hash_source),
// so the file is read once, and the writer records it with the source's name and the options.
TEST(GltfWriter, ProvenanceInAssetExtras) {
  const fs::path dir = test::TempDir("gltf_writer_extras");
  const fs::path source = dir / "source.bvh";
  fs::copy_file(test::OwnData() / "cli" / "two_joints_hand_computed.bvh", source);
  const std::string bytes = test::ReadText(source);
  LoadOptions load;
  EXPECT_TRUE(LoadMotion(source.string(), load).value->source.sha256.empty());  // only when asked
  load.hash_source = true;
  auto loaded = LoadMotion(source.string(), load);
  ASSERT_TRUE(loaded.ok()) << loaded.diagnostics.FormatAll();
  EXPECT_EQ(loaded.value->source.sha256, Sha256Hex(bytes));
  SaveOptions save;
  save.source = &loaded.value->source;
  save.source_path = source.string();
  save.options_text = "--fps 24";
  ASSERT_FALSE(SaveMotion((dir / "p.gltf").string(), loaded.value->motion, save).HasErrors());
  const json doc = json::parse(test::ReadText(dir / "p.gltf"));
  const json& extras = doc["asset"]["extras"]["mocapkit"];
  EXPECT_EQ(extras["source"], "source.bvh");
  EXPECT_EQ(extras["source_sha256"], Sha256Hex(bytes));
  EXPECT_EQ(extras["options"], "--fps 24");
  ExpectValidatorClean(dir / "p.gltf");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mocap::formats

namespace mocap::formats {
namespace {

// Units and axes: a Z-up centimetre motion (and its left-handed mirror) written to glTF is
// metres, +Y up, with every world position mapped exactly; with keep_units_node the values stay
// as they were under a root node that the reader folds back into the skeleton's coordinates.
TEST(GltfWriter, ConvertsUnitsAndAxesOrKeepsThemUnderAUnitsNode) {
  MOCAP_REQUIRE_SHARED();
  auto loaded = LoadMotion((test::SharedData() / "bvh" / "pybvh" / "bvh_test2.bvh").string(), {});
  ASSERT_TRUE(loaded.ok());
  const fs::path dir = test::TempDir("gltf_units");
  for (Handedness hand : {Handedness::kRight, Handedness::kLeft}) {
    SCOPED_TRACE(hand == Handedness::kRight ? "right-handed" : "left-handed");
    Motion source = loaded.value->motion;
    source.skeleton.coords.meters_per_unit = 0.01;
    source.skeleton.coords.unit_origin = Origin::kOption;
    source.skeleton.coords.axes = AxisSystem{Axis::kPosZ, Axis::kNegY, hand};
    source.skeleton.coords.axes_origin = Origin::kOption;
    const CoordinateChange change = ChangeBetween(source.skeleton.coords, CoordinateSystem::Gltf());
    for (bool keep : {false, true}) {
      SCOPED_TRACE(keep ? "units node" : "converted");
      const fs::path path = dir / (keep ? "kept.glb" : "converted.glb");
      SaveOptions save;
      save.keep_units_node = keep;
      ASSERT_FALSE(SaveMotion(path.string(), source, save).HasErrors());
      ExpectValidatorClean(path);
      auto back = LoadMotion(path.string(), {});
      ASSERT_TRUE(back.ok()) << back.diagnostics.FormatAll();
      const Motion& m = back.value->motion;
      ASSERT_EQ(m.skeleton.joint_count(), source.skeleton.joint_count());  // no extra joint either way
      if (keep) {
        EXPECT_EQ(m.skeleton.coords.axes, source.skeleton.coords.axes);
        EXPECT_DOUBLE_EQ(m.skeleton.coords.meters_per_unit, 0.01);
      } else {
        EXPECT_EQ(m.skeleton.coords.axes, kGltfAxes);
        EXPECT_EQ(m.skeleton.coords.meters_per_unit, 1.0);
      }
      // World positions: the source's mapped by the change (converted) or the same (kept).
      double worst = 0;
      std::vector<Vec3> ja, sa, jb, sb;
      for (int64_t f = 0; f < source.clip.frame_count; f += 7) {
        FramePositions(source.skeleton, source.clip, f, ja, sa);
        FramePositions(m.skeleton, m.clip, f, jb, sb);
        for (size_t j = 0; j < ja.size(); ++j) {
          const Vec3 expected = keep ? ja[j] : change.Point(ja[j]);
          worst = std::max(worst, (jb[j] - expected).norm() / (keep ? 1.0 : change.scale));
        }
      }
      EXPECT_LT(worst, 1e-3) << "cm";  // float32 of a 180 cm figure
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mocap::formats
