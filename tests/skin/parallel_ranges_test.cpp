// SPDX-License-Identifier: MIT
// The public work splitter: every index is visited exactly once, whatever the thread count.
#include <gtest/gtest.h>

#if defined(__linux__)
#include <sched.h>
#endif

#include <atomic>
#include <string>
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

#if defined(__linux__)
// Every core means the cores the process may run on: one under `taskset -c N`, where TBB would
// otherwise warn on stderr of workers it cannot have. Explicit counts are kept.
TEST(ParallelRanges, EveryCoreMeansTheCoresOfTheAffinityMask) {
  cpu_set_t saved;
  ASSERT_EQ(::sched_getaffinity(0, sizeof saved, &saved), 0);
  int first = -1;
  for (int c = 0; c < CPU_SETSIZE && first < 0; ++c) {
    if (CPU_ISSET(c, &saved)) first = c;
  }
  ASSERT_GE(first, 0);
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(first, &one);
  ASSERT_EQ(::sched_setaffinity(0, sizeof one, &one), 0);
  const int resolved = ResolveThreadCount(0);
  std::vector<std::atomic<int>> visits(1000);
  ::testing::internal::CaptureStderr();
  ParallelRanges(visits.size(), 4, 3, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) visits[i].fetch_add(1);
  });
  const std::string warnings = ::testing::internal::GetCapturedStderr();
  ASSERT_EQ(::sched_setaffinity(0, sizeof saved, &saved), 0);
  EXPECT_EQ(resolved, 1);
  EXPECT_EQ(ResolveThreadCount(4), 4);
  EXPECT_EQ(warnings, "");
  for (size_t i = 0; i < visits.size(); ++i) EXPECT_EQ(visits[i].load(), 1) << i;
  EXPECT_EQ(ResolveThreadCount(0), CPU_COUNT(&saved));
}
#endif

}  // namespace
}  // namespace mocap::skin
