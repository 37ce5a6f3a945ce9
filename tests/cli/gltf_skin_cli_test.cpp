// SPDX-License-Identifier: MIT
// A motion written to glTF carries its joints as a skin too (issue 18), so that importers that
// build armatures from skins do: the skin lists every joint with the rest pose's inverse bind
// matrices, the file stays validator-clean (no error, no warning), three.js and our reader find
// the same joints, and Blender 3.4 (an optional oracle) imports one armature with one bone per
// joint whose heads are at the world positions `mocap fk` computes. `--no-skin` leaves the skin
// out (Blender then makes empties).
#include <gtest/gtest.h>

#include <cstring>
#include <map>

#include "blender_oracle.h"
#include "mocap/skeleton/coordinate_system.h"
#include "readback_util.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

// The JSON chunk of a .glb (the first chunk, right after the 12-byte header).
nlohmann::json GlbJson(const fs::path& glb) {
  const std::string bytes = ReadText(glb);
  if (bytes.size() < 20) return nlohmann::json();
  uint32_t length = 0;
  std::memcpy(&length, bytes.data() + 12, 4);
  if (bytes.size() < 20 + static_cast<size_t>(length)) return nlohmann::json();
  return nlohmann::json::parse(bytes.substr(20, length), nullptr, false);
}

struct Outputs {
  TempDirGuard dir{"gltf_skin_cli"};
  std::vector<fs::path> sources;
  Outputs() {
    const fs::path walk = dir.path / "walk.bvh";
    EXPECT_EQ(RunMocap("demo " + ShellQuote(walk)).code, 0);
    sources.push_back(walk);
    if (fs::exists(SharedData() / "bvh/cmu_cgspeed/01_01.bvh")) sources.push_back(SharedData() / "bvh/cmu_cgspeed/01_01.bvh");
  }
  // `mocap convert SOURCE OUT [options]`, OUT named after the source.
  fs::path Convert(const fs::path& source, const std::string& suffix, const std::string& options) {
    const fs::path out = dir.path / (source.stem().string() + suffix);
    const CliRun run = RunMocap("convert " + ShellQuote(source) + " " + ShellQuote(out) + options);
    EXPECT_EQ(run.code, 0) << run.err;
    return out;
  }
};

TEST(CliGltfSkin, ConvertWritesEveryJointAsASkinAndNoSkinLeavesItOut) {
  Outputs o;
  for (const fs::path& source : o.sources) {
    SCOPED_TRACE(source.string());
    const fs::path skinned = o.Convert(source, ".glb", ""), bare = o.Convert(source, "_bare.glb", " --no-skin");
    const FkModel fk = RunFk(ShellQuote(skinned) + " --frames 0");
    const nlohmann::json doc = GlbJson(skinned), bare_doc = GlbJson(bare);
    ASSERT_TRUE(doc.is_object() && bare_doc.is_object());
    ASSERT_EQ(doc["skins"].size(), 1u);
    EXPECT_FALSE(bare_doc.contains("skins"));
    // The skin's joints: every joint node, by name, in skeleton order.
    const nlohmann::json& joints = doc["skins"][0]["joints"];
    ASSERT_EQ(joints.size(), fk.joints.size());
    for (size_t j = 0; j < joints.size(); ++j) EXPECT_EQ(doc["nodes"][joints[j].get<size_t>()]["name"], fk.joints[j]);
    // Inverse bind matrices: an accessor of MAT4 floats, one per joint.
    const nlohmann::json& ibm = doc["accessors"][doc["skins"][0]["inverseBindMatrices"].get<size_t>()];
    EXPECT_EQ(ibm["type"], "MAT4");
    EXPECT_EQ(ibm["count"], joints.size());
    // The same motion either way, and the same as the source.
    for (const fs::path& out : {skinned, bare}) {
      const CliRun diff = RunMocap("diff " + ShellQuote(source) + " " + ShellQuote(out));
      EXPECT_EQ(diff.code, 0) << out << "\n" << diff.out << diff.err;
    }
    const std::vector<nlohmann::json> readings = ReadGltfIndependently(o.dir.path, {{skinned, {0.0}}, {bare, {0.0}}});
    ASSERT_EQ(readings.size(), 2u);
    for (const nlohmann::json& r : readings) ExpectCleanReading(r);
    // The skin is the only object that nothing uses: the validator's one info says so.
    EXPECT_EQ(readings[0]["validator"]["numInfos"], 1) << readings[0]["validator"]["messages"].dump(1);
    EXPECT_EQ(readings[1]["validator"]["numInfos"], 0) << readings[1]["validator"]["messages"].dump(1);
  }
}

TEST(CliGltfSkin, BlenderImportsTheSkinAsAnArmatureWithABonePerJointAtTheirPositions) {
  Outputs o;
  std::vector<std::pair<fs::path, FkModel>> files;
  nlohmann::json request = nlohmann::json::array();
  for (const fs::path& source : o.sources) {
    const fs::path skinned = o.Convert(source, ".glb", ""), bare = o.Convert(source, "_bare.glb", " --no-skin");
    const FkModel all = RunFk(ShellQuote(skinned) + " --frames 0");
    ASSERT_FALSE(all.joints.empty());
    // Three times over the take: its start, a third and two thirds in.
    const nlohmann::json info = ParseJson(RunMocap("info " + ShellQuote(skinned) + " --json").out);
    const double duration = info["frame_time"].get<double>() * (info["frame_count"].get<double>() - 1);
    const std::vector<double> times = {0.0, duration / 3, 2 * duration / 3};
    files.emplace_back(skinned, RunFk(ShellQuote(skinned) + " --times " + TimesArg(times)));
    request.push_back({{"file", skinned.string()}, {"times", times}});
    request.push_back({{"file", bare.string()}, {"times", nlohmann::json::array()}});
  }
  MOCAP_REQUIRE_BLENDER();
  const std::vector<nlohmann::json> readings = ReadWithBlender(request, o.dir.path);
  ASSERT_EQ(readings.size(), 2 * files.size());
  // glTF is metres, +Y up; Blender's world metres, +Z up.
  CoordinateSystem gltf = CoordinateSystem::Gltf(), blender;
  blender.meters_per_unit = 1;
  blender.axes = AxisSystem{Axis::kPosZ, Axis::kNegY, Handedness::kRight};
  const CoordinateChange to_blender = ChangeBetween(gltf, blender);
  for (size_t f = 0; f < files.size(); ++f) {
    const auto& [file, fk] = files[f];
    const nlohmann::json& r = readings[2 * f];
    SCOPED_TRACE(file.string());
    EXPECT_EQ(r["armatures"], 1);
    ASSERT_EQ(r["bones"].size(), fk.joints.size());
    std::map<std::string, std::string> parent_of;
    for (const nlohmann::json& bone : r["bones"])
      parent_of[bone["name"].get<std::string>()] = bone["parent"].is_null() ? "" : bone["parent"].get<std::string>();
    double worst = 0;
    for (size_t j = 0; j < fk.joints.size(); ++j) {
      const std::string& name = fk.joints[j];
      ASSERT_TRUE(parent_of.count(name) && r["heads"].contains(name)) << name;
      EXPECT_EQ(parent_of[name], fk.parents[j]) << name;
      for (size_t s = 0; s < fk.times.size(); ++s) {
        const Vec3 ours = to_blender.Point(fk.positions[s][j]);
        worst = std::max(worst, (JsonVec3(r["heads"][name][s]) - ours).norm());
      }
    }
    std::printf("[gltf-blender] %s: %zu bones, heads at %zu times max %.3g m off (extent %.3g m)\n",
                file.filename().c_str(), fk.joints.size(), fk.times.size(), worst, fk.extent);
    EXPECT_LE(worst, 1e-5 * fk.extent);
    // Without the skin Blender finds no armature: the joints come in as empties.
    const nlohmann::json& bare = readings[2 * f + 1];
    EXPECT_EQ(bare["armatures"], 0);
    EXPECT_GE(bare["empties"].get<size_t>(), fk.joints.size());
  }
}

}  // namespace
}  // namespace mocap::test
