// SPDX-License-Identifier: MIT
#include "mocap/body/training_set.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace mocap::body {

uint64_t TrainingRandom::Next() {
  uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double TrainingRandom::Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

double TrainingRandom::Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

uint64_t TrainingRandom::Below(uint64_t n) {
  const uint64_t limit = UINT64_MAX - UINT64_MAX % n;  // a multiple of n: no bias below it
  uint64_t x = Next();
  while (x >= limit) x = Next();
  return x % n;
}

Vec3 TrainingRandom::UnitVector() {
  // Uniform on the sphere: z uniform in [-1, 1], the azimuth uniform (Archimedes).
  const double z = Uniform(-1.0, 1.0);
  const double phi = Uniform(0.0, 2.0 * std::numbers::pi);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return Vec3(r * std::cos(phi), r * std::sin(phi), z);
}

double PoseAngleLimitDeg(std::string_view name) {
  const std::string n(name);
  const auto has = [&](const char* word) { return n.find(word) != std::string::npos; };
  // Face, eyes and the root first: their names contain no body word below.
  if (n == "root" || has("jaw") || has("eye") || has("tongue") || has("oris") || has("oculi") || has("levator") ||
      has("risorius") || has("temporalis") || has("orbicularis") || has("special") || has("breast")) {
    return 0;
  }
  if (has("finger") || has("metacarpal") || has("toe")) return 15;
  if (has("spine") || has("neck") || has("pelvis")) return 15;
  if (has("head")) return 20;
  if (has("clavicle")) return 10;
  if (has("shoulder") || has("upperarm")) return 60;
  if (has("lowerarm")) return 70;
  if (has("wrist") || has("hand")) return 30;
  if (has("upperleg")) return 45;
  if (has("lowerleg")) return 60;
  if (has("foot")) return 20;
  return 0;  // unknown joints stay at rest
}

std::vector<Quat> RandomPose(const Skeleton& skeleton, TrainingRandom& random) {
  std::vector<Quat> local(static_cast<size_t>(skeleton.joint_count()));
  for (size_t j = 0; j < local.size(); ++j) {
    const double limit = PoseAngleLimitDeg(skeleton.names[j]) * std::numbers::pi / 180.0;
    // Both numbers are drawn for every joint, so that a changed limit leaves the other joints'.
    const Vec3 axis = random.UnitVector();
    const double angle = random.Uniform(0.0, limit);
    local[j] = (skeleton.rest_local[j].rotation * Quat(Eigen::AngleAxisd(angle, axis))).normalized();
  }
  return local;
}

ShapeMix RandomShapeMix(uint32_t target_count, uint32_t max_targets, TrainingRandom& random) {
  ShapeMix mix;
  if (target_count == 0 || max_targets == 0) return mix;
  const uint32_t count = 1 + static_cast<uint32_t>(random.Below(std::min(target_count, max_targets)));
  std::vector<uint32_t> pool(target_count);
  for (uint32_t i = 0; i < target_count; ++i) pool[i] = i;
  for (uint32_t i = 0; i < count; ++i) {  // a partial Fisher-Yates shuffle
    std::swap(pool[i], pool[i + random.Below(target_count - i)]);
    mix.targets.push_back(pool[i]);
  }
  // Uniform on the simplex: the gaps between sorted uniforms in [0, 1].
  std::vector<double> cuts = {0.0, 1.0};
  for (uint32_t i = 1; i < count; ++i) cuts.push_back(random.Uniform());
  std::sort(cuts.begin(), cuts.end());
  for (uint32_t i = 0; i < count; ++i) mix.weights.push_back(cuts[i + 1] - cuts[i]);
  return mix;
}

}  // namespace mocap::body
