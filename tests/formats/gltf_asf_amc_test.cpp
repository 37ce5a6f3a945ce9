// SPDX-License-Identifier: MIT
// ASF/AMC -> glTF: FK of the written glTF equals FK of the AMC within 1e-5 x skeleton extent.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace mocap
