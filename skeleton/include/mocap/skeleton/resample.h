// SPDX-License-Identifier: MIT
// Resampling of clips to another frame rate or to arbitrary times.
//
// Interpolation (between the two source keys around t):
//  - rotations: kSlerp (default, constant angular velocity between keys), kCubic (squad:
//    a C1 spline on SO(3) through every key, Shoemake's tangents), kNearest (the closer key;
//    ties go to the earlier key);
//  - translations and scales: kLinear (default), kCubic (Catmull-Rom Hermite, end tangents
//    one-sided), kNearest.
// Times that coincide with a source key reproduce that key exactly (bit for bit). With
// rational rates the coincidence test is exact integer arithmetic (a 23.976 fps clip stays
// 24000/1001, never rounded).
//
// Downsampling (target rate below the source rate) low-pass filters first unless
// `filter = false`: a Gaussian kernel over source frames with sigma = 0.4 * (source rate /
// target rate) source frames, truncated at 3 sigma and renormalized at the clip ends, centred
// on the exact target time. Its response at the target Nyquist frequency is about 0.45 (-7 dB),
// which removes the aliasing of motion content above it while keeping the signal below.
// Rotations are filtered in the tangent space of the nearest source key (weighted mean of
// log(q_ref^-1 q_i), mapped back with exp), translations component-wise.
// A joint whose source tracks already lie on the target grid (every target frame is a source
// key and every source frame equals the slerp, cubic or nearest interpolation of those keys,
// within 1e-9, as after
// an upsampling) is not filtered: up-then-down sampling returns the original keys exactly.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/frame_rate.h"

namespace mocap {

enum class RotationInterp : uint8_t { kSlerp, kCubic, kNearest };
enum class TranslationInterp : uint8_t { kLinear, kCubic, kNearest };

struct ResampleOptions {
  RotationInterp rotation = RotationInterp::kSlerp;
  TranslationInterp translation = TranslationInterp::kLinear;
  bool filter = true;  // low-pass before downsampling
};

// Interpolates the local transforms of every joint at time `t_s` (seconds on the clip's time
// line, i.e. start_time_s at frame 0; clamped to the clip). `out` gets joint_count entries.
// No filtering (use ResampleClip for rate changes).
void SampleLocalPose(const Clip& clip, double t_s, const ResampleOptions& options, std::vector<Transform>& out);

// Resamples `clip` to `rate` over its whole duration: frame k is at start + k / rate, for
// every k with k / rate <= duration (exactly, for rational rates). The result's frame_time_s is
// 1 / rate and its `rate` is `rate`.
Clip ResampleClip(const Clip& clip, const FrameRate& rate, const ResampleOptions& options = {});

// Multiplies time by `factor` (> 0): durations scale, the frame count stays. A rational rate
// stays rational when the scaled one fits a candidate (120 fps x 2 -> exactly 60 fps, frame
// time 1/60); otherwise the frame time is multiplied and the rate re-detected.
void ScaleTime(Clip& clip, double factor);

// Keeps the frames whose time lies in [t0_s, t1_s] (seconds from the clip start).
void CropTime(Clip& clip, double t0_s, double t1_s);

// exp/log maps of unit quaternions (log returns the rotation vector / 2, i.e. the vector part
// of the quaternion logarithm).
Vec3 QuatLog(const Quat& q);
Quat QuatExp(const Vec3& v);
// Spherical linear interpolation along the shorter arc; u = 0 returns a exactly, u = 1 b.
Quat Slerp(const Quat& a, const Quat& b, double u);

// Local transforms of every joint of `skeleton` at time `t_s` for drivers that evaluate a clip
// at arbitrary times (mocap skin): the skeleton's rest pose for an empty clip, else the frames
// around t (clamped to the clip, no snapping onto keys) blended as (1 - a) x0 + a x1 for
// translations and scales and with Eigen's slerp (then normalized) for rotations. Numerically
// this is not SampleLocalPose (another slerp and lerp form): it keeps the vertices `mocap skin`
// writes bit for bit what they were.
void SampleLocalPoseOrRest(const Skeleton& skeleton, const Clip& clip, double t_s, std::vector<Transform>& out);

}  // namespace mocap
