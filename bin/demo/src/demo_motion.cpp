// SPDX-License-Identifier: MIT
#include "mocap/demo/demo_motion.h"

#include <array>
#include <cmath>
#include <string>

#include "mocap/skeleton/euler.h"

namespace mocap::demo {
namespace {

constexpr double kCycleSeconds = 1.0;    // one left + one right step
constexpr double kSpeedCmPerS = 110.0;   // forward speed along +Z
constexpr double kHipHeightCm = 94.0;    // mean root height while walking
constexpr int64_t kMaxFrames = 1'000'000;

struct JointSpec {
  const char* name;
  int32_t parent;
  double x, y, z;  // rest offset from the parent, centimetres
};

// File order (parents first): the layout the BVH writer and `mocap info` show.
constexpr std::array<JointSpec, 21> kJoints = {{
    {"Hips", -1, 0, kHipHeightCm, 0},
    {"Spine", 0, 0, 10, 0},
    {"Spine1", 1, 0, 15, 0},
    {"Neck", 2, 0, 20, 0},
    {"Head", 3, 0, 10, 0},
    {"LeftShoulder", 2, 3, 15, 0},
    {"LeftArm", 5, 14, 0, 0},
    {"LeftForeArm", 6, 28, 0, 0},
    {"LeftHand", 7, 25, 0, 0},
    {"RightShoulder", 2, -3, 15, 0},
    {"RightArm", 9, -14, 0, 0},
    {"RightForeArm", 10, -28, 0, 0},
    {"RightHand", 11, -25, 0, 0},
    {"LeftUpLeg", 0, 9, -5, 0},
    {"LeftLeg", 13, 0, -45, 0},
    {"LeftFoot", 14, 0, -42, 0},
    {"LeftToeBase", 15, 0, -6, 14},
    {"RightUpLeg", 0, -9, -5, 0},
    {"RightLeg", 17, 0, -45, 0},
    {"RightFoot", 18, 0, -42, 0},
    {"RightToeBase", 19, 0, -6, 14},
}};

enum Joint : int32_t {
  kHips, kSpine, kSpine1, kNeck, kHead,
  kLeftShoulder, kLeftArm, kLeftForeArm, kLeftHand,
  kRightShoulder, kRightArm, kRightForeArm, kRightHand,
  kLeftUpLeg, kLeftLeg, kLeftFoot, kLeftToeBase,
  kRightUpLeg, kRightLeg, kRightFoot, kRightToeBase,
};

struct EndSiteSpec {
  int32_t parent;
  double x, y, z;
};
constexpr std::array<EndSiteSpec, 5> kEndSites = {{
    {kHead, 0, 18, 0},
    {kLeftHand, 18, 0, 0},
    {kRightHand, -18, 0, 0},
    {kLeftToeBase, 0, 0, 6},
    {kRightToeBase, 0, 0, 6},
}};

Quat Rot(double x_deg, double y_deg, double z_deg, EulerOrder order) {
  return QuatFromEuler(Vec3(x_deg, y_deg, z_deg) * kDegToRad, order);
}

double Smooth01(double v) { return 0.5 - 0.5 * std::cos(v); }  // 0 at v = 0, 1 at v = pi

// One leg. `phase` is 0 when the leg passes mid-swing. side = +1 left, -1 right.
void PoseLeg(double phase, double side, Quat& hip, Quat& knee, Quat& ankle, Quat& toe) {
  const double s = std::sin(phase);
  const double swing = std::pow(0.5 + 0.5 * std::cos(phase), 3.0);  // peaks at mid-swing
  // Negative x rotation swings a downward-pointing leg forward (+Z).
  hip = Rot(-(22.0 * s + 3.0), side * 3.0 * s, side * (1.0 + 2.0 * Smooth01(phase)), EulerOrder::kZXY);
  knee = Rot(5.0 + 55.0 * swing, side * 2.0 * s, 0.0, EulerOrder::kYXZ);
  ankle = Rot(-12.0 * std::sin(phase - 0.6), 0.0, -side * 2.0 * s, EulerOrder::kXYZ);
  toe = Rot(-10.0 * std::pow(Smooth01(phase + 0.8), 2.0), 0.0, 0.0, EulerOrder::kXYZ);
}

// One arm, swinging against the leg of the same side. side = +1 left, -1 right.
void PoseArm(double phase, double side, Quat& shoulder, Quat& arm, Quat& forearm, Quat& hand) {
  const double s = std::sin(phase);
  shoulder = Rot(0.0, side * 1.5 * s, -side * (4.0 + 2.0 * std::cos(2.0 * phase)), EulerOrder::kXYZ);
  // Lower the T-pose arm first (about z), then twist and swing (about y, x): R = Rx * Ry * Rz.
  arm = Rot(18.0 * s, side * 5.0, -side * 72.0, EulerOrder::kZYX);
  // Elbow flexion about the bone's y axis; negative bends a +X bone towards +Z.
  forearm = Rot(0.0, -side * (20.0 + 12.0 * (0.5 - 0.5 * s)), side * 3.0 * s, EulerOrder::kYZX);
  hand = Rot(3.0 * s, 0.0, -side * 5.0, EulerOrder::kXZY);
}

}  // namespace

int64_t DemoWalkFrameCount(const DemoWalkOptions& options) {
  const double fps = options.rate.fps();
  if (!(fps > 0.0) || !std::isfinite(fps) || !(options.seconds >= 0.0) || !std::isfinite(options.seconds)) return -1;
  const double frames = std::round(options.seconds * fps) + 1.0;
  if (frames > static_cast<double>(kMaxFrames)) return -1;
  return static_cast<int64_t>(frames);
}

std::optional<Motion> GenerateDemoWalk(const DemoWalkOptions& options, Diagnostics& diagnostics) {
  const int64_t frame_count = DemoWalkFrameCount(options);
  if (frame_count < 0) {
    diagnostics.Error(DiagCode::kInvalidArgument, {},
                      "demo walk needs a positive frame rate and a duration of 0 to " + std::to_string(kMaxFrames) +
                          " frames");
    return std::nullopt;
  }

  Motion motion;
  Skeleton& skeleton = motion.skeleton;
  skeleton.coords.meters_per_unit = 0.01;  // centimetres, +Y up, facing +Z
  skeleton.coords.unit_origin = Origin::kDeclared;
  skeleton.coords.axes_origin = Origin::kDeclared;
  for (const JointSpec& spec : kJoints) {
    Transform rest;
    rest.translation = Vec3(spec.x, spec.y, spec.z);
    skeleton.AddJoint(spec.name, spec.parent, rest);
  }
  for (const EndSiteSpec& spec : kEndSites) {
    EndSite site;
    site.parent = spec.parent;
    site.offset = Vec3(spec.x, spec.y, spec.z);
    skeleton.end_sites.push_back(site);
  }

  const double frame_time_s = options.rate.frame_time_s();
  Clip clip = Clip::AtRest(skeleton, frame_count, frame_time_s);
  clip.name = "demo_walk";
  clip.rate = options.rate;
  clip.translation_animated[kHips] = 1;

  for (int64_t f = 0; f < frame_count; ++f) {
    const double t = static_cast<double>(f) * frame_time_s;
    const double phase = 2.0 * kPi * t / kCycleSeconds;  // left leg
    const double phase_right = phase + kPi;
    const double s = std::sin(phase);
    auto rot = [&](int32_t j) -> Quat& { return clip.rotations[clip.index(f, j)]; };

    clip.translation_key(f, kHips) =
        Vec3(2.5 * s, kHipHeightCm + 1.5 * std::cos(2.0 * phase), kSpeedCmPerS * t);
    rot(kHips) = Rot(2.0 + 1.0 * std::cos(2.0 * phase), 6.0 * s, 3.0 * s, EulerOrder::kZXY);
    rot(kSpine) = Rot(2.0, -4.0 * s, -1.0 * s, EulerOrder::kYXZ);
    rot(kSpine1) = Rot(1.0 * std::cos(2.0 * phase), -4.0 * s, -1.5 * s, EulerOrder::kYXZ);
    rot(kNeck) = Rot(-2.0, 4.0 * s, 1.0 * s, EulerOrder::kZXY);
    rot(kHead) = Rot(3.0 - 1.0 * std::cos(2.0 * phase), 2.0 * s, 0.5 * s, EulerOrder::kZXY);

    PoseLeg(phase, 1.0, rot(kLeftUpLeg), rot(kLeftLeg), rot(kLeftFoot), rot(kLeftToeBase));
    PoseLeg(phase_right, -1.0, rot(kRightUpLeg), rot(kRightLeg), rot(kRightFoot), rot(kRightToeBase));
    PoseArm(phase, 1.0, rot(kLeftShoulder), rot(kLeftArm), rot(kLeftForeArm), rot(kLeftHand));
    PoseArm(phase_right, -1.0, rot(kRightShoulder), rot(kRightArm), rot(kRightForeArm), rot(kRightHand));
  }
  clip.MakeHemisphereContinuous();
  motion.clip = std::move(clip);
  return motion;
}

formats::SourceInfo DemoWalkSourceInfo() {
  formats::SourceInfo info;
  info.format = formats::FileFormat::kUnknown;
  info.units = "centimetres";
  info.declared_frames = -1;
  for (const JointSpec& spec : kJoints) {
    std::vector<std::string> channels;
    if (spec.parent < 0) channels = {"Xposition", "Yposition", "Zposition"};
    for (const char* c : {"Zrotation", "Xrotation", "Yrotation"}) channels.emplace_back(c);
    info.channels.push_back(std::move(channels));
  }
  return info;
}

}  // namespace mocap::demo
