// SPDX-License-Identifier: MIT
// skin::SinCos on every SIMD target this machine runs: within 3 ulp of the C library, the
// C library itself beyond the polynomials' range, and each value independent of its place;
// skin::InverseSqrt the scalar expression's value bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "mocap/skin/simd_targets.h"
#include "mocap/skin/vector_math.h"

namespace mocap::skin {
namespace {

std::vector<std::string> Targets() {
  std::vector<std::string> names = {"scalar"};
  for (std::string_view t : AvailableSimdTargets()) names.emplace_back(t);
  return names;
}

struct RestoreTarget {
  ~RestoreTarget() { ForceSimdTarget(""); }
};

// Distance in ulp of `got` from `want`, measured in units of the larger magnitude's ulp (and
// at least the ulp of 2^-30, so that values near a zero of sin or cos, where the argument's own
// rounding dominates, are judged on an absolute scale).
double UlpError(double got, double want) {
  const double scale = std::max({std::abs(want), std::abs(got), std::ldexp(1.0, -30)});
  const double ulp = std::ldexp(1.0, std::ilogb(scale) - 52);
  return std::abs(got - want) / ulp;
}

TEST(VectorMath, SinCosIsWithinThreeUlpOfTheCLibraryOnEveryTarget) {
  RestoreTarget restore;
  std::mt19937_64 rng(7);
  std::vector<double> x;
  std::uniform_real_distribution<double> small(-7.0, 7.0), wide(-39000.0, 39000.0);
  for (int i = 0; i < 20000; ++i) x.push_back(i % 2 ? small(rng) : wide(rng));
  for (double v : {0.0, -0.0, 1e-300, -1e-300, M_PI / 2, M_PI, -M_PI, 2 * M_PI, 39000.0, -39000.0}) x.push_back(v);
  x.push_back(3.0);  // odd length: a tail below one vector
  for (const std::string& target : Targets()) {
    ASSERT_TRUE(ForceSimdTarget(target)) << target;
    std::vector<double> s(x.size()), c(x.size());
    SinCos(x, s.data(), c.data());
    double worst = 0.0;
    for (size_t i = 0; i < x.size(); ++i) {
      worst = std::max({worst, UlpError(s[i], std::sin(x[i])), UlpError(c[i], std::cos(x[i]))});
    }
    EXPECT_LE(worst, 3.0) << target;  // Highway documents 3; 2 measured on AVX-512/AVX2/SSE4
  }
}

// Past the polynomials' range and for non-finite input, the C library's values exactly; a huge
// lane does not change its neighbours.
TEST(VectorMath, SinCosBeyondTheRangeIsTheCLibrary) {
  RestoreTarget restore;
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> x = {1.0, 39000.5, -1e7, 2.0, 3e300, inf, -inf, std::nan(""), 0.5, -4e4, 5.0};
  for (const std::string& target : Targets()) {
    ASSERT_TRUE(ForceSimdTarget(target)) << target;
    std::vector<double> s(x.size()), c(x.size());
    SinCos(x, s.data(), c.data());
    for (size_t i = 0; i < x.size(); ++i) {
      if (std::abs(x[i]) <= 39000.0) {
        EXPECT_LE(UlpError(s[i], std::sin(x[i])), 3.0) << target << " " << x[i];
        continue;
      }
      if (std::isnan(std::sin(x[i]))) {
        EXPECT_TRUE(std::isnan(s[i]) && std::isnan(c[i])) << target << " " << x[i];
      } else {
        EXPECT_EQ(s[i], std::sin(x[i])) << target << " " << x[i];
        EXPECT_EQ(c[i], std::cos(x[i])) << target << " " << x[i];
      }
    }
  }
}

// A value's result is the same alone, in a tail or in a full vector at any lane: callers split
// arrays across threads and chunks.
TEST(VectorMath, SinCosOfAValueDoesNotDependOnItsPlace) {
  RestoreTarget restore;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-100.0, 100.0);
  std::vector<double> x(37);
  for (double& v : x) v = angle(rng);
  for (const std::string& target : Targets()) {
    ASSERT_TRUE(ForceSimdTarget(target)) << target;
    std::vector<double> s(x.size()), c(x.size());
    SinCos(x, s.data(), c.data());
    for (size_t offset = 0; offset < 9; ++offset) {
      const std::vector<double> part(x.begin() + static_cast<ptrdiff_t>(offset), x.end());
      std::vector<double> ps(part.size()), pc(part.size());
      SinCos(part, ps.data(), pc.data());
      for (size_t i = 0; i < part.size(); ++i) {
        ASSERT_EQ(ps[i], s[i + offset]) << target << " offset " << offset << " item " << i;
        ASSERT_EQ(pc[i], c[i + offset]) << target << " offset " << offset << " item " << i;
      }
    }
    double one_s = 0, one_c = 0;
    SinCos(std::span<const double>(&x[5], 1), &one_s, &one_c);
    EXPECT_EQ(one_s, s[5]) << target;
    EXPECT_EQ(one_c, c[5]) << target;
  }
}

// 1 / sqrt(x) bit for bit on every target, in place or not, at every length around a vector's
// (tails included), and for the edge values: 0 (inf), denormals, inf (0), negatives and NaN
// (NaN).
TEST(VectorMath, InverseSqrtIsTheScalarExpressionBitForBit) {
  RestoreTarget restore;
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> unit(0.25, 4.0);
  std::vector<double> x;
  for (int i = 0; i < 1000; ++i) x.push_back(i % 3 ? unit(rng) : std::ldexp(unit(rng), static_cast<int>(rng() % 2000) - 1000));
  const double inf = std::numeric_limits<double>::infinity();
  for (double v : {0.0, -0.0, 4.9e-324, 2.2e-308, 1.0, inf, -1.0, std::nan("")}) x.push_back(v);
  const auto same = [](double a, double b) { return std::isnan(a) ? std::isnan(b) : a == b && std::signbit(a) == std::signbit(b); };
  for (const std::string& target : Targets()) {
    ASSERT_TRUE(ForceSimdTarget(target)) << target;
    for (size_t length : {size_t{0}, size_t{1}, size_t{3}, size_t{7}, size_t{8}, size_t{9}, size_t{17}, x.size()}) {
      const std::span<const double> in(x.data() + x.size() - length, length);  // the edge values last
      std::vector<double> out(length, 123.0);
      InverseSqrt(in, out.data());
      std::vector<double> inplace(in.begin(), in.end());
      InverseSqrt(inplace, inplace.data());
      for (size_t i = 0; i < length; ++i) {
        const double want = 1.0 / std::sqrt(in[i]);
        ASSERT_TRUE(same(out[i], want)) << target << " length " << length << " x " << in[i] << ": " << out[i];
        ASSERT_TRUE(same(inplace[i], want)) << target << " in place, length " << length << " x " << in[i];
      }
    }
  }
}

}  // namespace
}  // namespace mocap::skin
