// SPDX-License-Identifier: MIT
// BVH -> .fbx with mocap's writer against BVH -> .glb with Assimp (import + export of the same
// scene: the nearest working peer, Assimp's own FBX export writing unreadable files). Input:
// shared/data/bvh/cmu_cgspeed/01_01.bvh (31 joints, 2751 frames at 120 fps). Everything in
// memory (Assimp's ExportToBlob, our WriteFbxBytes), so no file system time is measured.
#include <assimp/scene.h>
#include <benchmark/benchmark.h>

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "mocap/base/file_io.h"
#include "mocap/formats/bvh.h"
#include "mocap/formats/fbx.h"

namespace {

std::string SharedDir() {
  if (const char* env = std::getenv("MOCAP_SHARED_DIR"); env && *env) return env;
  return MOCAP_SHARED_DIR_DEFAULT;
}

const std::string& Input() {
  static const std::string bytes = [] {
    mocap::Diagnostics d;
    auto b = mocap::ReadFileBytes(SharedDir() + "/data/bvh/cmu_cgspeed/01_01.bvh", 1ull << 32, d);
    if (!b) std::fprintf(stderr, "%s", d.FormatAll().c_str());
    return b.value_or(std::string());
  }();
  return bytes;
}

std::optional<mocap::Motion> Parse(const std::string& bytes) {
  auto doc = mocap::formats::ParseBvh(bytes, "01_01.bvh", {});
  if (!doc.ok()) return std::nullopt;
  auto motion = mocap::formats::ToCanonical(*doc.value, "01_01.bvh");
  if (!motion.ok()) return std::nullopt;
  return std::move(*motion.value);
}

std::string WriteFbx(const mocap::Motion& m, bool ascii) {
  mocap::formats::FbxWriteOptions options;
  options.ascii = ascii;
  mocap::Diagnostics d;
  return mocap::formats::WriteFbxBytes(m.skeleton, std::span<const mocap::Clip>(&m.clip, 1), {}, options, d);
}

void SetCounters(benchmark::State& state, size_t out_bytes) {
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(Input().size()));
  state.counters["output_MB"] = static_cast<double>(out_bytes) / 1e6;
}

// Parse, canonical model, binary FBX 7400 (zlib arrays): what `mocap convert 01_01.bvh out.fbx` does.
void BM_Ours_BvhToFbx(benchmark::State& state) {
  if (Input().empty()) return state.SkipWithError("01_01.bvh missing");
  size_t out = 0;
  for (auto _ : state) {
    const auto motion = Parse(Input());
    const std::string fbx = WriteFbx(*motion, false);
    out = fbx.size();
    benchmark::DoNotOptimize(fbx.data());
  }
  SetCounters(state, out);
}
BENCHMARK(BM_Ours_BvhToFbx)->Unit(benchmark::kMillisecond);

// The writer alone (the motion parsed once), binary and ASCII.
void BM_Ours_WriteFbx(benchmark::State& state) {
  const auto motion = Parse(Input());
  if (!motion) return state.SkipWithError("01_01.bvh missing");
  size_t out = 0;
  for (auto _ : state) {
    const std::string fbx = WriteFbx(*motion, state.range(0) != 0);
    out = fbx.size();
    benchmark::DoNotOptimize(fbx.data());
  }
  SetCounters(state, out);
}
BENCHMARK(BM_Ours_WriteFbx)->Arg(0)->Arg(1)->ArgName("ascii")->Unit(benchmark::kMillisecond);

// Assimp: BVH import and GLB export of the same scene.
void BM_Assimp_BvhToGlb(benchmark::State& state) {
  if (Input().empty()) return state.SkipWithError("01_01.bvh missing");
  size_t out = 0;
  for (auto _ : state) {
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFileFromMemory(Input().data(), Input().size(), 0, "bvh");
    if (!scene) return state.SkipWithError(importer.GetErrorString());
    Assimp::Exporter exporter;
    const aiExportDataBlob* blob = exporter.ExportToBlob(scene, "glb2");
    if (!blob) return state.SkipWithError(exporter.GetErrorString());
    out = blob->size;
    benchmark::DoNotOptimize(blob->data);
  }
  SetCounters(state, out);
}
BENCHMARK(BM_Assimp_BvhToGlb)->Unit(benchmark::kMillisecond);

// Assimp's GLB export alone (the scene imported once).
void BM_Assimp_WriteGlb(benchmark::State& state) {
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFileFromMemory(Input().data(), Input().size(), 0, "bvh");
  if (!scene) return state.SkipWithError(importer.GetErrorString());
  size_t out = 0;
  for (auto _ : state) {
    Assimp::Exporter exporter;
    const aiExportDataBlob* blob = exporter.ExportToBlob(scene, "glb2");
    if (!blob) return state.SkipWithError(exporter.GetErrorString());
    out = blob->size;
    benchmark::DoNotOptimize(blob->data);
  }
  SetCounters(state, out);
}
BENCHMARK(BM_Assimp_WriteGlb)->Unit(benchmark::kMillisecond);

}  // namespace
