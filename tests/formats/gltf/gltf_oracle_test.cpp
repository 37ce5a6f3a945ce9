// SPDX-License-Identifier: MIT
// glTF evaluation against the three.js oracles in shared/oracles/gltf: node world transforms at
// every oracle time (between keys included), skinned vertex positions, and the canonical import.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <tuple>
#include <iostream>
#include <nlohmann/json.hpp>

#include "gltf_oracle_util.h"
#include "mocap/formats/gltf.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "test_data.h"
#include "test_math.h"

namespace mocap::formats {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;
using test::ToVec3;

GltfAsset Load(const fs::path& path) {
  auto result = ReadGltfFile(path.string(), GltfReadOptions{});
  EXPECT_TRUE(result.ok()) << result.diagnostics.FormatAll();
  return result.value ? std::move(*result.value) : GltfAsset{};
}

struct OracleCase {
  json oracle;
  GltfAsset asset;
  int32_t animation = -1;
  double tol = test::kOraclePosTol;
  double angle_tol = test::kOracleAngleTolRad;
  std::vector<double> times;
};

OracleCase LoadCase(const fs::path& oracle_path) {
  OracleCase c;
  c.oracle = json::parse(test::ReadText(oracle_path));
  const std::string data = c.oracle["data"].get<std::string>();
  c.asset = Load(test::SharedData() / data);
  c.animation = c.oracle["animation"].is_null() ? -1 : c.oracle["animation_index"].get<int32_t>();
  if (test::IsSimpleSkin(data)) {
    c.tol = test::kSimpleSkinTol;
    c.angle_tol = test::kSimpleSkinAngleTolRad;
  }
  c.times = c.oracle["times"].get<std::vector<double>>();
  return c;
}

// Calls check(path, case) for every oracle, under its trace; stops at the first fatal failure
// (as an ASSERT in a loop of the test would).
template <class Check>
void ForEachOracleCase(Check check) {
  for (const fs::path& path : test::GltfOracleFiles()) {
    SCOPED_TRACE(path.string());
    OracleCase c = LoadCase(path);
    check(path, c);
    if (::testing::Test::HasFatalFailure()) return;
  }
}

TEST(GltfOracle, FindsEverySharedOracle) {
  MOCAP_REQUIRE_SHARED();
  EXPECT_GE(test::GltfOracleFiles().size(), 20u);
}

TEST(GltfOracle, NodeWorldTransformsMatchThreeJs) {
  MOCAP_REQUIRE_SHARED();
  ASSERT_NO_FATAL_FAILURE(ForEachOracleCase([&](const fs::path& path, OracleCase& c) {
    const size_t n = c.asset.nodes.size();
    ASSERT_EQ(n, c.oracle["nodes"].size());
    if (c.animation >= 0) {
      ASSERT_LT(static_cast<size_t>(c.animation), c.asset.animations.size());
      if (c.oracle["animation"].is_string()) {
        EXPECT_EQ(c.asset.animations[c.animation].name, c.oracle["animation"].get<std::string>());
      }
    }
    const std::vector<Mat4> world = SampleNodeWorld(c.asset, c.animation, c.times);
    test::ErrorStats pos, rot;
    for (size_t t = 0; t < c.times.size(); ++t) {
      for (size_t i = 0; i < n; ++i) {
        const Mat4& m = world[t * n + i];
        const std::string where = "t=" + std::to_string(c.times[t]) + " node " + std::to_string(i);
        pos.Add((m.topRightCorner<3, 1>() - ToVec3(c.oracle["world_positions"][t][i])).norm(), where);
        const json& q = c.oracle["world_rotations"][t][i];
        if (q.is_null()) continue;
        const auto ours = WorldRotation(m);
        ASSERT_TRUE(ours.has_value()) << where;
        const Quat theirs = QuatFromXYZW(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
        rot.Add(RotationAngle(*ours, theirs.normalized()), where);
      }
    }
    std::cout << "[oracle] " << path.filename().string() << " positions " << pos.Summary() << " | rotations(rad) "
              << rot.Summary() << "\n";
    EXPECT_LE(pos.max, c.tol) << pos.Summary();
    EXPECT_LE(rot.max, c.angle_tol) << rot.Summary();
  }));
}

TEST(GltfOracle, SkinnedVerticesMatchThreeJs) {
  MOCAP_REQUIRE_SHARED();
  size_t checked = 0;
  ASSERT_NO_FATAL_FAILURE(ForEachOracleCase([&](const fs::path& path, OracleCase& c) {
    for (const json& entry : c.oracle["skinned"]) {
      const auto vertices = entry["vertices"].get<std::vector<int32_t>>();
      test::ErrorStats err;
      for (size_t t = 0; t < c.times.size(); ++t) {
        std::vector<Vec3> ours;
        ASSERT_TRUE(SkinPrimitiveVertices(c.asset, c.animation, c.times[t], entry["node"].get<int32_t>(),
                                          entry["primitive"].get<int32_t>(), vertices, ours));
        ASSERT_EQ(ours.size(), vertices.size());
        for (size_t v = 0; v < vertices.size(); ++v) {
          err.Add((ours[v] - ToVec3(entry["positions"][t][v])).norm(), "t=" + std::to_string(c.times[t]) + " v" + std::to_string(vertices[v]));
        }
      }
      std::cout << "[oracle] " << path.filename().string() << " skinned node " << entry["node"] << " " << err.Summary() << "\n";
      EXPECT_LE(err.max, c.tol) << err.Summary();
      ++checked;
    }
  }));
  EXPECT_GT(checked, 5u);
}

// The canonical import (skeleton + skinned primitives) reproduces the oracle with a reference
// LBS computed here from the imported SkinnedMesh, not through the library's skinning helper.
TEST(GltfOracle, CanonicalSkinnedMeshesReproduceOracleWithReferenceLbs) {
  MOCAP_REQUIRE_SHARED();
  ASSERT_NO_FATAL_FAILURE(ForEachOracleCase([&](const fs::path&, OracleCase& c) {
    if (c.oracle["skinned"].empty()) return;
    auto canonical = ToCanonical(c.asset, GltfCanonicalOptions{});
    ASSERT_TRUE(canonical.ok()) << canonical.diagnostics.FormatAll();
    const GltfCanonical& model = *canonical.value;
    ASSERT_EQ(model.skeleton.Validate(), "");
    const std::vector<Mat4> world = SampleNodeWorld(c.asset, c.animation, c.times);
    const size_t n = c.asset.nodes.size();
    for (const json& entry : c.oracle["skinned"]) {
      const GltfSkinnedPrimitive* sp = nullptr;
      for (const auto& s : model.skinned) {
        if (s.node_index == entry["node"].get<int32_t>() && s.primitive_index == entry["primitive"].get<int32_t>()) sp = &s;
      }
      ASSERT_NE(sp, nullptr);
      const auto& mesh = sp->skinned.mesh;
      const auto& binding = sp->skinned.binding;
      ASSERT_EQ(mesh.vertex_count(), entry["vertex_count"].get<size_t>());
      ASSERT_EQ(binding.influences.vertex_count(), mesh.vertex_count());
      ASSERT_EQ(binding.inverse_bind.size(), binding.joints.size());
      ASSERT_EQ(mesh.Validate(), "");
      for (size_t v = 0; v < mesh.vertex_count(); ++v) {
        double sum = 0;
        for (uint32_t i = binding.influences.offsets[v]; i < binding.influences.offsets[v + 1]; ++i) {
          ASSERT_LT(binding.influences.joints[i], binding.joints.size());
          sum += binding.influences.weights[i];
        }
        EXPECT_NEAR(sum, 1.0, 2e-3) << "vertex " << v;  // as stored: u8/u16/float weights
      }
      const auto vertices = entry["vertices"].get<std::vector<int32_t>>();
      test::ErrorStats err;
      for (size_t t = 0; t < c.times.size(); ++t) {
        for (size_t k = 0; k < vertices.size(); ++k) {
          const size_t v = static_cast<size_t>(vertices[k]);
          Vec3 p(mesh.positions[v * 3], mesh.positions[v * 3 + 1], mesh.positions[v * 3 + 2]);
          double total = 0;
          Vec3 sum = Vec3::Zero();
          for (uint32_t i = binding.influences.offsets[v]; i < binding.influences.offsets[v + 1]; ++i) {
            const int32_t joint = binding.joints[binding.influences.joints[i]];
            const int32_t node = model.node_of_joint[static_cast<size_t>(joint)];
            const Mat4 skinning = world[t * n + static_cast<size_t>(node)] * binding.inverse_bind[binding.influences.joints[i]];
            sum += binding.influences.weights[i] * (skinning * p.homogeneous()).head<3>();
            total += binding.influences.weights[i];
          }
          err.Add((sum / total - ToVec3(entry["positions"][t][k])).norm());
        }
      }
      EXPECT_LE(err.max, c.tol) << err.Summary();
    }
  }));
}

// The uniformly sampled Clip of the canonical model gives the oracle's positions at grid times.
TEST(GltfOracle, CanonicalClipMatchesOracleOnSampleGrid) {
  MOCAP_REQUIRE_SHARED();
  size_t checked = 0;
  ASSERT_NO_FATAL_FAILURE(ForEachOracleCase([&](const fs::path&, OracleCase& c) {
    if (c.animation < 0) return;
    GltfCanonicalOptions options;
    options.animations = {c.animation};
    options.sample_rate = FrameRate::Rational(1000, 1);  // a grid that hits every oracle time in ms
    auto canonical = ToCanonical(c.asset, options);
    ASSERT_TRUE(canonical.ok()) << canonical.diagnostics.FormatAll();
    const GltfCanonical& model = *canonical.value;
    const Clip& clip = model.clips.at(0);
    ASSERT_EQ(clip.Validate(model.skeleton), "");
    test::ErrorStats err;
    for (size_t t = 0; t < c.times.size(); ++t) {
      const double frame = c.times[t] * 1000.0;
      if (std::abs(frame - std::round(frame)) > 1e-6) continue;
      const auto f = static_cast<int64_t>(std::round(frame));
      if (f >= clip.frame_count) continue;
      std::vector<Vec3> joints, sites;
      FramePositions(model.skeleton, clip, f, joints, sites);
      for (size_t j = 0; j < joints.size(); ++j) {
        const size_t node = static_cast<size_t>(model.node_of_joint[j]);
        err.Add((joints[j] - ToVec3(c.oracle["world_positions"][t][node])).norm());
      }
      ++checked;
    }
    EXPECT_LE(err.max, c.tol) << err.Summary();
  }));
  EXPECT_GT(checked, 10u);
}

TEST(GltfOracle, FoxBinaryEqualsFoxText) {
  MOCAP_REQUIRE_SHARED();
  const GltfAsset glb = Load(test::SharedData() / "gltf/Fox/glTF-Binary/Fox.glb");
  const GltfAsset text = Load(test::SharedData() / "gltf/Fox/glTF/Fox.gltf");
  ASSERT_EQ(glb.nodes.size(), text.nodes.size());
  ASSERT_EQ(glb.animations.size(), 3u);
  ASSERT_EQ(text.animations.size(), 3u);
  std::vector<double> times;
  for (int i = 0; i <= 100; ++i) times.push_back(i * 0.0371);
  for (int32_t a = 0; a < 3; ++a) {
    const auto wa = SampleNodeWorld(glb, a, times);
    const auto wb = SampleNodeWorld(text, a, times);
    for (size_t i = 0; i < wa.size(); ++i) ASSERT_EQ(wa[i], wb[i]) << "animation " << a << " item " << i;
  }
  ASSERT_EQ(glb.primitives.size(), text.primitives.size());
  for (size_t p = 0; p < glb.primitives.size(); ++p) {
    EXPECT_EQ(glb.primitives[p].geometry.positions, text.primitives[p].geometry.positions);
    EXPECT_EQ(glb.primitives[p].influences.weights, text.primitives[p].influences.weights);
    EXPECT_EQ(glb.primitives[p].influences.joints, text.primitives[p].influences.joints);
  }
}

TEST(GltfOracle, AnimationSkin00And02And03SkinIdentically) {
  MOCAP_REQUIRE_SHARED();
  const fs::path dir = test::SharedData() / "gltf/asset_generator/Animation_Skin";
  std::vector<std::vector<Vec3>> results;
  for (const char* name : {"Animation_Skin_00.gltf", "Animation_Skin_02.gltf", "Animation_Skin_03.gltf"}) {
    SCOPED_TRACE(name);
    const GltfAsset asset = Load(dir / name);
    int32_t skin_node = -1;
    for (size_t i = 0; i < asset.nodes.size(); ++i) {
      if (asset.nodes[i].skin >= 0) skin_node = static_cast<int32_t>(i);
    }
    ASSERT_GE(skin_node, 0);
    std::vector<int32_t> all(asset.primitives.at(0).geometry.vertex_count());
    for (size_t v = 0; v < all.size(); ++v) all[v] = static_cast<int32_t>(v);
    std::vector<Vec3> out;
    ASSERT_TRUE(SkinPrimitiveVertices(asset, -1, 0.0, skin_node, 0, all, out));
    results.push_back(out);
  }
  for (size_t k = 1; k < results.size(); ++k) {
    ASSERT_EQ(results[k].size(), results[0].size());
    for (size_t v = 0; v < results[0].size(); ++v) EXPECT_LE((results[k][v] - results[0][v]).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace mocap::formats
