// SPDX-License-Identifier: MIT
#include "mocap/skin/parallel_ranges.h"

#include "parallel.h"

namespace mocap::skin {

int ResolveThreadCount(int requested) { return internal::ResolveThreads(requested); }

void ParallelRanges(size_t n, int threads, size_t grain, const std::function<void(size_t, size_t)>& f) {
  internal::ParallelRanges(n, threads, grain, f);
}

}  // namespace mocap::skin
