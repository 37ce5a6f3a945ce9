// SPDX-License-Identifier: MIT
#include "mocap/retarget/foot_contacts.h"

#include <algorithm>
#include <cmath>

#include "pose_fk.h"

namespace mocap::retarget {

std::vector<Vec3> JointTrajectory(const Skeleton& skeleton, const Clip& clip, int32_t joint) {
  std::vector<Vec3> out(static_cast<size_t>(clip.frame_count));
  internal::WorldPose pose;
  for (int64_t f = 0; f < clip.frame_count; ++f) {
    internal::ComputeWorldPose(skeleton, &clip, f, pose);
    out[static_cast<size_t>(f)] = pose.position[static_cast<size_t>(joint)];
  }
  return out;
}

namespace {

double HorizontalSpeed(std::span<const Vec3> p, size_t f, double frame_time_s) {
  const size_t n = p.size();
  if (n < 2 || frame_time_s <= 0) return 0;
  const size_t a = f == 0 ? 0 : f - 1, b = std::min(f + 1, n - 1);
  Vec3 d = p[b] - p[a];
  d.y() = 0;
  return d.norm() / (static_cast<double>(b - a) * frame_time_s);
}

}  // namespace

std::vector<uint8_t> DetectContacts(std::span<const Vec3> positions, double frame_time_s, double leg_length,
                                    const ContactOptions& options) {
  const size_t n = positions.size();
  std::vector<uint8_t> c(n, 0);
  if (n == 0 || !(leg_length > 0)) return c;
  double lowest = positions[0].y();
  for (const Vec3& p : positions) lowest = std::min(lowest, p.y());
  for (size_t f = 0; f < n; ++f) {
    const bool low = positions[f].y() - lowest < options.height_ratio * leg_length;
    const bool slow = HorizontalSpeed(positions, f, frame_time_s) < options.speed_ratio * leg_length;
    c[f] = low && slow;
  }
  // Close short gaps, then drop short runs.
  auto runs = [&](uint8_t value, auto fn) {
    size_t f = 0;
    while (f < n) {
      if (c[f] != value) {
        ++f;
        continue;
      }
      size_t e = f;
      while (e < n && c[e] == value) ++e;
      fn(f, e);
      f = e;
    }
  };
  runs(0, [&](size_t a, size_t b) {
    if (a > 0 && b < n && static_cast<int>(b - a) <= options.fill_frames) std::fill(c.begin() + static_cast<std::ptrdiff_t>(a), c.begin() + static_cast<std::ptrdiff_t>(b), 1);
  });
  runs(1, [&](size_t a, size_t b) {
    if (static_cast<int>(b - a) < options.min_frames) std::fill(c.begin() + static_cast<std::ptrdiff_t>(a), c.begin() + static_cast<std::ptrdiff_t>(b), 0);
  });
  return c;
}

double FootSkating(std::span<const Vec3> positions, std::span<const uint8_t> contacts, double frame_time_s,
                   double leg_length) {
  double sum = 0;
  int64_t count = 0;
  const size_t n = std::min(positions.size(), contacts.size());
  for (size_t f = 0; f + 1 < n; ++f) {
    if (!contacts[f] || !contacts[f + 1]) continue;
    Vec3 d = positions[f + 1] - positions[f];
    d.y() = 0;
    sum += d.norm() / frame_time_s;
    ++count;
  }
  if (count == 0 || !(leg_length > 0)) return 0;
  return sum / static_cast<double>(count) / leg_length;
}

namespace {

double AngleBetween(const Vec3& u, const Vec3& v) {
  return std::atan2(u.cross(v).norm(), u.dot(v));
}

}  // namespace

TwoBoneIkResult SolveTwoBoneIk(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& goal, const Vec3& pole) {
  TwoBoneIkResult out;
  const double l_ab = (b - a).norm(), l_bc = (c - b).norm();
  const double eps = 1e-6 * (l_ab + l_bc);
  if (l_ab <= eps || l_bc <= eps) {
    out.reached = false;
    return out;
  }
  double l_at = (goal - a).norm();
  const double lo = std::abs(l_ab - l_bc) + eps, hi = l_ab + l_bc - eps;
  if (l_at < lo || l_at > hi) out.reached = false;
  l_at = std::clamp(l_at, lo, hi);
  const Vec3 ac = c - a, ab = b - a, ba = a - b, bc = c - b;
  const double ac_ab_0 = AngleBetween(ac, ab), ba_bc_0 = AngleBetween(ba, bc);
  const double ac_ab_1 = std::acos(std::clamp((l_bc * l_bc - l_ab * l_ab - l_at * l_at) / (-2 * l_ab * l_at), -1.0, 1.0));
  const double ba_bc_1 = std::acos(std::clamp((l_at * l_at - l_ab * l_ab - l_bc * l_bc) / (-2 * l_ab * l_bc), -1.0, 1.0));
  Vec3 axis = ac.cross(ab);
  if (axis.norm() < 1e-3 * ac.norm() * ab.norm()) axis = ac.cross(pole);  // straight chain: bend towards pole
  if (axis.norm() < 1e-12) axis = ac.unitOrthogonal();
  axis.normalize();
  const Quat r0(Eigen::AngleAxisd(ac_ab_1 - ac_ab_0, axis));
  const Quat r1(Eigen::AngleAxisd(ba_bc_1 - ba_bc_0, axis));
  const Vec3 c1 = a + r0 * (ab + r1 * bc);
  const Quat r2 = Quat::FromTwoVectors(c1 - a, goal - a);
  out.root_delta = (r2 * r0).normalized();
  out.mid_delta = (r2 * r0 * r1).normalized();
  return out;
}

}  // namespace mocap::retarget
