// SPDX-License-Identifier: MIT
// DetectKeyGrid: the uniform grid behind float32 key times, with its derived tolerance.
#include <gtest/gtest.h>

#include <cmath>

#include "mocap/skeleton/frame_rate.h"

namespace mocap {
namespace {

std::vector<double> Float32Times(int count, double step, double start = 0) {
  std::vector<double> out;
  for (int k = 0; k < count; ++k) out.push_back(static_cast<float>(start + k * step));
  return out;
}

TEST(DetectKeyGrid, FindsARoundedBvhFrameTimeThatIsNotARate) {
  const std::vector<double> times = Float32Times(2752, 0.0083333);
  const auto grid = DetectKeyGrid(times, 0x1p-24);
  ASSERT_TRUE(grid.has_value());
  // The step comes from the first and last keys, each within half an ulp (2^-24 T) of exact.
  EXPECT_NEAR(grid->step_s, 0.0083333, 2 * 0x1p-24 * times.back() / 2751);
  EXPECT_EQ(grid->start_s, 0.0);
  EXPECT_EQ(grid->origin_s, 0.0);
  EXPECT_FALSE(grid->rate.is_rational()) << grid->rate.ToString();  // k / 120 misses the late keys
  EXPECT_DOUBLE_EQ(grid->tolerance_s, 4 * 0x1p-24 * times.back());
  // The estimated grid reproduces every key within the tolerance.
  for (size_t k = 0; k < times.size(); ++k) {
    EXPECT_LE(std::abs(times[k] - static_cast<double>(k) * grid->step_s), grid->tolerance_s) << k;
  }
}

TEST(DetectKeyGrid, RationalRatesAndSubgrids) {
  // Two tracks on one 30 fps grid from 0.5 s, the second on every third key only.
  std::vector<double> times = Float32Times(90, 1.0 / 30, 0.5);
  for (int k = 0; k < 90; k += 3) times.push_back(static_cast<float>(0.5 + k / 30.0));
  const auto grid = DetectKeyGrid(times, 0x1p-24);
  ASSERT_TRUE(grid.has_value());
  EXPECT_EQ(grid->rate.ToString(), "30");
  EXPECT_EQ(grid->start_s, static_cast<double>(0.5f));
  EXPECT_EQ(grid->origin_s, 0.0);  // 0.5 s is grid time 15
  const auto film = DetectKeyGrid(Float32Times(500, 1001.0 / 24000), 0x1p-24);
  ASSERT_TRUE(film.has_value());
  EXPECT_EQ(film->rate.ToString(), "24000/1001");
}

TEST(DetectKeyGrid, OffsetStartKeepsItsOrigin) {
  const auto grid = DetectKeyGrid(Float32Times(40, 0.04, 0.01), 0x1p-24);
  ASSERT_TRUE(grid.has_value());
  EXPECT_EQ(grid->rate.ToString(), "25");
  EXPECT_NEAR(grid->origin_s, 0.01, 1e-8);
}

TEST(DetectKeyGrid, NoGridNoAnswer) {
  EXPECT_FALSE(DetectKeyGrid({0.0, 0.1, 0.2, 0.3137, 0.4}, 0x1p-24).has_value());
  EXPECT_FALSE(DetectKeyGrid({0.5}, 0x1p-24).has_value());
  EXPECT_FALSE(DetectKeyGrid({0.5, 0.5}, 0x1p-24).has_value());
  EXPECT_FALSE(DetectKeyGrid({0.0, NAN, 0.1, 0.2}, 0x1p-24).has_value());
  EXPECT_FALSE(DetectKeyGrid({0.0, 0.1, INFINITY}, 0x1p-24).has_value());
  // One key (at 16.7 s, where an ulp is 2^-19) off by 10 ulps: beyond float32 rounding.
  std::vector<double> times = Float32Times(2752, 0.0083333);
  times[2000] += 10 * 0x1p-24 * 32;
  EXPECT_FALSE(DetectKeyGrid(times, 0x1p-24).has_value());
}

}  // namespace
}  // namespace mocap
