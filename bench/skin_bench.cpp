// SPDX-License-Identifier: MIT
// LBS and DQS on a 100k-vertex mesh with 4 influences (positions + normals), 1 and 2 threads;
// also on a 2M-vertex mesh whose streams do not fit in any cache, beside the machine's streaming
// bandwidth for the same bytes (BM_StreamBandwidth).
// Counters: vertices/s and bytes moved/s. Bytes per vertex: read 12 (position) + 12 (normal)
// + 8 (4 x uint16 joints) + 16 (4 x float weights), write 12 + 12 = 72 B (positions only: 48 B).
// Bytes/s is reported in decimal GB (1e9) to compare with bandwidth figures. The working set
// (7.2 MB) is larger than L2 but stays in the last-level cache; the 2M-vertex one (144 MB) does not.
// backend:0 runs what kAuto picks (the CPU's best SIMD target: avx3, avx2 or sse4), backend:1 the
// scalar kernels; simd:1 pins the second-best target. For stable figures on a shared machine:
//   scripts/bench_best.py build/bench/mocap_bench_skin --repetitions 10
#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "mocap/skin/simd_targets.h"
#include "mocap/skin/skinning_jobs.h"
#include "mocap/skin/skinning_palette.h"

namespace {

using namespace mocap;
using namespace mocap::skin;

struct BenchMesh {
  static constexpr int kJoints = 64;
  size_t vertices;
  std::vector<float> positions, normals, out_p, out_n;
  std::vector<uint16_t> joints;
  std::vector<float> weights;
  SkinningPalette palette;
  explicit BenchMesh(size_t vertex_count) : vertices(vertex_count) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-1, 1);
    for (size_t v = 0; v < vertices; ++v) {
      const Eigen::Vector3d n = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
      for (int c = 0; c < 3; ++c) {
        positions.push_back(static_cast<float>(u(rng)));
        normals.push_back(static_cast<float>(n[c]));
      }
      // Neighbouring joints, as on a real mesh; weights sorted, summing to 1.
      const uint16_t j0 = static_cast<uint16_t>(v * kJoints / vertices);
      const float w[4] = {0.55f, 0.25f, 0.15f, 0.05f};
      for (int i = 0; i < 4; ++i) {
        joints.push_back(static_cast<uint16_t>((j0 + i) % kJoints));
        weights.push_back(w[i]);
      }
    }
    out_p.resize(positions.size());
    out_n.resize(normals.size());
    SkinBinding b;
    std::vector<Mat4> model;
    for (int j = 0; j < kJoints; ++j) {
      b.joints.push_back(j);
      b.inverse_bind.push_back(Mat4::Identity());
      Mat4 m = Mat4::Identity();
      m.topLeftCorner<3, 3>() = Quat(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
      m.topRightCorner<3, 1>() = Vec3(u(rng), u(rng), u(rng));
      model.push_back(m);
    }
    BuildSkinningPalette(b, Mat4::Identity(), model, PaletteOptions{}, palette);
  }
};

// 100k vertices (7.2 MB: in the last-level cache) and 2M (144 MB: streamed from DRAM).
BenchMesh& Mesh(int64_t vertices) {
  static BenchMesh small(100'000);
  if (vertices == 100'000) return small;
  static BenchMesh large(2'000'000);
  return large;
}

void SetCounters(benchmark::State& state, const BenchMesh& mesh, bool normals) {
  const double v = static_cast<double>(mesh.vertices) * static_cast<double>(state.iterations());
  state.counters["Mvert/s"] = benchmark::Counter(v / 1e6, benchmark::Counter::kIsRate);
  state.counters["bytes/s"] = benchmark::Counter(v * (normals ? 72.0 : 48.0), benchmark::Counter::kIsRate,
                                                 benchmark::Counter::OneK::kIs1000);
}

// The mesh's streams and influences with the benchmark's threads, normals and backend.
SkinningStreams Streams(benchmark::State& state, BenchMesh& m, bool normals) {
  SkinningStreams streams;
  streams.in_positions = m.positions;
  streams.out_positions = m.out_p;
  if (normals) {
    streams.in_normals = m.normals;
    streams.out_normals = m.out_n;
  }
  streams.thread_count = static_cast<int>(state.range(0));
  streams.backend = static_cast<SkinningBackend>(state.range(2));
  return streams;
}

// Runs with the SIMD target state.range(4) pins: 0 = the CPU's best (what kAuto picks), 1 = the
// next one (avx2 on an AVX-512 CPU). The label names the kernels that ran.
template <class Job>
void RunJob(benchmark::State& state, const Job& job, BenchMesh& m, bool normals) {
  const std::vector<std::string_view> targets = AvailableSimdTargets();
  const size_t target = static_cast<size_t>(state.range(4));
  if (target > 0 && target >= targets.size()) {
    state.SkipWithError("this CPU has no such SIMD target");
    return;
  }
  if (target > 0) ForceSimdTarget(targets[target]);
  state.SetLabel(std::string(job.backend == SkinningBackend::kScalar ? "scalar" : ActiveSkinningKernels()));
  for (auto _ : state) {
    job.Run();
    benchmark::DoNotOptimize(m.out_p.data());
    benchmark::ClobberMemory();
  }
  if (target > 0) ForceSimdTarget("");
  SetCounters(state, m, normals);
}

void BM_Lbs(benchmark::State& state) {
  BenchMesh& m = Mesh(state.range(3));
  const bool normals = state.range(1) != 0;
  RunJob(state, LinearSkinningJob{Streams(state, m, normals), {4, m.joints, m.weights}, m.palette.matrices}, m, normals);
}

void BM_Dqs(benchmark::State& state) {
  BenchMesh& m = Mesh(state.range(3));
  const bool normals = state.range(1) != 0;
  RunJob(state, DualQuatSkinningJob{Streams(state, m, normals), {4, m.joints, m.weights}, m.palette.dual_quats, {}},
         m, normals);
}

// Args: threads, normals, backend (0 = auto: the CPU's best SIMD kernels, 1 = scalar), vertices,
// simd (see RunJob; the second-best target runs single-threaded on 100k vertices only). The
// 2M-vertex mesh runs the auto backend with normals only.
constexpr int64_t kAuto = static_cast<int64_t>(SkinningBackend::kAuto);
constexpr int64_t kScalar = static_cast<int64_t>(SkinningBackend::kScalar);
void Args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"threads", "normals", "backend", "vertices", "simd"});
  for (int64_t threads : {1, 2}) {
    for (int64_t normals : {0, 1}) {
      for (int64_t backend : {kAuto, kScalar}) b->Args({threads, normals, backend, 100'000, 0});
      if (threads == 1) b->Args({threads, normals, kAuto, 100'000, 1});
    }
    b->Args({threads, 1, kAuto, 2'000'000, 0});
  }
}
BENCHMARK(BM_Lbs)->Apply(Args)->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Dqs)->Apply(Args)->UseRealTime()->Unit(benchmark::kMicrosecond);

// The machine's streaming bandwidth for the 2M-vertex LBS job's traffic, to read skinning's
// bytes/s against in the same run: per vertex the 48 bytes LBS with normals reads (position,
// normal, 4 joints, 4 weights) and the 24 it writes, here one pass that adds two input floats
// into one output float (the same 2:1 of reads to writes over buffers of the same sizes), split
// between state.range(0) threads as the job's vertex ranges are. bytes/s counts 72 B a vertex
// like SetCounters, so BM_Lbs/threads:2/normals:1/backend:0/vertices:2000000 over
// BM_StreamBandwidth/threads:2 is the share of the machine's bandwidth skinning gets.
void AddHalves(const float* __restrict a, const float* __restrict b, float* __restrict out, size_t n) {
  for (size_t i = 0; i < n; ++i) out[i] = a[i] + b[i];
}

void BM_StreamBandwidth(benchmark::State& state) {
  constexpr size_t kVertices = 2'000'000;
  static std::vector<float> in(kVertices * 12, 1.f), out(kVertices * 6);
  const auto threads = static_cast<size_t>(state.range(0));
  const size_t n = out.size();
  for (auto _ : state) {
    std::vector<std::thread> pool;
    for (size_t t = 0; t < threads; ++t) {
      pool.emplace_back([t, threads, n] {
        const size_t begin = n * t / threads, end = n * (t + 1) / threads;
        AddHalves(in.data() + begin, in.data() + n + begin, out.data() + begin, end - begin);
      });
    }
    for (std::thread& thread : pool) thread.join();
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  const double v = static_cast<double>(kVertices) * static_cast<double>(state.iterations());
  state.counters["bytes/s"] = benchmark::Counter(v * 72.0, benchmark::Counter::kIsRate, benchmark::Counter::OneK::kIs1000);
}
BENCHMARK(BM_StreamBandwidth)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace
