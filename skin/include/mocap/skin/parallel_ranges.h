// SPDX-License-Identifier: MIT
// The skinning jobs' work splitter for other libraries (body models evaluate many frames with
// it): TBB when the build has it (MOCAP_HAVE_TBB, one arena per thread count), else std::thread.
#pragma once

#include <cstddef>
#include <functional>

namespace mocap::skin {

// The thread count a request means: `requested` when > 0, else the cores this process may run
// on (its CPU affinity, as taskset or a container's cpuset sets it; at least 1).
int ResolveThreadCount(int requested);

// Calls f(begin, end) over disjoint ranges covering [0, n) on up to `threads` workers (0 = every
// core; never more than the cores ResolveThreadCount(0) counts), splitting no range of `grain` items or fewer; on the calling thread alone for one worker
// or n <= grain. Returns when every range is done; f must be safe to call concurrently.
void ParallelRanges(size_t n, int threads, size_t grain, const std::function<void(size_t, size_t)>& f);

}  // namespace mocap::skin
