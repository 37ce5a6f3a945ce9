// SPDX-License-Identifier: MIT
// Blender 3.4's FBX importer as an optional oracle (skipped with a message when `blender` is not
// on PATH): every shared BVH and ASF/AMC motion (and an own fixture with all six rotation
// orders), written as .fbx, opens as an armature with one bone per joint and End Site under
// the same parents, at the clip's frame rate, with world joint positions at five frames equal to
// our FK within 1e-4 of the extent, after Blender's own conversion to metres and +Z up (from the
// file's UnitScaleFactor and axes). scripts/blender_readback.py does the reading.
#include "blender_oracle.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "test_data.h"
#include "mocap/demo/demo_motion.h"
#include "mocap/formats/fbx.h"
#include "mocap/formats/motion_io.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "test_data.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

struct Case {
  std::string what;
  Motion motion;
  formats::SourceInfo source;
  fs::path fbx;
  std::vector<int64_t> frames;
};

// Blender's world: metres, +Z up, the character facing -Y (its importer's target for any FBX axes).
CoordinateSystem BlenderWorld() {
  CoordinateSystem c;
  c.meters_per_unit = 1.0;
  c.axes = AxisSystem{Axis::kPosZ, Axis::kNegY, Handedness::kRight};
  return c;
}

void CheckReading(const Case& c, const nlohmann::json& reading) {
  const Skeleton& s = c.motion.skeleton;
  EXPECT_NEAR(reading["fps"].get<double>(), c.motion.clip.rate.fps(), 1e-6) << c.what;
  std::map<std::string, std::string> parent_of;
  for (const auto& b : reading["bones"])
    parent_of[b["name"]] = b["parent"].is_null() ? "" : b["parent"].get<std::string>();
  EXPECT_EQ(parent_of.size(), s.names.size() + s.end_sites.size()) << c.what << ": one bone per joint and End Site";
  const CoordinateChange to_blender = ChangeBetween(formats::FbxOutputCoordinates(s.coords), BlenderWorld());
  double worst = 0, extent = 0;
  std::string worst_at;
  for (size_t k = 0; k < c.frames.size(); ++k) {
    const std::vector<Mat4> model = AnimatedModelTransforms(s, c.motion.clip, c.frames[k], c.frames[k] + 1);
    Eigen::AlignedBox3d box;
    for (size_t j = 0; j < s.names.size(); ++j) {
      const Vec3 expected = to_blender.Point(model[j].topRightCorner<3, 1>());
      box.extend(expected);
      const auto heads = reading["heads"].find(s.names[j]);
      if (heads == reading["heads"].end()) {
        ADD_FAILURE() << c.what << ": no bone " << s.names[j];
        return;
      }
      const auto& p = (*heads)[k];
      const double e = (Vec3(p[0], p[1], p[2]) - expected).norm();
      if (e > worst) worst = e, worst_at = s.names[j] + " frame " + std::to_string(c.frames[k]);
    }
    extent = std::max(extent, box.diagonal().norm());
    for (size_t j = 0; j < s.names.size() && k == 0; ++j) {
      const int32_t p = s.parents[j];
      EXPECT_EQ(parent_of[s.names[j]], p < 0 ? "" : s.names[static_cast<size_t>(p)]) << c.what << ": " << s.names[j];
    }
  }
  std::printf("[fbx-blender] %-44s %zu bones, %.4g fps, max joint error %.3g m of extent %.3g m (%.2g) at %s\n",
              c.what.c_str(), parent_of.size(), reading["fps"].get<double>(), worst, extent, worst / extent,
              worst_at.c_str());
  EXPECT_LE(worst, 1e-4 * extent) << c.what << " at " << worst_at;
}

std::vector<int64_t> FiveFrames(int64_t n) {
  std::vector<int64_t> out;
  for (int i = 0; i < 5; ++i) out.push_back(std::llround(static_cast<double>(i) * static_cast<double>(n - 1) / 4.0));
  return out;
}

TEST(BlenderFbx, ImportsArmaturesWithOurFkAndFrameRate) {
  MOCAP_REQUIRE_BLENDER();
  const TempDirGuard dir("fbx_blender");
  std::vector<Case> cases;
  const auto add = [&](const std::string& what, const fs::path& path, std::optional<AxisSystem> axes) {
    auto loaded = formats::LoadMotion(path.string(), formats::LoadOptions{});
    ASSERT_TRUE(loaded.ok()) << loaded.diagnostics.FormatAll();
    Case& c = cases.emplace_back(Case{what, std::move(loaded.value->motion), std::move(loaded.value->source), {}, {}});
    if (axes) c.motion.skeleton.coords.axes = *axes;
    c.fbx =
        dir.path / (std::to_string(cases.size()) + "_" + path.stem().string() + ".fbx");  // 01_01.bvh and .amc differ
    c.frames = FiveFrames(c.motion.clip.frame_count);
  };
  add("rotation_orders.bvh", OwnData() / "bvh" / "rotation_orders.bvh", std::nullopt);
  // Every shared motion, and one of them declared +z up (Blender turns it into its own +z up).
  for (const char* folder : {"bvh", "asf_amc"}) {
    for (const fs::path& p : FilesWithExtension(SharedData() / folder, folder == std::string("bvh") ? ".bvh" : ".amc")) {
      add(p.parent_path().filename().string() + "/" + p.filename().string(), p, std::nullopt);
    }
  }
  if (fs::exists(SharedData())) {
    add("makehuman walk1.bvh as +z up", SharedData() / "bvh" / "makehuman" / "walk1.bvh",
        AxisSystem{Axis::kPosZ, Axis::kNegY, Handedness::kRight});
  }
  nlohmann::json request = nlohmann::json::array();
  for (const Case& c : cases) {
    formats::SaveOptions save;
    save.source = &c.source;
    const Diagnostics d = formats::SaveMotion(c.fbx.string(), c.motion, save);
    ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
    std::vector<double> times;
    for (int64_t f : c.frames)
      times.push_back(c.motion.clip.start_time_s + static_cast<double>(f) * c.motion.clip.frame_time_s);
    request.push_back({{"file", c.fbx.string()}, {"times", times}});
  }
  const std::vector<nlohmann::json> readings = ReadWithBlender(request, dir.path);
  for (size_t i = 0; i < readings.size() && i < cases.size(); ++i) CheckReading(cases[i], readings[i]);
}

}  // namespace
}  // namespace mocap::test
