// SPDX-License-Identifier: MIT
// Splits [0, n) into ranges for up to `threads` workers (TBB when available, else std::thread).
#pragma once

#include <algorithm>
#include <cstddef>
#include <thread>
#include <vector>

#include "mocap/base/cores.h"

#ifdef MOCAP_HAVE_TBB
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <memory>
#include <mutex>
#endif

namespace mocap::skin::internal {

#ifdef MOCAP_HAVE_TBB
// One arena per thread count, created on first use and kept (arena creation is not free).
inline tbb::task_arena& ArenaFor(int threads) {
  static std::mutex mutex;
  static std::vector<std::unique_ptr<tbb::task_arena>> arenas;
  std::lock_guard<std::mutex> lock(mutex);
  if (arenas.size() <= static_cast<size_t>(threads)) arenas.resize(static_cast<size_t>(threads) + 1);
  auto& slot = arenas[static_cast<size_t>(threads)];
  if (!slot) slot = std::make_unique<tbb::task_arena>(threads);
  return *slot;
}
#endif

using mocap::UsableCores;

inline int ResolveThreads(int requested) { return requested > 0 ? requested : UsableCores(); }

// Calls f(begin, end) over disjoint ranges covering [0, n), on no more workers than the cores
// the process may run on: TBB warns on stderr when asked for workers it may not have (under
// taskset -c 0, say), and the ranges' results do not depend on the count.
template <class F>
void ParallelRanges(size_t n, int requested_threads, size_t grain, const F& f) {
  const int cores = UsableCores();
  const int threads = std::min(requested_threads > 0 ? requested_threads : cores, cores);
  grain = std::max<size_t>(grain, 1);
  if (threads <= 1 || n <= grain) {
    f(size_t{0}, n);
    return;
  }
#ifdef MOCAP_HAVE_TBB
  ArenaFor(threads).execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, grain),
                      [&](const tbb::blocked_range<size_t>& r) { f(r.begin(), r.end()); });
  });
#else
  const size_t chunks = std::min<size_t>(static_cast<size_t>(threads), (n + grain - 1) / grain);
  const size_t per = (n + chunks - 1) / chunks;
  std::vector<std::thread> workers;
  workers.reserve(chunks - 1);
  for (size_t c = 1; c < chunks; ++c) {
    const size_t b = c * per, e = std::min(n, b + per);
    if (b < e) workers.emplace_back([&f, b, e] { f(b, e); });
  }
  f(0, std::min(n, per));
  for (auto& w : workers) w.join();
#endif
}

}  // namespace mocap::skin::internal
