// SPDX-License-Identifier: MIT
#include "mocap/base/cores.h"

#include <thread>

#if defined(__linux__)
#include <sched.h>
#endif

namespace mocap {

int UsableCores() {
#if defined(__linux__)
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(0, sizeof set, &set) == 0) {  // fails past 1024 CPUs: the count below
    if (const int n = CPU_COUNT(&set); n > 0) return n;
  }
#endif
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

}  // namespace mocap
