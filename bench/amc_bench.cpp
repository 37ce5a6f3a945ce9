// SPDX-License-Identifier: MIT
// AMC parse throughput (CMU 01_01.amc with 01.asf) next to the BVH parse of the same take
// (cgspeed 01_01.bvh), both in MB/s of input text ("bytes_per_second" counter).
// Inputs come from MOCAP_SHARED_DIR or the build-time default.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <optional>
#include <string>

#include "mocap/formats/asf_amc.h"
#include "mocap/formats/bvh.h"
#include "mocap/formats/motion_io.h"

namespace {

std::string AmcBenchShared() {
  if (const char* env = std::getenv("MOCAP_SHARED_DIR"); env && *env) return env;
  return MOCAP_SHARED_DIR_DEFAULT;
}

struct AmcBenchInput {
  std::string asf, amc, bvh;
  std::optional<mocap::formats::AsfDocument> skeleton;
};

const AmcBenchInput& Input() {
  static const AmcBenchInput input = [] {
    AmcBenchInput in;
    mocap::Diagnostics d;
    const std::string data = AmcBenchShared() + "/data/";
    in.asf = mocap::ReadFileBytes(data + "asf_amc/cmu/01.asf", 1ull << 32, d).value_or("");
    in.amc = mocap::ReadFileBytes(data + "asf_amc/cmu/01_01.amc", 1ull << 32, d).value_or("");
    in.bvh = mocap::ReadFileBytes(data + "bvh/cmu_cgspeed/01_01.bvh", 1ull << 32, d).value_or("");
    auto parsed = mocap::formats::ParseAsf(in.asf, "01.asf", {});
    if (parsed.ok()) in.skeleton = std::move(parsed.value);
    return in;
  }();
  return input;
}

// AMC text -> AmcDocument (the skeleton parsed once, outside the loop).
void BM_AmcParse0101(benchmark::State& state) {
  const AmcBenchInput& in = Input();
  if (in.amc.empty() || !in.skeleton) {
    state.SkipWithError("input missing (set MOCAP_SHARED_DIR)");
    return;
  }
  for (auto _ : state) {
    auto r = mocap::formats::ParseAmc(in.amc, "01_01.amc", *in.skeleton, {});
    benchmark::DoNotOptimize(r.value);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(in.amc.size()));
}

// ASF + AMC text -> canonical Motion (what LoadMotion does, without file I/O).
void BM_AmcParseAndCanonical0101(benchmark::State& state) {
  const AmcBenchInput& in = Input();
  if (in.amc.empty() || in.asf.empty()) {
    state.SkipWithError("input missing (set MOCAP_SHARED_DIR)");
    return;
  }
  for (auto _ : state) {
    auto asf = mocap::formats::ParseAsf(in.asf, "01.asf", {});
    auto amc = mocap::formats::ParseAmc(in.amc, "01_01.amc", *asf.value, {});
    auto m = mocap::formats::ToCanonical(*asf.value, &*amc.value, mocap::FrameRate::Rational(120, 1));
    benchmark::DoNotOptimize(m.value);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(in.amc.size() + in.asf.size()));
}

// The same take as BVH text -> BvhDocument.
void BM_AmcTakeAsBvhParse0101(benchmark::State& state) {
  const AmcBenchInput& in = Input();
  if (in.bvh.empty()) {
    state.SkipWithError("input missing (set MOCAP_SHARED_DIR)");
    return;
  }
  for (auto _ : state) {
    auto r = mocap::formats::ParseBvh(in.bvh, "01_01.bvh", {});
    benchmark::DoNotOptimize(r.value);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(in.bvh.size()));
}

BENCHMARK(BM_AmcParse0101)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AmcParseAndCanonical0101)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AmcTakeAsBvhParse0101)->Unit(benchmark::kMillisecond);

}  // namespace
