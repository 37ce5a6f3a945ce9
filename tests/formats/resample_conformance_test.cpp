// SPDX-License-Identifier: MIT
// Resampling and Euler re-expression on real captures, measured with the diff engine.
#include <gtest/gtest.h>

#include <cstdio>

#include "mocap/formats/bvh.h"
#include "mocap/formats/motion_io.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skeleton/motion_diff.h"
#include "mocap/skeleton/resample.h"
#include "test_data.h"

namespace mocap {
namespace {

Motion LoadShared(const std::string& relative) {
  const auto result = formats::LoadMotion((test::SharedData() / relative).string(), {});
  EXPECT_TRUE(result.ok()) << result.diagnostics.FormatAll();
  return result.value ? result.value->motion : Motion{};
}

TEST(ResampleConformance, Cmu0101DownToThirtyAndBackStaysWithinFilterBound) {
  MOCAP_REQUIRE_SHARED();
  Motion source = LoadShared("bvh/cmu_cgspeed/01_01.bvh");
  ASSERT_EQ(source.clip.rate.ToString(), "120");
  // Row 0 of the cgspeed conversion is a synthetic reference pose, 136 degrees away from row 1
  // at the forearms: not motion, and no sampling of it is meaningful. Rows 1.. are the take.
  source.clip.KeepFrames(1, source.clip.frame_count);
  source.clip.start_time_s = 0;
  // On the 120 fps time line the resampler uses (the file says 0.0083333 s, which parts from
  // 1/120 by 1.1% of a frame at the end): DiffMotions then pairs every frame with its twin.
  source.clip.frame_time_s = source.clip.rate.frame_time_s();
  Motion round = source;
  round.clip = ResampleClip(ResampleClip(source.clip, FrameRate::Rational(30, 1)), FrameRate::Rational(120, 1));
  const DiffReport filtered = DiffMotions(source, round);
  Motion raw = source;
  raw.clip = ResampleClip(ResampleClip(source.clip, FrameRate::Rational(30, 1), {.filter = false}), FrameRate::Rational(120, 1));
  const DiffReport unfiltered = DiffMotions(source, raw);
  double mean = 0;
  for (const JointDiff& d : filtered.joints) mean += d.mean_position;
  mean /= static_cast<double>(filtered.joints.size());
  std::printf("01_01 120->30->120 fps: filtered max %.4f mean %.4f units, max %.3f deg (worst %s); "
              "unfiltered max %.4f units, %.3f deg; extent %.2f, frames %lld\n",
              filtered.max_position, mean, filtered.max_world_rotation_deg, filtered.worst_joint.c_str(),
              unfiltered.max_position, unfiltered.max_world_rotation_deg, filtered.extent,
              static_cast<long long>(filtered.frames_compared));
  // Bound: the 30 fps grid carries content below 15 Hz; the Gaussian (sigma = 1.6 source
  // frames) passes a 3 Hz component at exp(-2 pi^2 sigma^2 f^2) = 97% (f = 3/120 cycles per
  // frame), so on this take (jumps; hand and foot speeds up to ~1.5 units per 120 fps frame)
  // the round trip loses about 3% of each joint's fast excursions: the max stays below 2% and
  // the mean below 0.2% of the body extent (~37 units). Measured: max 0.41, mean 0.023 units.
  // 2751 rows -> 688 frames at 30 fps -> 2749 at 120 fps (the 30 fps grid ends 2 rows early).
  EXPECT_EQ(filtered.frames_compared, 4 * ((source.clip.frame_count - 1) / 4) + 1);
  EXPECT_LT(filtered.max_position, 0.02 * filtered.extent);
  EXPECT_LT(mean, 0.002 * filtered.extent);
}

TEST(ResampleConformance, UpsamplingThirtyToHundredTwentyAndBackIsExact) {
  MOCAP_REQUIRE_SHARED();
  const Motion source = LoadShared("bvh/cmu_cgspeed/01_01.bvh");
  Motion at30 = source;
  at30.clip = ResampleClip(source.clip, FrameRate::Rational(30, 1), {.filter = false});
  Motion back = at30;
  for (RotationInterp interp : {RotationInterp::kSlerp, RotationInterp::kCubic}) {
    // Default options on the way down: the filter is on, and must leave band-limited tracks alone.
    back.clip = ResampleClip(ResampleClip(at30.clip, FrameRate::Rational(120, 1), {.rotation = interp}),
                             FrameRate::Rational(30, 1), {.rotation = interp});
    const DiffReport r = DiffMotions(at30, back);
    EXPECT_EQ(r.frames_compared, at30.clip.frame_count);
    EXPECT_LE(r.max_position, 1e-9);
    EXPECT_LE(r.max_world_rotation_deg, 1e-9);
  }
}

TEST(ResampleConformance, EveryBvhReexpressedInEveryOrderMatchesItsSource) {
  MOCAP_REQUIRE_SHARED();
  const auto files = test::FilesWithExtension(test::SharedData() / "bvh", ".bvh");
  ASSERT_FALSE(files.empty());
  for (const auto& file : files) {
    const auto loaded = formats::LoadMotion(file.string(), {});
    ASSERT_TRUE(loaded.ok()) << file << "\n" << loaded.diagnostics.FormatAll();
    const Motion& source = loaded.value->motion;
    double worst = 0;
    for (int variant = 0; variant <= 6; ++variant) {
      formats::BvhFromCanonicalOptions options;
      if (variant < 6) options.rotation_order = kAllEulerOrders[static_cast<size_t>(variant)];
      else options.rotation_order_auto = true;
      mocap::Diagnostics diagnostics;
      const formats::BvhDocument doc = formats::FromCanonical(source, options, diagnostics);
      const std::string text = formats::WriteBvh(doc);
      const auto parsed = formats::ParseBvh(text, "reexpressed.bvh", {});
      ASSERT_TRUE(parsed.ok()) << parsed.diagnostics.FormatAll();
      const auto canonical = formats::ToCanonical(*parsed.value, "reexpressed.bvh");
      ASSERT_TRUE(canonical.ok());
      const DiffReport r = DiffMotions(source, *canonical.value);
      ASSERT_EQ(r.frames_compared, source.clip.frame_count);
      const Extent extent = MotionExtent(source.skeleton, source.clip);
      EXPECT_LE(r.max_position, 1e-9 * extent.largest_abs_coordinate) << file << " variant " << variant;
      worst = std::max(worst, r.max_position / extent.largest_abs_coordinate);
      // No consecutive-frame jump above 180 degrees in any written rotation channel.
      for (const auto& joint : doc.joints) {
        for (size_t c = 0; c < joint.channels.size(); ++c) {
          const auto ch = joint.channels[c];
          if (ch != formats::BvhChannel::kXrotation && ch != formats::BvhChannel::kYrotation &&
              ch != formats::BvhChannel::kZrotation)
            continue;
          for (int64_t f = 1; f < doc.frame_count; ++f) {
            const double prev = doc.motion[static_cast<size_t>(f - 1) * doc.channel_count + joint.first_channel + c];
            const double cur = doc.motion[static_cast<size_t>(f) * doc.channel_count + joint.first_channel + c];
            ASSERT_LE(std::abs(cur - prev), 180.0) << file << " joint " << joint.name << " frame " << f;
          }
        }
      }
    }
    std::printf("%s: worst re-expression error %.3g x extent\n", file.filename().string().c_str(), worst);
  }
}

}  // namespace
}  // namespace mocap
