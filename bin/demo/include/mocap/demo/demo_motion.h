// SPDX-License-Identifier: MIT
// The bundled default motion: a procedural walk on a 21-joint humanoid, so the project can
// demonstrate and test a full pipeline without any downloaded data (`mocap demo`).
//
// Skeleton (centimetres, +Y up, facing +Z, +X is the character's left; T-pose at rest):
//   Hips (root, translation animated)
//     Spine > Spine1 > Neck > Head [End Site]
//     Spine1 > LeftShoulder > LeftArm > LeftForeArm > LeftHand [End Site]   (and Right*)
//     LeftUpLeg > LeftLeg > LeftFoot > LeftToeBase [End Site]               (and Right*)
// Motion: one gait cycle per second (two steps), forward speed 110 cm/s along +Z, vertical
// bob at twice the cycle frequency, lateral sway, counter-rotating pelvis and spine, arms
// lowered from the T-pose and swinging against the legs. Rotations combine several axes
// so re-expressing them in another Euler order is a real test.
#pragma once

#include <optional>

#include "mocap/base/diagnostics.h"
#include "mocap/formats/motion_file.h"
#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/frame_rate.h"

namespace mocap::demo {

struct DemoWalkOptions {
  FrameRate rate = FrameRate::Rational(30, 1);  // sampling rate
  double seconds = 2.0;                         // duration: frames = round(seconds * fps) + 1
};

// Number of frames GenerateDemoWalk produces (the first and the last frame lie `seconds`
// apart, so the clip's duration is `seconds`). Returns -1 for invalid options.
int64_t DemoWalkFrameCount(const DemoWalkOptions& options);

// Generates the walk. Invalid options (rate not positive, seconds negative or not finite,
// more than 1e6 frames) give std::nullopt and a kInvalidArgument diagnostic.
std::optional<Motion> GenerateDemoWalk(const DemoWalkOptions& options, Diagnostics& diagnostics);

// A BVH-style channel layout for the demo skeleton (root: 3 positions + Zrotation Xrotation
// Yrotation, every other joint Zrotation Xrotation Yrotation, the common CMU layout), for
// writers that keep a source layout (SaveOptions::source).
formats::SourceInfo DemoWalkSourceInfo();

}  // namespace mocap::demo
