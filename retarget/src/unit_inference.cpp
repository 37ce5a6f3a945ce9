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

// The hips joint of a humanoid (hips, a head or neck, and on each side a leg down to the foot
// and an arm), else -1. Legs and arms need only one of their joints: characterizations of
// some rigs ("LeftHip", "LeftShoulder") leave the upper ones open.
int32_t HumanoidHips(const Skeleton& skeleton) {
  const Characterization c = Characterize(skeleton);
  if (!c.Has(Role::kHips) || !(c.Has(Role::kHead) || c.Has(Role::kNeck))) return -1;
  for (int side = 0; side < 2; ++side) {
    const int leg = static_cast<int>(Role::kLeftUpperLeg) + 4 * side;
    const int arm = static_cast<int>(Role::kLeftShoulder) + 4 * side;
    const bool has_leg = (c.Has(RoleAt(leg)) || c.Has(RoleAt(leg + 1))) && c.Has(RoleAt(leg + 2));
    const bool has_arm = c.Has(RoleAt(arm + 1)) || c.Has(RoleAt(arm + 2)) || c.Has(RoleAt(arm + 3));
    if (!has_leg || !has_arm) return -1;
  }
  return c[Role::kHips];
}

// Extent along each coordinate axis of the hips and everything below it (joint origins and
// end sites; a root far from the body, as in some exports, does not count) in pose `model`.
Vec3 BodyExtents(const Skeleton& s, int32_t hips, const std::vector<Mat4>& model) {
  std::vector<uint8_t> in_body(static_cast<size_t>(s.joint_count()), 0);
  for (int32_t j = 0; j < s.joint_count(); ++j) {
    const int32_t p = s.parents[static_cast<size_t>(j)];
    in_body[static_cast<size_t>(j)] = j == hips || (p >= 0 && in_body[static_cast<size_t>(p)]);
  }
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  for (const Vec3& p : PosePoints(s, model, in_body)) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return lo.allFinite() ? Vec3(hi - lo) : Vec3::Zero();
}

struct StandingPose {
  std::vector<Mat4> model;
  Vec3 extents;
};

// The taller of the rest pose and the first frame, along the up axis (a rest pose need not be
// standing: some exports keep bones along their own axes).
StandingPose TallerPose(const Motion& motion, int32_t hips, int up) {
  const Skeleton& s = motion.skeleton;
  StandingPose best;
  best.model = RestModelTransforms(s);
  best.extents = BodyExtents(s, hips, best.model);
  if (motion.clip.frame_count > 0 && motion.clip.joint_count == s.joint_count()) {
    std::vector<Transform> local;
    for (int32_t j = 0; j < s.joint_count(); ++j) local.push_back(motion.clip.Local(0, j));
    StandingPose first;
    first.model.resize(local.size());
    LocalToModelJob job{s.parents, local, first.model};
    job.Run();
    first.extents = BodyExtents(s, hips, first.model);
    if (first.extents[up] > best.extents[up]) best = std::move(first);
  }
  return best;
}

// A humanoid stands: head (or neck) above the hips and the feet below them, both within 45
// degrees of the vertical `up` (a quadruped characterized as a humanoid fails this). `signed_up`:
// the up direction's sign is known (declared or given axes).
bool Upright(const Skeleton& s, const StandingPose& pose, const Vec3& up, bool signed_up) {
  const Characterization c = Characterize(s);
  const auto at = [&](int32_t j) { return Vec3(pose.model[static_cast<size_t>(j)].topRightCorner<3, 1>()); };
  const Vec3 hips = at(c[Role::kHips]);
  const Vec3 head = at(c.Has(Role::kHead) ? c[Role::kHead] : c[Role::kNeck]);
  const auto vertical = [&](const Vec3& d, double sign) {
    const double n = d.norm();
    if (!(n > 0)) return false;
    const double cosine = up.dot(d) / n;
    return signed_up ? sign * cosine > std::sqrt(0.5) : std::abs(cosine) > std::sqrt(0.5);
  };
  const Vec3 to_head = head - hips;
  if (!vertical(to_head, 1.0)) return false;
  for (Role foot : {Role::kLeftFoot, Role::kRightFoot}) {
    const Vec3 to_foot = at(c[foot]) - hips;
    if (!vertical(to_foot, -1.0) || to_foot.dot(to_head) > 0) return false;
  }
  return true;
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

std::optional<UnitGuess> InferHumanoidUnit(const Motion& motion, std::string& why_not) {
  const Skeleton& s = motion.skeleton;
  const int32_t hips = HumanoidHips(s);
  if (hips < 0) {
    why_not = "the skeleton is not recognised as a humanoid (hips, head or neck, two legs and two arms), so its "
              "height says nothing about its unit; give the unit (--units m|cm|mm|in|ft|NUMBER)";
    return std::nullopt;
  }
  UnitGuess guess;
  const int up = static_cast<int>(s.coords.axes.up) / 2;
  const StandingPose pose = TallerPose(motion, hips, up);
  const Vec3& extents = pose.extents;
  guess.height_units = extents[up];
  int longest = 0;
  extents.maxCoeff(&longest);
  if (longest != up && extents[longest] > 1.5 * extents[up]) {
    guess.axis_hint = std::string("the body is ") + Number(extents[longest] / std::max(extents[up], 1e-300)) +
                      " times longer along " + "xyz"[longest] + " than along the up axis " +
                      AxisName(s.coords.axes.up) + ": if the file is " + "xyz"[longest] + "-up, pass --up " +
                      "xyz"[longest];
    // Axes nobody declared are only assumed: the body's length is its height then.
    if (s.coords.axes_origin == Origin::kUnknown) {
      guess.height_units = extents[longest];
      guess.axis_hint += " (its length along " + std::string(1, "xyz"[longest]) + " was taken as its height)";
    }
  }
  const bool axes_known = s.coords.axes_origin != Origin::kUnknown;
  Vec3 vertical = AxisVector(s.coords.axes.up);
  if (!axes_known && guess.height_units != extents[up]) vertical = Vec3::Unit(longest);
  if (!Upright(s, pose, vertical, axes_known && guess.height_units == extents[up])) {
    why_not = "the skeleton has humanoid joint names but does not stand (head above hips above feet along the up "
              "axis), so its height says nothing about its unit; give the unit (--units m|cm|mm|in|ft|NUMBER)";
    return std::nullopt;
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
