// SPDX-License-Identifier: MIT
// BVH -> .fbx with mocap's writer against BVH -> .glb with Assimp (import + export of the same
// scene: the nearest working peer, Assimp's own FBX export writing unreadable files). Inputs
// (the `input` argument): 0 = shared/data/bvh/cmu_cgspeed/01_01.bvh (31 joints, 2752 frames at
// 120 fps, 2 MB); 1 = the 56 MB file bench/make_large_bvh.py writes (01_01's rows x 27), read
// from $MOCAP_BENCH_LARGE_BVH. Everything in memory (Assimp's ExportToBlob, our WriteFbxBytes),
// so no file system time is measured; `whole` = 1 times parse + write, 0 the writer alone (the
// scene parsed once). Blender's FBX export of the same files: bench/fbx_peers.sh.
#include <assimp/scene.h>
#include <benchmark/benchmark.h>

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>

#include "mocap/base/file_io.h"
#include "mocap/formats/bvh.h"
#include "mocap/formats/fbx.h"

namespace {

std::string SharedDir() {
  if (const char* env = std::getenv("MOCAP_SHARED_DIR"); env && *env) return env;
  return MOCAP_SHARED_DIR_DEFAULT;
}

std::string InputPath(int64_t which) {
  if (which == 0) return SharedDir() + "/data/bvh/cmu_cgspeed/01_01.bvh";
  const char* large = std::getenv("MOCAP_BENCH_LARGE_BVH");
  return large ? large : "";
}

// The bytes of input `which`, read once; empty when it is missing (the error printed once).
const std::string& Input(int64_t which) {
  static std::string bytes[2];
  static bool read[2] = {false, false};
  if (!read[which]) {
    read[which] = true;
    mocap::Diagnostics d;
    const std::string path = InputPath(which);
    if (path.empty()) {
      std::fprintf(stderr, "set MOCAP_BENCH_LARGE_BVH to the file bench/make_large_bvh.py writes\n");
    } else if (auto b = mocap::ReadFileBytes(path, 1ull << 32, d)) {
      bytes[which] = std::move(*b);
    } else {
      std::fprintf(stderr, "%s", d.FormatAll().c_str());
    }
  }
  return bytes[which];
}

std::optional<mocap::Motion> Parse(const std::string& bytes) {
  auto doc = mocap::formats::ParseBvh(bytes, "input.bvh", {});
  if (!doc.ok()) return std::nullopt;
  auto motion = mocap::formats::ToCanonical(*doc.value, "input.bvh");
  if (!motion.ok()) return std::nullopt;
  return std::move(*motion.value);
}

std::string WriteFbx(const mocap::Motion& m, bool ascii) {
  mocap::formats::FbxWriteOptions options;
  options.ascii = ascii;
  mocap::Diagnostics d;
  return mocap::formats::WriteFbxBytes(m.skeleton, std::span<const mocap::Clip>(&m.clip, 1), {}, options, d);
}

const aiScene* ImportWithAssimp(Assimp::Importer& importer, const std::string& bytes) {
  return importer.ReadFileFromMemory(bytes.data(), bytes.size(), 0, "bvh");
}

size_t ExportGlb(const aiScene* scene) {
  Assimp::Exporter exporter;
  const aiExportDataBlob* blob = exporter.ExportToBlob(scene, "glb2");
  if (!blob) return 0;
  benchmark::DoNotOptimize(blob->data);
  return blob->size;
}

void SetCounters(benchmark::State& state, size_t in_bytes, size_t out_bytes) {
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(in_bytes));
  state.counters["output_MB"] = static_cast<double>(out_bytes) / 1e6;
}

// Ours: parse, canonical model, binary FBX 7400 (zlib arrays) -- what `mocap convert IN.bvh
// OUT.fbx` does -- or (whole = 0) the writer alone, binary or ASCII.
void BM_Ours_Fbx(benchmark::State& state) {
  const std::string& input = Input(state.range(0));
  const bool whole = state.range(1) != 0, ascii = state.range(2) != 0;
  std::optional<mocap::Motion> parsed = input.empty() || whole ? std::nullopt : Parse(input);
  if (input.empty() || (!whole && !parsed)) return state.SkipWithError("input missing or unreadable");
  size_t out = 0;
  for (auto _ : state) {
    if (whole) parsed = Parse(input);
    const std::string fbx = WriteFbx(*parsed, ascii);
    out = fbx.size();
    benchmark::DoNotOptimize(fbx.data());
  }
  SetCounters(state, input.size(), out);
}
BENCHMARK(BM_Ours_Fbx)
    ->ArgNames({"input", "whole", "ascii"})
    ->Args({0, 1, 0})
    ->Args({0, 0, 0})
    ->Args({0, 0, 1})
    ->Args({1, 1, 0})
    ->Args({1, 0, 0})
    ->Unit(benchmark::kMillisecond);

// Assimp: BVH import + GLB export of the same scene, or (whole = 0) the export alone.
void BM_Assimp_Glb(benchmark::State& state) {
  const std::string& input = Input(state.range(0));
  const bool whole = state.range(1) != 0;
  if (input.empty()) return state.SkipWithError("input missing");
  auto importer = std::make_unique<Assimp::Importer>();
  const aiScene* scene = whole ? nullptr : ImportWithAssimp(*importer, input);
  if (!whole && !scene) return state.SkipWithError(importer->GetErrorString());
  size_t out = 0;
  for (auto _ : state) {
    if (whole) {
      importer = std::make_unique<Assimp::Importer>();
      scene = ImportWithAssimp(*importer, input);
      if (!scene) return state.SkipWithError(importer->GetErrorString());
    }
    out = ExportGlb(scene);
    if (out == 0) return state.SkipWithError("Assimp's glb2 export failed");
  }
  SetCounters(state, input.size(), out);
}
BENCHMARK(BM_Assimp_Glb)
    ->ArgNames({"input", "whole"})
    ->Args({0, 1})
    ->Args({0, 0})
    ->Args({1, 1})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond);

}  // namespace
