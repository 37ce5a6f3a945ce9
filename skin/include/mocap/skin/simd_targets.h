// SPDX-License-Identifier: MIT
// The instruction sets the SIMD skinning kernels are built for (one Highway source compiled per
// target, chosen at run time), and a way to pin one of them so tests can check each against the
// scalar kernels on a single machine.
#pragma once

#include <string_view>
#include <vector>

namespace mocap::skin {

// The targets this build has and this CPU runs, best first: some of "avx3" (AVX-512 F/BW/DQ/VL,
// 16 vertices per step), "avx2" (AVX2 + FMA, 8), "sse4" (4). Empty on other CPUs and
// architectures, where kAuto runs the scalar kernels.
std::vector<std::string_view> AvailableSimdTargets();

// Makes kAuto run the kernels of `target` (one of AvailableSimdTargets(), or "scalar" for the
// scalar kernels) from now on, in every thread; an empty name restores the CPU's best. Returns
// false, changing nothing, for a name this machine cannot run. For tests and benchmarks: not
// to be called while jobs run.
bool ForceSimdTarget(std::string_view target);

}  // namespace mocap::skin
