// SPDX-License-Identifier: MIT
// ASF/AMC -> glTF: FK of the written glTF equals FK of the AMC within 1e-5 x skeleton extent.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "mocap/formats/motion_io.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skeleton/motion_diff.h"
#include "mocap/skeleton/coordinate_system.h"
#include "test_data.h"

namespace mocap {
namespace {

TEST(GltfFromAsfAmc, EverySharedPairKeepsFk) {
  MOCAP_REQUIRE_SHARED();
  const auto dir = test::TempDir("gltf_from_amc");
  struct Pair {
    const char* amc;
    const char* asf;
  };
  for (const Pair& pair : {Pair{"asf_amc/cmu/01_01.amc", "asf_amc/cmu/01.asf"}, Pair{"asf_amc/cmu/backflip.amc", "asf_amc/cmu/backflip.asf"},
                           Pair{"asf_amc/endorphin/walking.amc", "asf_amc/endorphin/skeleton.asf"}}) {
    formats::LoadOptions load;
    load.skeleton_path = (test::SharedData() / pair.asf).string();
    const auto source = formats::LoadMotion((test::SharedData() / pair.amc).string(), load);
    ASSERT_TRUE(source.ok()) << source.diagnostics.FormatAll();
    const std::string out = (dir / "out.glb").string();
    const mocap::Diagnostics saved = formats::SaveMotion(out, source.value->motion, {});
    ASSERT_FALSE(saved.HasErrors()) << saved.FormatAll();
    formats::LoadOptions back_options;
    back_options.sample_rate = source.value->motion.clip.rate;  // keys are at the AMC's rate
    auto back = formats::LoadMotion(out, back_options);
    ASSERT_TRUE(back.ok()) << back.diagnostics.FormatAll();
    // glTF is metres: the ASF's :units length, converted exactly, and back.
    EXPECT_NEAR(source.value->motion.skeleton.coords.meters_per_unit * RestHeight(source.value->motion),
                RestHeight(back.value->motion), 1e-6) << pair.amc;
    ChangeCoordinates(back.value->motion, source.value->motion.skeleton.coords);
    const DiffReport r = DiffMotions(source.value->motion, back.value->motion);
    const Extent extent = MotionExtent(source.value->motion.skeleton, source.value->motion.clip);
    EXPECT_TRUE(r.unmatched_a.empty()) << pair.amc;
    EXPECT_EQ(r.frames_compared, source.value->motion.clip.frame_count) << pair.amc;
    EXPECT_LE(r.max_position, 1e-5 * extent.diagonal) << pair.amc << " max " << r.max_position;
    std::printf("%s -> glb: max joint error %.3g (%.3g x extent)\n", pair.amc, r.max_position, r.max_position / extent.diagonal);
  }
  std::filesystem::remove_all(dir);
}

// convert writes glTF through SaveMotionInPlace: the motion converted in place, not copied. The
// file and the diagnostics are SaveMotion's, byte for byte: a declared unit (CMU's), one given to
// a unit-less BVH, an unknown unit (its warning once), other axes (a turn and a mirror), and a
// units node (the motion kept as it is).
TEST(GltfFromAsfAmc, SavingInPlaceWritesWhatSavingACopyWrites) {
  MOCAP_REQUIRE_SHARED();
  const test::TempDirGuard dir("gltf_in_place");
  formats::LoadOptions amc_load;
  amc_load.skeleton_path = (test::SharedData() / "asf_amc/cmu/backflip.asf").string();
  const auto amc = formats::LoadMotion((test::SharedData() / "asf_amc/cmu/backflip.amc").string(), amc_load);
  const auto bvh = formats::LoadMotion((test::SharedData() / "bvh/cmu_cgspeed/01_01.bvh").string(), {});
  ASSERT_TRUE(amc.ok() && bvh.ok()) << amc.diagnostics.FormatAll() << bvh.diagnostics.FormatAll();
  ASSERT_TRUE(amc.value->motion.skeleton.coords.unit_known());
  ASSERT_FALSE(bvh.value->motion.skeleton.coords.unit_known());
  std::vector<Motion> motions = {amc.value->motion, bvh.value->motion, bvh.value->motion, amc.value->motion};
  motions[2].skeleton.coords.meters_per_unit = 0.01;
  motions[3].skeleton.coords.axes = AxisSystem{Axis::kPosZ, Axis::kNegY, Handedness::kRight};
  Motion mirrored = bvh.value->motion;
  mirrored.skeleton.coords.axes = AxisSystem{Axis::kPosY, Axis::kPosZ, Handedness::kLeft};
  motions.push_back(mirrored);
  const std::string out = (dir.path / "out.glb").string();
  for (size_t m = 0; m < motions.size(); ++m) {
    for (bool units_node : {false, true}) {
      SCOPED_TRACE("motion " + std::to_string(m) + (units_node ? ", units node" : ""));
      formats::SaveOptions save;
      save.keep_units_node = units_node;
      const Diagnostics copied = formats::SaveMotion(out, motions[m], save);
      const std::string copied_bytes = test::ReadText(out);
      Motion in_place = motions[m];
      const Diagnostics converted = formats::SaveMotionInPlace(out, in_place, save);
      ASSERT_FALSE(copied.HasErrors()) << copied.FormatAll();
      EXPECT_EQ(converted.FormatAll(), copied.FormatAll());
      EXPECT_TRUE(test::ReadText(out) == copied_bytes);
      EXPECT_GT(copied_bytes.size(), 1000u);
      const bool changed = !units_node && !(motions[m].skeleton.coords.axes == kGltfAxes &&
                                           (!motions[m].skeleton.coords.unit_known() || motions[m].skeleton.coords.meters_per_unit == 1.0));
      EXPECT_EQ(in_place.skeleton.coords.meters_per_unit == motions[m].skeleton.coords.meters_per_unit &&
                    in_place.skeleton.coords.axes == motions[m].skeleton.coords.axes,
                !changed);
      EXPECT_EQ(in_place.clip.frame_count, motions[m].clip.frame_count);
    }
  }
}

}  // namespace
}  // namespace mocap
