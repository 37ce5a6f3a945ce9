// SPDX-License-Identifier: MIT
#include "mocap/skeleton/resample.h"

#include <gtest/gtest.h>

#include <random>

#include "mocap/skeleton/euler.h"
#include "test_math.h"

namespace mocap {
namespace {

Skeleton TwoJoints() {
  Skeleton s;
  s.AddJoint("root", -1, Transform{});
  Transform t;
  t.translation = Vec3(0, 1, 0);
  s.AddJoint("child", 0, t);
  return s;
}

// A smooth random motion at `rate`, `frames` long.
Clip SmoothClip(const Skeleton& s, const FrameRate& rate, int64_t frames, uint64_t seed) {
  Clip clip = Clip::AtRest(s, frames, static_cast<double>(rate.den) / static_cast<double>(rate.num));
  clip.rate = rate;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.2, 1.5);
  const double fa = u(rng), fb = u(rng), fc = u(rng);
  for (int64_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) * clip.frame_time_s;
    for (int32_t j = 0; j < s.joint_count(); ++j) {
      clip.rotations[clip.index(f, j)] =
          QuatFromEuler(Vec3(std::sin(fa * t + j), 0.7 * std::cos(fb * t), 2.0 * std::sin(fc * t + 0.3 * j)), EulerOrder::kZXY);
    }
    clip.translation_key(f, 0) = Vec3(t, std::sin(t), 0.5 * t * t);
  }
  clip.translation_animated[0] = 1;
  clip.MakeHemisphereContinuous();
  return clip;
}

TEST(ResampleClip, UpThenDownReproducesCoincidentKeysExactly) {
  const Skeleton s = TwoJoints();
  for (RotationInterp interp : {RotationInterp::kSlerp, RotationInterp::kCubic, RotationInterp::kNearest}) {
    const Clip c30 = SmoothClip(s, FrameRate::Rational(30, 1), 61, 7);
    ResampleOptions options;
    options.rotation = interp;
    const Clip c120 = ResampleClip(c30, FrameRate::Rational(120, 1), options);
    EXPECT_EQ(c120.frame_count, 241);
    const Clip back = ResampleClip(c120, FrameRate::Rational(30, 1), {.rotation = interp, .filter = false});
    ASSERT_EQ(back.frame_count, c30.frame_count);
    for (int64_t f = 0; f < back.frame_count; ++f) {
      for (int32_t j = 0; j < back.joint_count; ++j) {
        EXPECT_EQ(back.rotations[back.index(f, j)].coeffs(), c30.rotations[c30.index(f, j)].coeffs());
        EXPECT_EQ(back.translation(f, j), c30.translation(f, j));
      }
    }
  }
}

TEST(ResampleClip, UpsampledKeysAreExactAndBetweenKeysInterpolate) {
  const Skeleton s = TwoJoints();
  const Clip c30 = SmoothClip(s, FrameRate::Rational(30, 1), 31, 3);
  const Clip c60 = ResampleClip(c30, FrameRate::Rational(60, 1));
  for (int64_t f = 0; f < 31; ++f) {
    EXPECT_EQ(c60.rotations[c60.index(2 * f, 1)].coeffs(), c30.rotations[c30.index(f, 1)].coeffs());
  }
  // The midpoint of slerp is equidistant from both keys.
  const Quat a = c30.rotations[c30.index(4, 1)], b = c30.rotations[c30.index(5, 1)];
  const Quat m = c60.rotations[c60.index(9, 1)];
  EXPECT_NEAR(RotationAngle(a, m), RotationAngle(m, b), 1e-12);
  EXPECT_NEAR(RotationAngle(a, m) * 2, RotationAngle(a, b), 1e-12);
  // Linear translation midpoint.
  EXPECT_TRUE(c60.translation(9, 0).isApprox(
      0.5 * (c30.translation(4, 0) + c30.translation(5, 0)), 1e-14));
}

TEST(ResampleClip, NtscRateStaysRational) {
  const Skeleton s = TwoJoints();
  const Clip c = SmoothClip(s, FrameRate::Rational(24000, 1001), 49, 1);
  const Clip r = ResampleClip(c, FrameRate::Rational(30000, 1001), {});
  EXPECT_EQ(r.rate.ToString(), "30000/1001");
  EXPECT_DOUBLE_EQ(r.frame_time_s, 1001.0 / 30000.0);
  // 48 frames at 24000/1001 -> 60 frames at 30000/1001 (same duration, exactly).
  EXPECT_EQ(r.frame_count, 61);
  EXPECT_EQ(r.rotations[r.index(60, 1)].coeffs(), c.rotations[c.index(48, 1)].coeffs());
}

TEST(ResampleClip, CubicIsSmootherThanSlerpOnACurvedPath) {
  // Sample a known smooth rotation at 10 fps, upsample to 100 fps, compare with the truth.
  Skeleton s = TwoJoints();
  const FrameRate r10 = FrameRate::Rational(10, 1);
  Clip c = Clip::AtRest(s, 21, 0.1);
  c.rate = r10;
  auto truth = [](double t) { return QuatFromEuler(Vec3(std::sin(3 * t), std::cos(2 * t), t), EulerOrder::kXYZ); };
  for (int64_t f = 0; f < 21; ++f) c.rotations[c.index(f, 1)] = truth(0.1 * static_cast<double>(f));
  c.MakeHemisphereContinuous();
  double err_slerp = 0, err_cubic = 0;
  const Clip a = ResampleClip(c, FrameRate::Rational(100, 1), {.rotation = RotationInterp::kSlerp});
  const Clip b = ResampleClip(c, FrameRate::Rational(100, 1), {.rotation = RotationInterp::kCubic});
  for (int64_t k = 10; k < 190; ++k) {
    const Quat q = truth(0.01 * static_cast<double>(k));
    err_slerp = std::max(err_slerp, RotationAngle(q, a.rotations[a.index(k, 1)]));
    err_cubic = std::max(err_cubic, RotationAngle(q, b.rotations[b.index(k, 1)]));
  }
  EXPECT_LT(err_cubic, 0.5 * err_slerp) << err_cubic << " vs " << err_slerp;
}

TEST(ResampleClip, DownsamplingFilterRemovesContentAboveNyquist) {
  // 120 fps rotation about x oscillating at 25 Hz (above the 15 Hz Nyquist of 30 fps) on top
  // of a slow 1 Hz motion: the filtered 30 fps result must follow the slow part.
  Skeleton s = TwoJoints();
  Clip c = Clip::AtRest(s, 241, 1.0 / 120);
  c.rate = FrameRate::Rational(120, 1);
  auto slow = [](double t) { return 0.5 * std::sin(2 * kPi * t); };
  for (int64_t f = 0; f < 241; ++f) {
    const double t = static_cast<double>(f) / 120;
    c.rotations[c.index(f, 1)] = QuatFromEuler(Vec3(slow(t) + 0.2 * std::sin(2 * kPi * 25 * t), 0, 0), EulerOrder::kXYZ);
  }
  const Clip filtered = ResampleClip(c, FrameRate::Rational(30, 1), {});
  const Clip raw = ResampleClip(c, FrameRate::Rational(30, 1), {.filter = false});
  double err_f = 0, err_raw = 0;
  for (int64_t k = 4; k < filtered.frame_count - 4; ++k) {
    const double t = static_cast<double>(k) / 30;
    const double angle_f = EulerFromQuat(filtered.rotations[filtered.index(k, 1)], EulerOrder::kXYZ).x();
    const double angle_r = EulerFromQuat(raw.rotations[raw.index(k, 1)], EulerOrder::kXYZ).x();
    err_f = std::max(err_f, std::abs(angle_f - slow(t)));
    err_raw = std::max(err_raw, std::abs(angle_r - slow(t)));
  }
  EXPECT_GT(err_raw, 0.15);  // aliased: the 25 Hz component folds to 5 Hz
  EXPECT_LT(err_f, 0.2 * err_raw) << err_f;
}

TEST(ResampleClip, FrameCountCoversDurationExactly) {
  const Skeleton s = TwoJoints();
  const Clip c = SmoothClip(s, FrameRate::Rational(120, 1), 2751, 5);
  EXPECT_EQ(ResampleClip(c, FrameRate::Rational(30, 1)).frame_count, 688);  // 2750/4 = 687.5
  EXPECT_EQ(ResampleClip(c, FrameRate::Rational(25, 1)).frame_count, 573);  // 2750*25/120 = 572.9
}

TEST(ResampleClip, TimeScaleAndCrop) {
  const Skeleton s = TwoJoints();
  Clip c = SmoothClip(s, FrameRate::Rational(30, 1), 31, 5);
  ScaleTime(c, 2.0);
  EXPECT_EQ(c.rate.ToString(), "15");
  EXPECT_NEAR(c.duration_s(), 2.0, 1e-12);
  CropTime(c, 0.5, 1.0);
  EXPECT_EQ(c.frame_count, 8);  // frames at 0.5333 .. 1.0 on the 1/15 s grid: 8 ... 15
}

TEST(QuatExpLog, AreInverse) {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n;
  for (int i = 0; i < 1000; ++i) {
    Quat q = QuatFromXYZW(n(rng), n(rng), n(rng), n(rng)).normalized();
    if (q.w() < 0) q = Quat(-q.coeffs());
    EXPECT_TRUE(test::QuatNear(QuatExp(QuatLog(q)), q, 1e-14));
  }
  EXPECT_TRUE(test::QuatNear(Slerp(QuatIdentity(), QuatIdentity(), 0.3), QuatIdentity(), 0));
}

}  // namespace
}  // namespace mocap
