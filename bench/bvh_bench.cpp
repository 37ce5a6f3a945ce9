// SPDX-License-Identifier: MIT
// BVH parse throughput against Assimp's BVH importer on the same bytes, plus peak heap use.
// Input: shared/data/bvh/cmu_cgspeed/01_01.bvh (MOCAP_SHARED_DIR or the build-time default) and
// a 4x longer version made from it in memory (motion rows repeated, Frames updated).
// Peak heap is measured by counting live bytes in the global operator new/delete.
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <new>
#include <string>
#include <vector>

#include "mocap/formats/bvh.h"
#include "mocap/formats/motion_io.h"

namespace {
std::atomic<int64_t> g_live_bytes{0};
std::atomic<int64_t> g_peak_bytes{0};

void* CountedAlloc(size_t n) {
  void* p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  const int64_t live = g_live_bytes.fetch_add(static_cast<int64_t>(malloc_usable_size(p))) + static_cast<int64_t>(malloc_usable_size(p));
  int64_t peak = g_peak_bytes.load(std::memory_order_relaxed);
  while (live > peak && !g_peak_bytes.compare_exchange_weak(peak, live)) {
  }
  return p;
}
void CountedFree(void* p) {
  if (!p) return;
  g_live_bytes.fetch_sub(static_cast<int64_t>(malloc_usable_size(p)));
  std::free(p);
}
}  // namespace

void* operator new(size_t n) { return CountedAlloc(n); }
void* operator new[](size_t n) { return CountedAlloc(n); }
void operator delete(void* p) noexcept { CountedFree(p); }
void operator delete[](void* p) noexcept { CountedFree(p); }
void operator delete(void* p, size_t) noexcept { CountedFree(p); }
void operator delete[](void* p, size_t) noexcept { CountedFree(p); }

namespace {

using mocap::formats::BvhDocument;
using mocap::formats::ParseBvh;

std::string SharedDir() {
  if (const char* env = std::getenv("MOCAP_SHARED_DIR"); env && *env) return env;
  return MOCAP_SHARED_DIR_DEFAULT;
}

const std::string& Input(int variant) {
  static const std::string original = [] {
    mocap::Diagnostics d;
    auto bytes = mocap::ReadFileBytes(SharedDir() + "/data/bvh/cmu_cgspeed/01_01.bvh", 1ull << 32, d);
    if (!bytes) std::fprintf(stderr, "%s", d.FormatAll().c_str());
    return bytes.value_or(std::string());
  }();
  static const std::string longer = [] {
    // Header up to the end of the Frame Time line, then the motion rows four times.
    const size_t frames_at = original.find("Frames:");
    const size_t time_at = original.find("Frame Time:", frames_at == std::string::npos ? 0 : frames_at);
    if (frames_at == std::string::npos || time_at == std::string::npos) return std::string();
    const size_t rows_at = original.find('\n', time_at) + 1;
    std::string rows = original.substr(rows_at);
    if (!rows.empty() && rows.back() != '\n') rows += '\n';
    const auto doc = ParseBvh(original, "01_01.bvh", {});
    const int64_t frames = doc.value ? doc.value->frame_count : 0;
    std::string out = original.substr(0, frames_at) + "Frames: " + std::to_string(frames * 4) + "\n" +
                      original.substr(time_at, rows_at - time_at);
    for (int i = 0; i < 4; ++i) out += rows;
    return out;
  }();
  return variant == 0 ? original : longer;
}

struct PeakScope {
  int64_t base = g_live_bytes.load();
  PeakScope() { g_peak_bytes.store(base); }
  double PeakMiB() const { return static_cast<double>(g_peak_bytes.load() - base) / (1024.0 * 1024.0); }
};

void Counters(benchmark::State& state, const std::string& text, double peak_mib) {
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(text.size()));
  const double file_mib = static_cast<double>(text.size()) / (1024.0 * 1024.0);
  state.counters["file_MiB"] = file_mib;
  state.counters["peak_heap_MiB"] = peak_mib;
  state.counters["budget_MiB"] = 2 * file_mib + 16;
}

// Times `run` on the input of state.range(0) (false from `run`: the benchmark fails with
// `error`), then measures the peak memory of one more run.
template <typename Run>
void TimeInput(benchmark::State& state, const char* error, Run run) {
  const std::string& text = Input(static_cast<int>(state.range(0)));
  if (text.empty()) {
    state.SkipWithError("input missing (set MOCAP_SHARED_DIR)");
    return;
  }
  for (auto _ : state) {
    if (!run(text)) state.SkipWithError(error);
  }
  PeakScope scope;
  run(text);
  Counters(state, text, scope.PeakMiB());
}

// Second argument: worker threads (0: every core), for the rows and the canonical conversion.
mocap::formats::BvhParseOptions ParseOptions(const benchmark::State& state) {
  mocap::formats::BvhParseOptions options;
  options.threads = static_cast<int>(state.range(1));
  return options;
}

void BM_BvhParseDocument(benchmark::State& state) {
  TimeInput(state, "parse failed", [&](const std::string& text) {
    auto result = ParseBvh(text, "01_01.bvh", ParseOptions(state));
    benchmark::DoNotOptimize(result);
    return result.ok();
  });
}

void BM_BvhParseAndCanonical(benchmark::State& state) {
  TimeInput(state, "parse failed", [&](const std::string& text) {
    auto result = ParseBvh(text, "01_01.bvh", ParseOptions(state));
    if (!result.ok()) return false;
    auto motion = mocap::formats::ToCanonical(*result.value, "01_01.bvh", mocap::formats::ClipFrames::kAll,
                                              static_cast<int>(state.range(1)));
    benchmark::DoNotOptimize(motion);
    return motion.ok();
  });
}

void BM_AssimpBvhImport(benchmark::State& state) {
  TimeInput(state, "assimp import failed", [](const std::string& text) {
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFileFromMemory(text.data(), text.size(), 0, "bvh");
    benchmark::DoNotOptimize(scene);
    return scene != nullptr && scene->mNumAnimations > 0;
  });
}

// Parse + canonical against Assimp's import, paired: each iteration imports with Assimp once and
// then runs ours for about as long, so both see the same machine. On a shared VM whose speed moves
// by 2x from one minute to the next, the ratios of separately timed benchmarks move with it; the
// median over the pairs of Assimp's time over ours does not. Counters: `ratio` (that median),
// `ours_ms` and `assimp_ms` (medians per run).
void BM_PairedParseAndCanonical(benchmark::State& state) {
  const std::string& text = Input(static_cast<int>(state.range(0)));
  if (text.empty()) {
    state.SkipWithError("input missing (set MOCAP_SHARED_DIR)");
    return;
  }
  using Clock = std::chrono::steady_clock;
  const auto ms = [](Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
  const mocap::formats::BvhParseOptions options = ParseOptions(state);
  const auto ours = [&] {
    auto result = ParseBvh(text, "01_01.bvh", options);
    if (!result.ok()) return false;
    auto motion = mocap::formats::ToCanonical(*result.value, "01_01.bvh", mocap::formats::ClipFrames::kAll, options.threads);
    benchmark::DoNotOptimize(motion);
    return motion.ok();
  };
  std::vector<double> ratios, ours_ms, assimp_ms;
  for (auto _ : state) {
    const Clock::time_point a0 = Clock::now();
    {
      Assimp::Importer importer;
      const aiScene* scene = importer.ReadFileFromMemory(text.data(), text.size(), 0, "bvh");
      benchmark::DoNotOptimize(scene);
      if (!scene || scene->mNumAnimations == 0) state.SkipWithError("assimp import failed");
    }
    const double assimp = ms(Clock::now() - a0);
    int runs = 0;
    const Clock::time_point o0 = Clock::now();
    do {
      if (!ours()) state.SkipWithError("parse failed");
      ++runs;
    } while (ms(Clock::now() - o0) < assimp);
    const double mine = ms(Clock::now() - o0) / runs;
    ratios.push_back(assimp / mine);
    ours_ms.push_back(mine);
    assimp_ms.push_back(assimp);
  }
  const auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  state.counters["ratio"] = median(ratios);
  state.counters["ours_ms"] = median(ours_ms);
  state.counters["assimp_ms"] = median(assimp_ms);
}

BENCHMARK(BM_BvhParseDocument)->ArgsProduct({{0, 1}, {1, 0}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BvhParseAndCanonical)->ArgsProduct({{0, 1}, {1, 0}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AssimpBvhImport)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_PairedParseAndCanonical)->ArgsProduct({{0, 1}, {1, 0}})->Unit(benchmark::kMillisecond)->MinTime(3.0);

// Console output plus, at the end, Assimp time / our time for each input and thread count (wall
// time: with several threads the CPU time counted is the calling thread's alone).
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      if (run.iterations > 0 && !run.error_occurred) {
        times_[run.benchmark_name()] = run.GetAdjustedRealTime();
        if (const auto r = run.counters.find("ratio"); r != run.counters.end()) paired_[run.benchmark_name()] = r->second;
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    for (const char* arg : {"0", "1"}) {
      const auto assimp = times_.find(std::string("BM_AssimpBvhImport/") + arg + "/min_time:1.000");
      if (assimp == times_.end()) continue;
      for (const char* ours : {"BM_BvhParseDocument/", "BM_BvhParseAndCanonical/"}) {
        for (const char* threads : {"/1", "/0"}) {
          const std::string name = std::string(ours) + arg + threads;
          const auto it = times_.find(name);
          if (it == times_.end() || !(it->second > 0)) continue;
          std::printf("ratio assimp/%s (%s, %s): %.1fx real time\n", name.c_str(), arg[0] == '0' ? "01_01.bvh" : "01_01.bvh x4",
                      threads[1] == '1' ? "one thread" : "every core", assimp->second / it->second);
        }
      }
    }
    for (const auto& [name, ratio] : paired_) {
      const bool longer = name.find("Canonical/1/") != std::string::npos;
      const bool one = name.find("/1/min_time") != std::string::npos;
      std::printf("paired ratio assimp/parse + canonical (%s, %s): %.1fx (median of pairs)\n",
                  longer ? "01_01.bvh x4" : "01_01.bvh", one ? "one thread" : "every core", ratio);
    }
  }

 private:
  std::map<std::string, double> times_;
  std::map<std::string, double> paired_;
};

}  // namespace

int main(int argc, char** argv) {
  // Warm heap by default: freed blocks stay in the process instead of going back to the kernel,
  // so every iteration (ours and Assimp's alike) does not pay first-touch page faults again,
  // which dominate in a VM. MOCAP_BENCH_COLD_HEAP=1 keeps glibc's defaults.
  if (const char* cold = std::getenv("MOCAP_BENCH_COLD_HEAP"); !cold || std::string(cold) != "1") {
    mallopt(M_MMAP_THRESHOLD, 1 << 30);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
