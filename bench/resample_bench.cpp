// SPDX-License-Identifier: MIT
// Resampling throughput in output joint-frames per second, single thread, on CMU 01_01.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "mocap/formats/motion_io.h"
#include "mocap/skeleton/resample.h"

namespace {

const mocap::Motion& Source() {
  static const mocap::Motion motion = [] {
    const char* env = std::getenv("MOCAP_SHARED_DIR");
    const std::string shared = env && *env ? env : MOCAP_SHARED_DIR_DEFAULT;
    auto loaded = mocap::formats::LoadMotion(shared + "/data/bvh/cmu_cgspeed/01_01.bvh", {});
    if (!loaded.ok()) std::abort();
    return loaded.value->motion;
  }();
  return motion;
}

void Run(benchmark::State& state, const mocap::FrameRate& rate, mocap::ResampleOptions options) {
  const mocap::Clip& clip = Source().clip;
  int64_t joint_frames = 0;
  for (auto _ : state) {
    mocap::Clip out = mocap::ResampleClip(clip, rate, options);
    benchmark::DoNotOptimize(out.rotations.data());
    joint_frames += out.frame_count * out.joint_count;
  }
  state.counters["joint_frames_per_s"] = benchmark::Counter(static_cast<double>(joint_frames), benchmark::Counter::kIsRate);
}

void BM_Down120To30Filtered(benchmark::State& s) { Run(s, mocap::FrameRate::Rational(30, 1), {}); }
void BM_Down120To30NoFilter(benchmark::State& s) { Run(s, mocap::FrameRate::Rational(30, 1), {.filter = false}); }
void BM_To24000Over1001Slerp(benchmark::State& s) { Run(s, mocap::FrameRate::Rational(24000, 1001), {.filter = false}); }
void BM_Up120To240Slerp(benchmark::State& s) { Run(s, mocap::FrameRate::Rational(240, 1), {}); }
void BM_Up120To240Cubic(benchmark::State& s) {
  Run(s, mocap::FrameRate::Rational(240, 1), {.rotation = mocap::RotationInterp::kCubic, .translation = mocap::TranslationInterp::kCubic});
}

}  // namespace

BENCHMARK(BM_Down120To30Filtered)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Down120To30NoFilter)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_To24000Over1001Slerp)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Up120To240Slerp)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Up120To240Cubic)->Unit(benchmark::kMillisecond);
