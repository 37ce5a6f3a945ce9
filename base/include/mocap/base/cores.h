// SPDX-License-Identifier: MIT
// How many cores this process may use.
#pragma once

namespace mocap {

// The cores this process may run on: its CPU affinity where the system tells it (taskset, a
// container's cpuset), else the hardware's count; at least 1. Asked each time: the mask can
// change while the process runs.
int UsableCores();

}  // namespace mocap
