// SPDX-License-Identifier: MIT
// Every glTF/GLB output of the CLI (demo, convert, retarget, skin) read by readers other than
// ours: the Khronos glTF-Validator reports no error or warning, and three.js (GLTFLoader + AnimationMixer)
// finds every joint under its parent, the animation channels the motion needs, and world poses
// (and skinned vertices) equal to our model's: `mocap fk` of the motion that was written, and
// the .pc2 that `mocap skin` writes from the same command line.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <set>
#include <tuple>

#include "mocap/demo/demo_motion.h"
#include "mocap/formats/motion_io.h"
#include "readback_util.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// float32 keys, node TRS and three.js's float32 matrices: positions agree within a few ulps of
// the figure's extent along each chain, rotations likewise (measured: up to 1.6e-7 of the
// extent and 7.4e-7 rad; skinned vertices 3e-7 of the extent); a wrong channel, order or unit
// is off by far more.
constexpr double kPositionRel = 1e-6;
constexpr double kAngleRad = 5e-6;

// Times on keys, between keys and at both ends of a clip of `frames` frames `frame_time` apart.
std::vector<double> SampleTimes(int64_t frames, double frame_time) {
  const double last = static_cast<double>(frames - 1);
  return {0.0,
          frame_time,
          0.5 * frame_time,
          std::floor(last / 3) * frame_time,
          (std::floor(last / 2) + 0.25) * frame_time,
          (last - 0.5) * frame_time,
          last * frame_time};
}

// The (node name, three.js property) tracks a faithful animation of `m` has: a rotation for
// every joint that leaves its rest rotation, a translation for every animated translation, a
// scale for every joint that leaves its rest scale; with `m`'s frame count keys each.
std::set<std::pair<std::string, std::string>> ExpectedTracks(const Motion& m) {
  std::set<std::pair<std::string, std::string>> out;
  for (int32_t j = 0; j < m.skeleton.joint_count(); ++j) {
    const Transform& rest = m.skeleton.rest_local[static_cast<size_t>(j)];
    for (int64_t f = 0; f < m.clip.frame_count; ++f) {
      const size_t i = m.clip.index(f, j);
      const std::string& name = m.skeleton.names[static_cast<size_t>(j)];
      if (RotationAngle(m.clip.rotations[i], rest.rotation) > 0) out.emplace(name, "quaternion");
      if (m.clip.has_scales() && m.clip.scales[i] != rest.scale) out.emplace(name, "scale");
    }
    if (m.clip.translation_animated[static_cast<size_t>(j)]) {
      out.emplace(m.skeleton.names[static_cast<size_t>(j)], "position");
    }
  }
  return out;
}

// One animation named as the clip, as long as it, with exactly the tracks `m` needs.
void ExpectAnimationOf(const json& reading, const Motion& m) {
  SCOPED_TRACE(reading["file"].get<std::string>());
  ASSERT_EQ(reading["animations"].size(), 1u);
  const json& a = reading["animations"][0];
  if (!m.clip.name.empty()) {
    EXPECT_EQ(a["name"], m.clip.name);
  }
  EXPECT_NEAR(a["duration"].get<double>(), m.clip.duration_s(), 1e-6 * std::max(1.0, m.clip.duration_s()));
  std::set<std::pair<std::string, std::string>> tracks;
  for (const json& t : a["tracks"]) {
    ASSERT_TRUE(t["node"].is_number()) << "a track for no node: " << t;
    tracks.emplace(reading["nodes"][t["node"].get<size_t>()]["name"].get<std::string>(),
                   t["property"].get<std::string>());
    EXPECT_EQ(t["keys"], m.clip.frame_count) << t;
  }
  EXPECT_EQ(tracks, ExpectedTracks(m));
}

Motion Load(const fs::path& path, const std::string& skeleton = "") {
  formats::LoadOptions options;
  options.skeleton_path = skeleton;
  auto loaded = formats::LoadMotion(path.string(), options);
  EXPECT_TRUE(loaded.ok()) << loaded.diagnostics.FormatAll();
  return loaded.ok() ? std::move(loaded.value->motion) : Motion{};
}

struct Walk {
  fs::path bvh;
  Motion motion;
  std::vector<double> times;
};

// `mocap demo DIR/walk.bvh` (the walk in centimetres, unit not declared) and the walk itself.
Walk DemoWalk(const TempDirGuard& dir) {
  Walk w{dir.path / "walk.bvh", {}, {}};
  EXPECT_EQ(RunMocap("demo " + ShellQuote(w.bvh)).code, 0);
  Diagnostics d;
  w.motion = *demo::GenerateDemoWalk({}, d);
  w.times = SampleTimes(w.motion.clip.frame_count, w.motion.clip.frame_time_s);
  return w;
}

TEST(ReadbackGltf, DemoGlbAndGltf) {
  const TempDirGuard dir("readback_gltf_demo");
  const Walk walk = DemoWalk(dir);
  for (const char* name : {"walk.glb", "walk.gltf"}) ASSERT_EQ(RunMocap("demo " + ShellQuote(dir.path / name)).code, 0);
  const FkModel model = RunFk(ShellQuote(walk.bvh) + " --units cm --out-units m --times " + TimesArg(walk.times));
  const auto readings =
      ReadGltfIndependently(dir.path, {{dir.path / "walk.glb", walk.times}, {dir.path / "walk.gltf", walk.times}});
  ASSERT_EQ(readings.size(), 2u);
  for (const json& r : readings) {
    ExpectCleanReading(r);
    EXPECT_EQ(r["nodes"].size(), 21u + 5u);  // joints and End Sites, nothing else
    ExpectNodesMatchModel(r, model, 1.0, kPositionRel * model.extent, kAngleRad);
    ExpectAnimationOf(r, walk.motion);
  }
}

// BVH (centimetres by --units), its glTF with the units node, and an ASF/AMC.
TEST(ReadbackGltf, ConvertGlbAndGltf) {
  const TempDirGuard dir("readback_gltf_convert");
  const Walk walk = DemoWalk(dir);
  const fs::path asf = OwnData() / "asf_amc" / "unusual_root.asf", amc = OwnData() / "asf_amc" / "unusual_root.amc";
  for (const auto& [out, options] : std::vector<std::pair<std::string, std::string>>{
           {"c.glb", " --units cm"}, {"c.gltf", " --units cm"}, {"k.glb", " --units cm --keep-units-node"}}) {
    ASSERT_EQ(RunMocap("convert " + ShellQuote(walk.bvh) + " " + ShellQuote(dir.path / out) + options).code, 0) << out;
  }
  const CliRun from_amc =
      RunMocap("convert " + ShellQuote(amc) + " " + ShellQuote(dir.path / "a.glb") + " --skeleton " + ShellQuote(asf));
  ASSERT_EQ(from_amc.code, 0) << from_amc.err;
  const Motion acclaim = Load(amc, asf.string());
  const std::vector<double> amc_times = SampleTimes(acclaim.clip.frame_count, acclaim.clip.frame_time_s);
  const auto readings = ReadGltfIndependently(dir.path, {{dir.path / "c.glb", walk.times},
                                                         {dir.path / "c.gltf", walk.times},
                                                         {dir.path / "k.glb", walk.times},
                                                         {dir.path / "a.glb", amc_times}});
  ASSERT_EQ(readings.size(), 4u);
  const FkModel model = RunFk(ShellQuote(walk.bvh) + " --units cm --out-units m --times " + TimesArg(walk.times));
  const Motion source = Load(walk.bvh);  // the BVH names no clip
  for (size_t i = 0; i < 3; ++i) {
    ExpectCleanReading(readings[i]);
    ExpectNodesMatchModel(readings[i], model, 1.0, kPositionRel * model.extent, kAngleRad);
    ExpectAnimationOf(readings[i], source);
  }
  // --keep-units-node: the joints keep centimetres under one root node that scales them.
  const int units = NodeNamed(readings[2], "mocap_units");
  ASSERT_GE(units, 0);
  EXPECT_EQ(readings[2]["nodes"][static_cast<size_t>(NodeNamed(readings[2], "Hips"))]["parent"], units);
  EXPECT_EQ(readings[2]["nodes"][static_cast<size_t>(units)]["extras"]["mocap_units_node"]["meters_per_unit"], 0.01);
  // The ASF declares its unit (length 1: inches); the glTF holds metres.
  const FkModel acclaim_model =
      RunFk(ShellQuote(amc) + " --skeleton " + ShellQuote(asf) + " --out-units m --times " + TimesArg(amc_times));
  ExpectCleanReading(readings[3]);
  ExpectNodesMatchModel(readings[3], acclaim_model, 1.0, kPositionRel * acclaim_model.extent, kAngleRad);
  ExpectAnimationOf(readings[3], acclaim);
}

// The walk onto the MakeHuman skeleton (163 joints whose names hold dots, which three.js strips
// from its own names): the .glb and .gltf against the same retarget written as BVH.
TEST(ReadbackGltf, RetargetGlbAndGltf) {
  MOCAP_REQUIRE_SHARED();
  const TempDirGuard dir("readback_gltf_retarget");
  const Walk walk = DemoWalk(dir);
  const fs::path target = SharedData() / "body_models" / "makehuman" / "default.mhskel";
  for (const char* out : {"r.bvh", "r.glb", "r.gltf"}) {
    const CliRun run = RunMocap("retarget " + ShellQuote(walk.bvh) + " --to " + ShellQuote(target) + " -o " +
                                ShellQuote(dir.path / out));
    ASSERT_EQ(run.code, 0) << out << "\n" << run.err;
  }
  const auto readings =
      ReadGltfIndependently(dir.path, {{dir.path / "r.glb", walk.times}, {dir.path / "r.gltf", walk.times}});
  ASSERT_EQ(readings.size(), 2u);
  // The BVH holds the target's decimetres, undeclared.
  const FkModel model =
      RunFk(ShellQuote(dir.path / "r.bvh") + " --units dm --out-units m --times " + TimesArg(walk.times));
  EXPECT_EQ(model.joints.size(), 163u);
  const Motion retargeted = Load(dir.path / "r.bvh");
  for (const json& r : readings) {
    ExpectCleanReading(r);
    ExpectNodesMatchModel(r, model, 1.0, kPositionRel * model.extent, kAngleRad);
    ExpectAnimationOf(r, retargeted);
  }
}

// Distance from p to the segment a-b.
double SegmentDistance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double t = d.squaredNorm() > 0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
  return (p - (a + t * d)).norm();
}

// `mocap demo --character`: the procedural character as the validator and three.js read it.
// three.js skins it at three times; every vertex stays within a capsule radius (11 cm at most)
// of a bone three.js puts there, and the body walks forward with the skeleton.
TEST(ReadbackGltf, DemoCharacterIsCleanAndItsSkinFollowsTheBones) {
  const TempDirGuard dir("readback_gltf_character");
  const fs::path bvh = dir.path / "walk.bvh", glb = dir.path / "walk_character.glb";
  const CliRun run = RunMocap("demo " + ShellQuote(bvh) + " --character " + ShellQuote(glb));
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.err.find(glb.string()), std::string::npos) << run.err;  // the path is printed
  EXPECT_EQ(RunMocap("demo " + ShellQuote(bvh) + " --character " + ShellQuote(dir.path / "c.obj")).code, 2);
  const std::vector<double> times = {0.0, 0.5, 1.0};
  const auto readings = ReadGltfIndependently(dir.path, {{glb, times}});
  ASSERT_EQ(readings.size(), 1u);
  const json& r = readings[0];
  ExpectCleanReading(r);
  ASSERT_EQ(r["skinned"].size(), 1u);
  const json& skinned = r["skinned"][0];
  const size_t count = skinned["vertex_count"];
  EXPECT_GT(count, 4000u);
  std::vector<std::pair<size_t, size_t>> bones;  // (parent node, node) of every joint and end site
  for (size_t i = 0; i < r["nodes"].size(); ++i) {
    if (r["nodes"][i]["parent"].is_number()) bones.push_back({r["nodes"][i]["parent"].get<size_t>(), i});
  }
  EXPECT_EQ(bones.size(), 20u + 5u);  // 21 joints (one root) and 5 end sites
  std::vector<Vec3> centroid;
  for (size_t s = 0; s < times.size(); ++s) {
    const json& world = r["world_positions"][s];
    const json& p = skinned["positions"][s];
    double worst = 0;
    Vec3 sum = Vec3::Zero();
    for (size_t v = 0; v < count; ++v) {
      const Vec3 q(p[3 * v].get<double>(), p[3 * v + 1].get<double>(), p[3 * v + 2].get<double>());
      sum += q;
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& [a, b] : bones) nearest = std::min(nearest, SegmentDistance(q, JsonVec3(world[a]), JsonVec3(world[b])));
      worst = std::max(worst, nearest);
    }
    centroid.push_back(sum / static_cast<double>(count));
    std::printf("[readback] demo character at %.1f s: every vertex within %.3f m of a bone\n", times[s], worst);
    EXPECT_LT(worst, 0.115) << "t = " << times[s];
  }
  // 110 cm/s along +Z: the body's centre moves about 0.55 m per half second.
  EXPECT_NEAR(centroid[1].z() - centroid[0].z(), 0.55, 0.08);
  EXPECT_NEAR(centroid[2].z() - centroid[0].z(), 1.10, 0.08);
}

// three.js's skinned vertices of `reading` at its times against frames `first`, `first + step`,
// ... of `pc2`, after `scale` (the glTF's metres to the cache's units).
void ExpectSkinnedLike(const json& reading, const DecodedCache& pc2, size_t step, double scale, double tolerance) {
  SCOPED_TRACE(reading["file"].get<std::string>());
  ASSERT_EQ(reading["skinned"].size(), 1u);
  const json& skinned = reading["skinned"][0];
  ASSERT_EQ(skinned["vertex_count"], pc2.points);
  ErrorStats err;
  for (size_t s = 0; s < reading["times"].size(); ++s) {
    const json& p = skinned["positions"][s];
    const size_t frame = s * step;
    ASSERT_LT(frame, pc2.samples);
    for (size_t i = 0; i < 3 * size_t{pc2.points}; ++i) {
      err.Add(std::abs(scale * p[i].get<double>() - pc2.positions[frame * 3 * pc2.points + i]),
              "frame " + std::to_string(frame));
    }
  }
  std::printf("[readback] %s: three.js skinning vs .pc2: max %.3g at %s\n",
              fs::path(reading["file"].get<std::string>()).filename().c_str(), err.max, err.max_at.c_str());
  EXPECT_LE(err.max, tolerance) << err.Summary();
}

// `mocap skin` with an OBJ body (automatic weights): the .glb/.gltf carry the skin; three.js
// skins it at the motion's frames and must find the vertices of the .pc2 written directly.
TEST(ReadbackGltf, SkinGlbAndGltfSkinLikeThePc2) {
  const TempDirGuard dir("readback_gltf_skin");
  const Walk walk = DemoWalk(dir);
  const fs::path mesh = dir.path / "bones.obj";
  WriteBoneMeshObj(mesh, walk.motion.skeleton);
  for (const char* out : {"s.pc2", "s.glb", "s.gltf"}) {
    const CliRun run = RunMocap("skin " + ShellQuote(walk.bvh) + " --mesh " + ShellQuote(mesh) + " --units cm -o " +
                                ShellQuote(dir.path / out));
    ASSERT_EQ(run.code, 0) << out << "\n" << run.err;
  }
  std::string error;
  const DecodedCache pc2 = DecodePc2(ReadText(dir.path / "s.pc2"), error);
  ASSERT_EQ(error, "");
  ASSERT_EQ(pc2.samples, walk.motion.clip.frame_count);
  std::vector<double> frame_times;
  for (int64_t f = 0; f < walk.motion.clip.frame_count; f += 6) {
    frame_times.push_back(static_cast<double>(f) * walk.motion.clip.frame_time_s);
  }
  const auto readings =
      ReadGltfIndependently(dir.path, {{dir.path / "s.glb", frame_times}, {dir.path / "s.gltf", frame_times}});
  ASSERT_EQ(readings.size(), 2u);
  const FkModel model = RunFk(ShellQuote(walk.bvh) + " --units cm --out-units m --times " + TimesArg(frame_times));
  for (const json& r : readings) {
    ExpectCleanReading(r);
    ExpectNodesMatchModel(r, model, 1.0, kPositionRel * model.extent, kAngleRad);
    // The cache is in the mesh's centimetres, the glTF in metres.
    ExpectSkinnedLike(r, pc2, 6, 100.0, kPositionRel * 100 * model.extent);
  }
}

// A skinned glTF (the Khronos CesiumMan) converted, and skinned by its own animation: the joint
// nodes against our reading of the source, three.js's skinning of the written skin against the
// .pc2 of the same skin command.
TEST(ReadbackGltf, FromASkinnedGltf) {
  MOCAP_REQUIRE_SHARED();
  const TempDirGuard dir("readback_gltf_cesium");
  const fs::path src = SharedData() / "gltf" / "CesiumMan" / "CesiumMan.glb";
  ASSERT_EQ(RunMocap("convert " + ShellQuote(src) + " " + ShellQuote(dir.path / "c.glb")).code, 0);
  for (const char* out : {"s.pc2", "s.glb"}) {
    const CliRun run = RunMocap("skin " + ShellQuote(src) + " -o " + ShellQuote(dir.path / out));
    ASSERT_EQ(run.code, 0) << out << "\n" << run.err;
  }
  const Motion source = Load(src);
  std::string error;
  const DecodedCache pc2 = DecodePc2(ReadText(dir.path / "s.pc2"), error);
  ASSERT_EQ(error, "");
  ASSERT_EQ(pc2.samples, source.clip.frame_count);
  std::vector<double> frame_times;
  for (int64_t f = 0; f < source.clip.frame_count; f += 8) {
    frame_times.push_back(source.clip.start_time_s + static_cast<double>(f) * source.clip.frame_time_s);
  }
  const std::vector<double> times = SampleTimes(source.clip.frame_count, source.clip.frame_time_s);
  const auto readings =
      ReadGltfIndependently(dir.path, {{dir.path / "c.glb", times}, {dir.path / "s.glb", frame_times}});
  ASSERT_EQ(readings.size(), 2u);
  const FkModel model = RunFk(ShellQuote(src) + " --times " + TimesArg(times));
  ExpectCleanReading(readings[0]);
  ExpectNodesMatchModel(readings[0], model, 1.0, kPositionRel * model.extent, kAngleRad);
  ExpectAnimationOf(readings[0], source);
  ExpectCleanReading(readings[1]);
  ExpectSkinnedLike(readings[1], pc2, 8, 1.0, kPositionRel * model.extent);
}

}  // namespace
}  // namespace mocap::test
