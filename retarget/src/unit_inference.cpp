// SPDX-License-Identifier: MIT
#include "mocap/retarget/unit_inference.h"

#include <cmath>

#include "mocap/retarget/joint_map.h"
#include "mocap/skeleton/coordinate_system.h"
#include "mocap/skeleton/local_to_model_job.h"

namespace mocap::retarget {
namespace {

struct Candidate {
  const char* name;
  double meters_per_unit;
};
constexpr Candidate kCandidates[] = {
    {"m", 1.0}, {"dm", 0.1}, {"cm", 0.01}, {"mm", 0.001}, {"in", 0.0254}, {"ft", 0.3048},
    {"CMU ASF unit (1/0.45 in)", 0.0254 / 0.45},
};
constexpr double kTypicalHeightM = 1.6;
constexpr double kMinHeightM = 0.9, kMaxHeightM = 2.6;

bool IsHumanoid(const Skeleton& skeleton) {
  const Characterization c = Characterize(skeleton);
  if (!c.Has(Role::kHips) || !(c.Has(Role::kHead) || c.Has(Role::kNeck))) return false;
  for (Role r : {Role::kLeftUpperLeg, Role::kLeftLowerLeg, Role::kLeftFoot, Role::kRightUpperLeg, Role::kRightLowerLeg,
                 Role::kRightFoot, Role::kLeftUpperArm, Role::kRightUpperArm}) {
    if (!c.Has(r)) return false;
  }
  return true;
}

// The rest pose's extent along each coordinate axis.
Vec3 RestExtents(const Skeleton& s) {
  const std::vector<Mat4> rest = RestModelTransforms(s);
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  auto add = [&](const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  for (const Mat4& m : rest) add(m.topRightCorner<3, 1>());
  for (const EndSite& e : s.end_sites) {
    const Mat4& m = rest[static_cast<size_t>(e.parent)];
    add(m.topLeftCorner<3, 3>() * e.offset + m.topRightCorner<3, 1>());
  }
  return lo.allFinite() ? Vec3(hi - lo) : Vec3::Zero();
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

std::optional<UnitGuess> InferHumanoidUnit(const Motion& motion, std::string& why_not) {
  const Skeleton& s = motion.skeleton;
  if (!IsHumanoid(s)) {
    why_not = "the skeleton is not recognised as a humanoid (hips, head or neck, two legs and two arms), so its "
              "height says nothing about its unit; give the unit (--units m|cm|mm|in|ft|NUMBER)";
    return std::nullopt;
  }
  UnitGuess guess;
  const Vec3 extents = RestExtents(s);
  const int up = static_cast<int>(s.coords.axes.up) / 2;
  guess.height_units = extents[up];
  int longest = 0;
  extents.maxCoeff(&longest);
  if (longest != up && extents[longest] > 1.5 * extents[up]) {
    guess.axis_hint = std::string("the rest pose is ") + Number(extents[longest] / std::max(extents[up], 1e-300)) +
                      " times longer along " + "xyz"[longest] + " than along the up axis " +
                      AxisName(s.coords.axes.up) + ": if the file is " + "xyz"[longest] + "-up, pass --up " +
                      "xyz"[longest];
  }
  if (!(guess.height_units > 0) || !std::isfinite(guess.height_units)) {
    why_not = "the rest pose has no height along the up axis " + std::string(AxisName(s.coords.axes.up));
    return std::nullopt;
  }
  double best = INFINITY;
  for (const Candidate& c : kCandidates) {
    const double score = std::abs(std::log(guess.height_units * c.meters_per_unit / kTypicalHeightM));
    if (score < best) {
      best = score;
      guess.meters_per_unit = c.meters_per_unit;
      guess.unit_name = c.name;
    }
  }
  guess.height_m = guess.height_units * guess.meters_per_unit;
  if (guess.height_m < kMinHeightM || guess.height_m > kMaxHeightM) {
    why_not = "a humanoid " + Number(guess.height_units) + " units tall fits no unit (the nearest, " + guess.unit_name +
              ", gives " + Number(guess.height_m) + " m); give the unit (--units)";
    if (!guess.axis_hint.empty()) why_not += "; " + guess.axis_hint;
    return std::nullopt;
  }
  return guess;
}

}  // namespace mocap::retarget
