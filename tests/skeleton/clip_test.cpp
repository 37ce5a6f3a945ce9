// SPDX-License-Identifier: MIT
// The clip's translation tracks: kept only for the joints that have one, read the same either way.
#include "mocap/skeleton/clip.h"

#include <gtest/gtest.h>

#include <cmath>

#include "mocap/skeleton/coordinate_system.h"
#include "mocap/skeleton/euler.h"
#include "mocap/skeleton/resample.h"

namespace mocap {
namespace {

Skeleton Chain(int32_t joints) {
  Skeleton s;
  for (int32_t j = 0; j < joints; ++j) {
    Transform t;
    t.translation = Vec3(0.1 * j, 1.0 + j, -0.5 * j);
    s.AddJoint("j" + std::to_string(j), j - 1, t);
  }
  return s;
}

// Joints 0 and 3 translate; every joint rotates.
Clip CompactClip(const Skeleton& s, int64_t frames) {
  std::vector<uint8_t> animated(static_cast<size_t>(s.joint_count()), 0);
  animated[0] = animated[3] = 1;
  Clip clip = Clip::Sized(s, frames, 1.0 / 30, animated);
  for (int64_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / 30;
    for (int32_t j = 0; j < s.joint_count(); ++j) {
      clip.rotations[clip.index(f, j)] = QuatFromEuler(Vec3(std::sin(t + j), 0.3 * std::cos(2 * t), 0.1 * j), EulerOrder::kZXY);
    }
    clip.translation_key(f, 0) = Vec3(t, std::sin(t), 2.0);
    clip.translation_key(f, 3) = Vec3(0.0, 4.0 + std::cos(3 * t), 0.25 * t);
  }
  return clip;
}

TEST(Clip, SizedKeepsTracksForTheAnimatedJointsOnly) {
  const Skeleton s = Chain(5);
  const Clip clip = CompactClip(s, 7);
  EXPECT_EQ(clip.Validate(s), "");
  EXPECT_EQ(clip.translation_track_count, 2);
  EXPECT_EQ(clip.translation_keys.size(), 14u);
  EXPECT_EQ(clip.translation_animated, (std::vector<uint8_t>{1, 0, 0, 1, 0}));
  for (int64_t f = 0; f < 7; ++f) {
    EXPECT_EQ(clip.translation(f, 1), s.rest_local[1].translation);
    EXPECT_EQ(clip.translation(f, 4), s.rest_local[4].translation);
    EXPECT_EQ(clip.Local(f, 2).translation, s.rest_local[2].translation);
    const double t = static_cast<double>(f) / 30;
    EXPECT_EQ(clip.translation(f, 3), Vec3(0.0, 4.0 + std::cos(3 * t), 0.25 * t));
  }
}

TEST(Clip, EveryJointTrackedReadsTheSame) {
  const Skeleton s = Chain(5);
  const Clip compact = CompactClip(s, 9);
  Clip dense = compact;
  dense.TrackAllTranslations();
  EXPECT_EQ(dense.Validate(s), "");
  ASSERT_EQ(dense.translation_keys.size(), 45u);
  EXPECT_EQ(dense.translation_animated, compact.translation_animated);
  for (int64_t f = 0; f < 9; ++f) {
    for (int32_t j = 0; j < 5; ++j) {
      EXPECT_EQ(dense.translation(f, j), compact.translation(f, j)) << f << " " << j;
      EXPECT_EQ(dense.translation_keys[dense.index(f, j)], compact.translation(f, j));  // at index()
    }
  }
  const Clip again = [&] {
    Clip c = dense;
    c.TrackAllTranslations();  // already whole: unchanged
    return c;
  }();
  EXPECT_EQ(again.translation_keys, dense.translation_keys);
}

TEST(Clip, KeepFramesCutsTheCompactTracks) {
  const Skeleton s = Chain(5);
  const Clip whole = CompactClip(s, 10);
  Clip part = whole;
  part.KeepFrames(3, 8);
  EXPECT_EQ(part.Validate(s), "");
  ASSERT_EQ(part.frame_count, 5);
  for (int64_t f = 0; f < 5; ++f) {
    for (int32_t j = 0; j < 5; ++j) EXPECT_EQ(part.translation(f, j), whole.translation(f + 3, j));
  }
}

TEST(Clip, ValidateCatchesInconsistentTracks) {
  const Skeleton s = Chain(4);
  Clip clip = CompactClip(s, 3);
  ASSERT_EQ(clip.Validate(s), "");
  Clip animated_without_track = clip;
  animated_without_track.translation_animated[1] = 1;
  EXPECT_NE(animated_without_track.Validate(s), "");
  Clip shared_column = clip;
  shared_column.translation_track[1] = shared_column.translation_track[0];
  EXPECT_NE(shared_column.Validate(s), "");
  Clip past_the_joints = clip;  // a column past every joint: refused before it is looked up
  past_the_joints.translation_track_count = 9;
  past_the_joints.translation_track[1] = 8;
  past_the_joints.translation_keys.resize(3 * 9);
  EXPECT_NE(past_the_joints.Validate(s), "");
  Clip short_keys = clip;
  short_keys.translation_keys.pop_back();
  EXPECT_NE(short_keys.Validate(s), "");
  Clip bad_static = clip;
  bad_static.static_translations[2].x() = NAN;
  EXPECT_NE(bad_static.Validate(s), "");
}

// Resampling and changing axes and units see the same translations whether the static ones are
// stored as keys or not.
TEST(Clip, ResampleAndCoordinatesAgreeOnCompactAndWholeTracks) {
  Skeleton s = Chain(5);
  s.coords.meters_per_unit = 0.01;
  s.coords.unit_origin = Origin::kDeclared;
  s.coords.axes = AxisSystem{Axis::kPosZ, Axis::kNegY, Handedness::kRight};
  s.coords.axes_origin = Origin::kDeclared;
  const Clip compact = CompactClip(s, 31);
  Clip dense = compact;
  dense.TrackAllTranslations();
  for (const bool filter : {false, true}) {
    for (const FrameRate rate : {FrameRate::Rational(24, 1), FrameRate::Rational(60, 1), FrameRate::Rational(10, 1)}) {
      const Clip a = ResampleClip(compact, rate, {.filter = filter});
      const Clip b = ResampleClip(dense, rate, {.filter = filter});
      ASSERT_EQ(a.frame_count, b.frame_count);
      EXPECT_EQ(a.translation_track_count, 2);
      for (int64_t f = 0; f < a.frame_count; ++f) {
        for (int32_t j = 0; j < 5; ++j) {
          EXPECT_EQ(a.translation(f, j), b.translation(f, j)) << rate.fps() << " " << f << " " << j;
          EXPECT_EQ(a.rotations[a.index(f, j)].coeffs(), b.rotations[b.index(f, j)].coeffs());
        }
      }
    }
  }
  Motion ma{s, compact}, mb{s, dense};
  CoordinateSystem to = CoordinateSystem::Gltf();
  ChangeCoordinates(ma, to);
  ChangeCoordinates(mb, to);
  for (int64_t f = 0; f < 31; ++f) {
    for (int32_t j = 0; j < 5; ++j) EXPECT_EQ(ma.clip.translation(f, j), mb.clip.translation(f, j));
  }
  EXPECT_EQ(ma.clip.translation(4, 2), ma.skeleton.rest_local[2].translation);  // static follows the skeleton
  EXPECT_NE(ma.clip.translation(4, 2), s.rest_local[2].translation);
}

}  // namespace
}  // namespace mocap
