// SPDX-License-Identifier: MIT
// The public work splitter: every index is visited exactly once, whatever the thread count.
#include <gtest/gtest.h>

#include <atomic>
#include <vector>

#include "mocap/skin/parallel_ranges.h"

namespace mocap::skin {
namespace {

TEST(ParallelRanges, VisitsEveryIndexOnce) {
  for (int threads : {1, 2, 3}) {
    for (size_t n : {size_t{0}, size_t{1}, size_t{7}, size_t{1000}}) {
      std::vector<std::atomic<int>> visits(n);
      ParallelRanges(n, threads, 3, [&](size_t begin, size_t end) {
        EXPECT_LE(begin, end);
        for (size_t i = begin; i < end; ++i) visits[i].fetch_add(1);
      });
      for (size_t i = 0; i < n; ++i) EXPECT_EQ(visits[i].load(), 1) << "index " << i << " of " << n << ", threads " << threads;
    }
  }
}

TEST(ParallelRanges, ResolvesZeroToTheHardware) {
  EXPECT_EQ(ResolveThreadCount(3), 3);
  EXPECT_GE(ResolveThreadCount(0), 1);
}

}  // namespace
}  // namespace mocap::skin
