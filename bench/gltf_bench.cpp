// SPDX-License-Identifier: MIT
// glTF read/write throughput (Fox, CesiumMan) and BVH -> .glb conversion of
// bvh/cmu_cgspeed/01_01.bvh by mocapkit vs Assimp (import BVH + export glb2), in the same run.
#include <benchmark/benchmark.h>

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "mocap/formats/gltf.h"
#include "mocap/formats/motion_io.h"

namespace {

namespace fs = std::filesystem;
using namespace mocap;
using namespace mocap::formats;

fs::path Shared(const std::string& relative) {
  const char* env = std::getenv("MOCAP_SHARED_DIR");
  return fs::path(env && *env ? env : MOCAP_SHARED_DIR_DEFAULT) / "data" / relative;
}

void GltfRead(benchmark::State& state, const char* relative) {
  const fs::path path = Shared(relative);
  if (!fs::exists(path)) {
    state.SkipWithError("shared data missing");
    return;
  }
  const auto size = static_cast<int64_t>(fs::file_size(path));
  for (auto _ : state) {
    auto r = ReadGltfFile(path.string(), GltfReadOptions{});
    if (!r.ok()) state.SkipWithError("read failed");
    benchmark::DoNotOptimize(r);
  }
  state.SetBytesProcessed(state.iterations() * size);
}

void GltfWrite(benchmark::State& state, const char* relative) {
  const fs::path path = Shared(relative);
  auto asset = ReadGltfFile(path.string(), GltfReadOptions{});
  if (!asset.ok()) {
    state.SkipWithError("read failed");
    return;
  }
  GltfCanonicalOptions options;
  options.sample_rate = FrameRate::Rational(30, 1);
  auto canonical = ToCanonical(*asset.value, options);
  if (!canonical.ok()) {
    state.SkipWithError("canonical failed");
    return;
  }
  std::vector<skin::SkinnedMesh> meshes;
  for (const auto& sp : canonical.value->skinned) meshes.push_back(sp.skinned);
  int64_t bytes = 0;
  for (auto _ : state) {
    Diagnostics d;
    const std::string glb = WriteGlbBytes(canonical.value->skeleton, canonical.value->clips, meshes, GltfWriteOptions{}, d);
    bytes += static_cast<int64_t>(glb.size());
    benchmark::DoNotOptimize(glb);
  }
  state.SetBytesProcessed(bytes);
}

const char* const kBvh = "bvh/cmu_cgspeed/01_01.bvh";

void BvhToGlbMocapkit(benchmark::State& state) {
  const fs::path path = Shared(kBvh);
  const fs::path out = fs::temp_directory_path() / "mocap_bench_01_01.glb";
  for (auto _ : state) {
    auto loaded = LoadMotion(path.string(), LoadOptions{});
    if (!loaded.ok()) {
      state.SkipWithError("BVH read failed");
      return;
    }
    const Diagnostics d = SaveMotion(out.string(), loaded.value->motion, SaveOptions{});
    if (d.HasErrors()) state.SkipWithError("glb write failed");
  }
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(fs::file_size(path)));
  state.counters["glb_bytes"] = static_cast<double>(fs::file_size(out));
  fs::remove(out);
}

void BvhToGlbAssimp(benchmark::State& state) {
  const fs::path path = Shared(kBvh);
  const fs::path out = fs::temp_directory_path() / "mocap_bench_01_01_assimp.glb";
  for (auto _ : state) {
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFile(path.string(), aiProcess_ValidateDataStructure);
    if (!scene) {
      state.SkipWithError("assimp BVH import failed");
      return;
    }
    Assimp::Exporter exporter;
    if (exporter.Export(scene, "glb2", out.string()) != aiReturn_SUCCESS) state.SkipWithError("assimp export failed");
  }
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(fs::file_size(path)));
  if (fs::exists(out)) state.counters["glb_bytes"] = static_cast<double>(fs::file_size(out));
  fs::remove(out);
}

BENCHMARK_CAPTURE(GltfRead, Fox, "gltf/Fox/glTF-Binary/Fox.glb")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GltfRead, CesiumMan, "gltf/CesiumMan/CesiumMan.glb")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GltfWrite, Fox, "gltf/Fox/glTF-Binary/Fox.glb")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GltfWrite, CesiumMan, "gltf/CesiumMan/CesiumMan.glb")->Unit(benchmark::kMillisecond);
BENCHMARK(BvhToGlbMocapkit)->Unit(benchmark::kMillisecond);
BENCHMARK(BvhToGlbAssimp)->Unit(benchmark::kMillisecond);

}  // namespace
