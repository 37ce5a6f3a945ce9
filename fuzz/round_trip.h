// SPDX-License-Identifier: MIT
// Round-trip checks of the fuzz targets: a motion read, written and read again must be the
// motion first read (same joints, parents, frames; local values within the format's precision).
// A mismatch aborts with what differs, which libFuzzer reports as a crash with its input.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "mocap/base/diagnostics.h"
#include "mocap/skeleton/clip.h"

namespace mocap::fuzz {

// relative: the bound on |a - b| / (|a| + 1) for lengths and scales; radians: the bound on the
// angle between two rotations.
struct RoundTripTolerance {
  double relative = 1e-9;
  double radians = 1e-9;
};

[[noreturn]] inline void RoundTripFailure(const char* format_name, const char* what, long long frame, long long joint,
                                          double error) {
  std::fprintf(stderr, "%s round trip differs: %s (frame %lld, joint %lld, error %.17g)\n", format_name, what, frame,
               joint, error);
  std::abort();
}

// The rotation angle between two unit quaternions, accurate for tiny angles too (acos of the dot
// product is not: one ulp below 1 already reads as 3e-8 rad).
inline double AngleBetween(const Quat& a, const Quat& b) {
  const Eigen::Vector4d p = a.normalized().coeffs();
  Eigen::Vector4d q = b.normalized().coeffs();
  if (p.dot(q) < 0) q = -q;
  return 4.0 * std::atan2((p - q).norm(), (p + q).norm());
}

inline double RelativeError(const Vec3& a, const Vec3& b) {
  return (a - b).cwiseAbs().cwiseQuotient(a.cwiseAbs() + Vec3::Ones()).maxCoeff();
}

// True when a conversion reported that it approximated or dropped something: then the round
// trip is allowed to differ (the loss is the reported one).
inline bool ReportedLoss(const Diagnostics& d) {
  for (const Diagnostic& item : d.items()) {
    if (item.code == DiagCode::kLossy) return true;
  }
  return false;
}

inline void ExpectSameMotion(const char* format_name, const Skeleton& sa, const Clip& a, const Skeleton& sb,
                             const Clip& b, RoundTripTolerance tolerance) {
  if (sa.joint_count() != sb.joint_count()) RoundTripFailure(format_name, "joint count", -1, -1, 0);
  for (int32_t j = 0; j < sa.joint_count(); ++j) {
    const size_t k = static_cast<size_t>(j);
    if (sa.names[k] != sb.names[k]) RoundTripFailure(format_name, "joint name", -1, j, 0);
    if (sa.parents[k] != sb.parents[k]) RoundTripFailure(format_name, "parent", -1, j, 0);
    const double t = RelativeError(sa.rest_local[k].translation, sb.rest_local[k].translation);
    if (!(t <= tolerance.relative)) RoundTripFailure(format_name, "rest translation", -1, j, t);
    const double r = AngleBetween(sa.rest_local[k].rotation, sb.rest_local[k].rotation);
    if (!(r <= tolerance.radians)) RoundTripFailure(format_name, "rest rotation", -1, j, r);
  }
  if (a.frame_count != b.frame_count) RoundTripFailure(format_name, "frame count", a.frame_count, b.frame_count, 0);
  for (int64_t f = 0; f < a.frame_count; ++f) {
    for (int32_t j = 0; j < a.joint_count; ++j) {
      const Transform ta = a.Local(f, j), tb = b.Local(f, j);
      const double t = RelativeError(ta.translation, tb.translation);
      if (!(t <= tolerance.relative)) RoundTripFailure(format_name, "translation", f, j, t);
      const double s = RelativeError(ta.scale, tb.scale);
      if (!(s <= tolerance.relative)) RoundTripFailure(format_name, "scale", f, j, s);
      const double r = AngleBetween(ta.rotation, tb.rotation);
      if (!(r <= tolerance.radians)) RoundTripFailure(format_name, "rotation", f, j, r);
    }
  }
}

}  // namespace mocap::fuzz
