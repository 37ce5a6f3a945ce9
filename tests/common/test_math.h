// SPDX-License-Identifier: MIT
// Named tolerances and comparison helpers shared by the tests.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "mocap/skeleton/conventions.h"

namespace mocap::test {

// Double-precision FK over ~200 joints accumulates ~1e-13 relative error; 1e-9 leaves margin.
inline constexpr double kExactRel = 1e-9;
// Rotations compared by geodesic angle: float64 round trips stay far below this.
inline constexpr double kAngleTolRad = 1e-9;

// q and -q are the same rotation.
inline ::testing::AssertionResult QuatNear(const Quat& a, const Quat& b, double tol) {
  const double d = std::min((a.coeffs() - b.coeffs()).norm(), (a.coeffs() + b.coeffs()).norm());
  if (d <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "quaternions differ by " << d << " > " << tol;
}

// Running error statistics that print avg and max on failure.
struct ErrorStats {
  size_t count = 0;
  double sum = 0, max = 0;
  std::string max_at;
  void Add(double e, const std::string& where = {}) {
    if (!std::isfinite(e)) e = std::numeric_limits<double>::infinity();
    ++count;
    sum += e;
    if (e > max || count == 1) {
      max = e;
      max_at = where;
    }
  }
  double mean() const { return count ? sum / static_cast<double>(count) : 0; }
  std::string Summary() const {
    return "n=" + std::to_string(count) + " mean=" + std::to_string(mean()) + " max=" + std::to_string(max) +
           (max_at.empty() ? "" : " at " + max_at);
  }
};

}  // namespace mocap::test
