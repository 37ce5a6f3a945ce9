// SPDX-License-Identifier: MIT
// The C++ side of bench/python_overhead.py: the work of `mocapkit.read(path).fk()` done in C++
// (LoadMotion of CMU 01_01.bvh, then the world position of every joint at every frame into one
// F x J x 3 buffer), so that the script can report what the Python layer adds.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "mocap/formats/motion_io.h"
#include "mocap/skeleton/local_to_model_job.h"

namespace {

std::string SharedBvh() {
  const char* dir = std::getenv("MOCAP_SHARED_DIR");
  return std::string(dir && *dir ? dir : MOCAP_SHARED_DIR_DEFAULT) + "/data/bvh/cmu_cgspeed/01_01.bvh";
}

void BM_ReadAndFk(benchmark::State& state) {
  const std::string path = SharedBvh();
  std::vector<double> positions;
  for (auto _ : state) {
    auto loaded = mocap::formats::LoadMotion(path, {});
    if (!loaded.ok()) {
      state.SkipWithError(("cannot read " + path).c_str());
      return;
    }
    const mocap::Motion& m = loaded.value->motion;
    const auto J = static_cast<size_t>(m.skeleton.joint_count());
    positions.resize(static_cast<size_t>(m.clip.frame_count) * J * 3);
    std::vector<mocap::Transform> local(J);
    std::vector<mocap::Mat4> model(J);
    for (int64_t f = 0; f < m.clip.frame_count; ++f) {
      for (size_t j = 0; j < J; ++j) local[j] = m.clip.Local(f, static_cast<int32_t>(j));
      mocap::LocalToModelJob{m.skeleton.parents, local, model}.Run();
      for (size_t j = 0; j < J; ++j) {
        double* p = positions.data() + (static_cast<size_t>(f) * J + j) * 3;
        p[0] = model[j](0, 3), p[1] = model[j](1, 3), p[2] = model[j](2, 3);
      }
    }
    benchmark::DoNotOptimize(positions.data());
  }
}
BENCHMARK(BM_ReadAndFk)->Unit(benchmark::kMillisecond)->MinTime(1.0);

}  // namespace
