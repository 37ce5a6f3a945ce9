// SPDX-License-Identifier: MIT
// `mocap convert IN OUT.fbx`: the files diff equal to their sources both ways (read through
// Assimp), --fbx-version and --fbx-ascii, the output budget, the declared unit and axes, and
// the rotation orders; `mocap skin ... -o OUT.fbx`.
#include <gtest/gtest.h>

#include <cstring>

#include "blender_oracle.h"
#include "mocap/skeleton/coordinate_system.h"
#include "readback_util.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

// `mocap diff A B --json`: exit 0 and "pass".
void ExpectDiffPasses(const fs::path& a, const fs::path& b, const std::string& options = "") {
  const CliRun run = RunMocap("diff " + ShellQuote(a) + " " + ShellQuote(b) + " --json" + options);
  EXPECT_EQ(run.code, 0) << a << " vs " << b << "\n" << run.err << run.out.substr(0, 2000);
  const auto j = ParseJson(run.out);
  ASSERT_FALSE(j.is_discarded()) << run.out.substr(0, 500);
  EXPECT_TRUE(j["pass"].get<bool>());
  std::printf("[fbx-diff] %s vs %s: position %.3g, world rotation %.3g deg over %d times\n", a.filename().c_str(),
              b.filename().c_str(), j["max"]["position"].get<double>(), j["max"]["world_rotation_deg"].get<double>(),
              j["frames_compared"].get<int>());
}

struct Walk {
  TempDirGuard dir{"fbx_cli"};
  fs::path bvh = dir.path / "walk.bvh";
  Walk() { EXPECT_EQ(RunMocap("demo " + ShellQuote(bvh)).code, 0); }
};

TEST(CliFbx, ConvertedFilesDiffEqualToTheirSourcesBothWays) {
  Walk w;
  std::vector<fs::path> sources = {w.bvh};
  for (const char* shared : {"bvh/cmu_cgspeed/01_01.bvh", "asf_amc/cmu/01_01.amc", "bvh/mixamo/test_freebvh.bvh"}) {
    if (fs::exists(SharedData() / shared)) sources.push_back(SharedData() / shared);
  }
  for (const fs::path& source : sources) {
    for (const std::string variant : {"", " --fbx-ascii", " --fbx-version 7500"}) {
      SCOPED_TRACE(source.string() + variant);
      const fs::path out = w.dir.path / (source.stem().string() + ".fbx");
      const CliRun run = RunMocap("convert " + ShellQuote(source) + " " + ShellQuote(out) + variant);
      ASSERT_EQ(run.code, 0) << run.err;
      ExpectDiffPasses(source, out);
      ExpectDiffPasses(out, source);
    }
  }
}

TEST(CliFbx, VersionAndAsciiOptions) {
  Walk w;
  const fs::path out = w.dir.path / "w.fbx";
  ASSERT_EQ(RunMocap("convert " + ShellQuote(w.bvh) + " " + ShellQuote(out) + " --fbx-version 7500").code, 0);
  const std::string bytes = ReadText(out);
  ASSERT_GE(bytes.size(), 27u);
  uint32_t version = 0;
  std::memcpy(&version, bytes.data() + 23, 4);
  EXPECT_EQ(version, 7500u);
  ASSERT_EQ(RunMocap("convert " + ShellQuote(w.bvh) + " " + ShellQuote(out)).code, 0);
  std::memcpy(&version, ReadText(out).data() + 23, 4);
  EXPECT_EQ(version, 7400u);  // the default
  ASSERT_EQ(RunMocap("convert " + ShellQuote(w.bvh) + " " + ShellQuote(out) + " --fbx-ascii").code, 0);
  EXPECT_EQ(ReadText(out).rfind("; FBX 7.4.0 project file", 0), 0u);
  // Refusals: a version that is not written, FBX options for another format.
  const CliRun bad =
      RunMocap("convert " + ShellQuote(w.bvh) + " " + ShellQuote(w.dir.path / "x.fbx") + " --fbx-version 7300");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("7300"), std::string::npos) << bad.err;
  const CliRun other =
      RunMocap("convert " + ShellQuote(w.bvh) + " " + ShellQuote(w.dir.path / "x.glb") + " --fbx-ascii");
  EXPECT_EQ(other.code, 2);
  EXPECT_NE(other.err.find(".fbx output only"), std::string::npos) << other.err;
  EXPECT_FALSE(fs::exists(w.dir.path / "x.fbx"));
  EXPECT_FALSE(fs::exists(w.dir.path / "x.glb"));
}

TEST(CliFbx, OutputBudgetCoversFbx) {
  Walk w;
  const fs::path out = w.dir.path / "w.fbx";
  for (const std::string variant : {"", " --fbx-ascii"}) {
    const CliRun refused =
        RunMocap("convert " + ShellQuote(w.bvh) + " " + ShellQuote(out) + variant + " --max-output-bytes 1000");
    EXPECT_EQ(refused.code, 3) << refused.err;
    EXPECT_NE(refused.err.find("--max-output-bytes"), std::string::npos) << refused.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

// FBX declares the unit and axes: --out-units and --out-up apply, and the file says so.
TEST(CliFbx, OutputUnitAndAxesAreDeclared) {
  Walk w;
  const fs::path out = w.dir.path / "w.fbx";
  const CliRun run =
      RunMocap("convert " + ShellQuote(w.bvh) + " " + ShellQuote(out) + " --units cm --out-units m --out-up z");
  ASSERT_EQ(run.code, 0) << run.err;
  const auto info = ParseJson(RunMocap("info " + ShellQuote(out) + " --json").out);
  ASSERT_FALSE(info.is_discarded());
  EXPECT_DOUBLE_EQ(info["unit"]["meters_per_unit"].get<double>(), 1.0);
  EXPECT_EQ(info["unit"]["origin"], "declared");
  EXPECT_EQ(info["axes"]["up"], "+z");
  EXPECT_EQ(info["axes"]["forward"], "-y");
  EXPECT_NEAR(info["rest_height_m"].get<double>(), 1.71, 0.01);  // the demo walker, in metres either way
  ExpectDiffPasses(w.bvh, out, " --units cm");
}

// The BVH's per-joint orders are written natively, or all in one order with --rotation-order.
TEST(CliFbx, RotationOrdersAreWrittenPerJoint) {
  Walk w;
  const fs::path source = OwnData() / "bvh" / "rotation_orders.bvh";
  for (const std::string order : {"keep", "ZYX", "auto"}) {
    SCOPED_TRACE(order);
    const fs::path out = w.dir.path / ("orders_" + order + ".fbx");
    ASSERT_EQ(RunMocap("convert " + ShellQuote(source) + " " + ShellQuote(out) + " --rotation-order " + order).code, 0);
    ExpectDiffPasses(source, out);
    const auto info = ParseJson(RunMocap("info " + ShellQuote(out) + " --json").out);
    ASSERT_FALSE(info.is_discarded());
    for (const auto& joint : info["joints"]) {
      const std::string name = joint["name"];
      if (name.rfind("Listed", 0) != 0) continue;
      std::string rotations;
      for (const auto& c : joint["channels"]) {
        const std::string channel = c;
        if (channel.find("rotation") != std::string::npos) rotations += channel.substr(0, 1);
      }
      // keep: "ListedZXY" lists Z X Y; ZYX (R = Rx Ry Rz) lists X Y Z; auto: some full order.
      const std::string expected = order == "keep" ? name.substr(6) : order == "ZYX" ? "XYZ" : rotations;
      EXPECT_EQ(rotations, expected) << name;
      EXPECT_EQ(rotations.size(), 3u) << name;
    }
  }
}

// `mocap skin MOTION --mesh BODY -o body.fbx`: Assimp reads the skinned mesh; Blender (optional)
// skins it with its own armature deform to the vertices `mocap skin -o body.pc2` writes (our
// LBS), at two frames.
TEST(CliFbx, SkinnedBodyMatchesOurLinearBlendSkinning) {
  MOCAP_REQUIRE_SHARED();
  Walk w;
  const fs::path mesh = SharedData() / "body_models" / "makehuman";
  // The CMU walk on the MakeHuman skeleton (skin matches joints by name).
  const fs::path motion = w.dir.path / "walk_mh.bvh";
  const CliRun retarget = RunMocap("retarget " + ShellQuote(SharedData() / "bvh" / "cmu_cgspeed" / "01_01.bvh") +
                                   " --to " + ShellQuote(mesh / "default.mhskel") + " -o " + ShellQuote(motion));
  ASSERT_EQ(retarget.code, 0) << retarget.err;
  const fs::path fbx = w.dir.path / "body.fbx", pc2 = w.dir.path / "body.pc2";
  for (const fs::path& out : {fbx, pc2}) {
    const CliRun run =
        RunMocap("skin " + ShellQuote(motion) + " --mesh " + ShellQuote(mesh) + " --fps 30 -o " + ShellQuote(out));
    ASSERT_EQ(run.code, 0) << run.err;
  }
  const auto info = ParseJson(RunMocap("info " + ShellQuote(fbx) + " --json").out);
  ASSERT_FALSE(info.is_discarded());
  EXPECT_EQ(info["frame_count"], 688);  // 2751 frames at 120 fps, 30 fps from frame 0
  std::string error;
  const DecodedCache cache = DecodePc2(ReadText(pc2), error);
  ASSERT_TRUE(error.empty()) << error;
  MOCAP_REQUIRE_BLENDER();
  const double frame_time = info["frame_time"].get<double>();
  std::vector<int> vertices;
  for (uint32_t v = 0; v < cache.points; v += 7) vertices.push_back(static_cast<int>(v));
  const std::vector<int64_t> frames = {0, 401};
  nlohmann::json request = nlohmann::json::array(
      {{{"file", fbx.string()}, {"times", {frames[0] * frame_time, frames[1] * frame_time}}, {"vertices", vertices}}});
  const std::vector<nlohmann::json> readings = ReadWithBlender(request, w.dir.path);
  ASSERT_EQ(readings.size(), 1u);
  // Blender's world is metres, +Z up; the caches are in the body's decimetres, +Y up.
  CoordinateSystem body, blender;
  body.meters_per_unit = 0.1;
  blender.meters_per_unit = 1;
  blender.axes = AxisSystem{Axis::kPosZ, Axis::kNegY, Handedness::kRight};
  const CoordinateChange to_blender = ChangeBetween(body, blender);
  double worst = 0;
  Eigen::AlignedBox3d box;
  for (size_t k = 0; k < frames.size(); ++k) {
    for (size_t i = 0; i < vertices.size(); ++i) {
      const size_t at = (static_cast<size_t>(frames[k]) * cache.points + static_cast<size_t>(vertices[i])) * 3;
      const Vec3 ours = to_blender.Point(Vec3(cache.positions[at], cache.positions[at + 1], cache.positions[at + 2]));
      const auto& p = readings[0]["vertices"][k][i];
      box.extend(ours);
      worst = std::max(worst, (Vec3(p[0], p[1], p[2]) - ours).norm());
    }
  }
  std::printf("[fbx-blender] MakeHuman body, CMU walk (%zu of %u vertices, 2 frames): max %.3g m of extent %.3g m\n",
              vertices.size(), cache.points, worst, box.diagonal().norm());
  EXPECT_LE(worst, 1e-4 * box.diagonal().norm());
}

}  // namespace
}  // namespace mocap::test
