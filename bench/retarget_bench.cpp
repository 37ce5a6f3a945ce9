// SPDX-License-Identifier: MIT
// Retargeting throughput: CMU 01_01 (cgspeed BVH, 2752 frames, 31 joints) onto the MakeHuman
// default skeleton (163 joints), with and without foot locking. Reports frames per second.
// Inputs come from MOCAP_SHARED_DIR (or the build-time default); the benchmark is skipped when
// they are missing.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <optional>
#include <string>

#include "mocap/formats/makehuman.h"
#include "mocap/formats/motion_io.h"
#include "mocap/retarget/joint_map.h"
#include "mocap/retarget/retarget_job.h"

namespace {

std::string RetargetSharedDir() {
  if (const char* env = std::getenv("MOCAP_SHARED_DIR"); env && *env) return env;
  return MOCAP_SHARED_DIR_DEFAULT;
}

struct RetargetFixture {
  mocap::Motion source;
  mocap::Skeleton target;
  bool ok = false;
};

const RetargetFixture& Fixture() {
  static const RetargetFixture fixture = [] {
    RetargetFixture f;
    const std::string data = RetargetSharedDir() + "/data";
    auto src = mocap::formats::LoadMotion(data + "/bvh/cmu_cgspeed/01_01.bvh", mocap::formats::LoadOptions{});
    auto body = mocap::formats::LoadMakeHuman(mocap::formats::MakeHumanFolderPaths(data + "/body_models/makehuman"),
                                              mocap::formats::MakeHumanOptions{});
    if (src.value && body.value) {
      f.source = std::move(src.value->motion);
      f.target = std::move(body.value->skeleton);
      f.ok = true;
    }
    return f;
  }();
  return fixture;
}

void BM_RetargetCmuToMakeHuman(benchmark::State& state) {
  const RetargetFixture& f = Fixture();
  if (!f.ok) {
    state.SkipWithError("needs shared data (01_01.bvh, MakeHuman body)");
    return;
  }
  const mocap::retarget::JointMap map = mocap::retarget::BuildJointMap(f.source.skeleton, f.target);
  const mocap::retarget::Retargeter retargeter(f.source.skeleton, f.target, map);
  mocap::retarget::RetargetOptions options;
  options.feet = state.range(0) ? mocap::retarget::FeetMode::kLock : mocap::retarget::FeetMode::kNone;
  for (auto _ : state) {
    mocap::retarget::RetargetResult r = retargeter.Run(f.source.clip, options);
    benchmark::DoNotOptimize(r.clip.rotations.data());
  }
  const double frames = static_cast<double>(f.source.clip.frame_count);
  state.counters["fps"] = benchmark::Counter(frames, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(state.range(0) ? "feet=lock" : "feet=none");
}
BENCHMARK(BM_RetargetCmuToMakeHuman)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
