// SPDX-License-Identifier: MIT
// The pieces of a SCAPE training set that do not read files: deterministic random numbers,
// random poses inside per-joint angle caps, and random convex mixes of shape targets. The
// generator that poses a body with them and writes the meshes (`mocap scape synth`) lives in
// the CLI, which has the readers.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "mocap/skeleton/skeleton.h"

namespace mocap::body {

// SplitMix64 (Steele, Lea, Flood 2014): the same seed gives the same numbers on every platform
// and standard library (the std distributions do not promise that).
class TrainingRandom {
 public:
  explicit TrainingRandom(uint64_t seed) : state_(seed) {}
  uint64_t Next();
  double Uniform();                            // [0, 1), 53 random bits
  double Uniform(double lo, double hi);        // [lo, hi)
  uint64_t Below(uint64_t n);                  // [0, n), n > 0 (rejection: no modulo bias)
  Vec3 UnitVector();                           // uniform on the sphere

 private:
  uint64_t state_;
};

// The largest rotation (degrees) a random pose gives a joint away from its rest rotation, by the
// joint's name in MakeHuman's default skeleton (other skeletons: by the same name words): the
// spine and neck 15, the head 20, clavicles 10, shoulders and upper arms 60, elbows 70, wrists
// 30, upper legs 45, knees 60, feet 20, fingers and toes 15, face joints (jaw, eyes, tongue,
// lips...) 0; the root 0 (the body stays upright: the pose changes the shape, not the placement).
double PoseAngleLimitDeg(std::string_view joint_name);

// Local rotations of a random pose: each joint's rest rotation times a rotation about a uniform
// random axis by an angle uniform in [0, PoseAngleLimitDeg].
std::vector<Quat> RandomPose(const Skeleton& skeleton, TrainingRandom& random);

// A convex mix of shape targets: `count` of them (1 <= count <= max_targets, chosen uniformly),
// distinct, with weights uniform on the simplex (they sum to 1).
struct ShapeMix {
  std::vector<uint32_t> targets;
  std::vector<double> weights;
};
ShapeMix RandomShapeMix(uint32_t target_count, uint32_t max_targets, TrainingRandom& random);

}  // namespace mocap::body
