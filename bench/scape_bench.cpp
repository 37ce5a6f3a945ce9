// SPDX-License-Identifier: MIT
// SCAPE evaluation on the MakeHuman body template (13,380 vertices, 26,756 triangles,
// dominant-joint parts), with a dense pose regression (every one of the 63 coefficients per
// triangle nonzero) and 10 shape components, so that a frame costs what a trained model's does:
//  - ScapeFactor: building and factoring G^T G (once per template).
//  - ScapeBind: folding S(beta) and the pose coefficients into the per-triangle edge maps (once per shape).
//  - ScapeFrame: one frame on one core after both (part rotations and twists, predicted edges,
//    right-hand side, triangular solves, placement); ScapeEdges and ScapeSolve split it.
//  - ScapeFrames/threads: EvaluateFrames over 64 frames, frames per second.
// Inputs come from MOCAP_SHARED_DIR (or the build-time default); skipped when missing. For stable
// figures on a shared machine: scripts/bench_best.py build/bench/mocap_bench_scape --repetitions 10
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "mocap/body/scape_body.h"
#include "mocap/formats/makehuman.h"

namespace {

using namespace mocap;
using namespace mocap::body;

std::string ScapeSharedDir() {
  if (const char* env = std::getenv("MOCAP_SHARED_DIR"); env && *env) return env;
  return MOCAP_SHARED_DIR_DEFAULT;
}

struct ScapeFixture {
  ScapeModel model;
  std::optional<ScapeSolver> solver;
  std::optional<ScapeBody> body;
  std::vector<double> beta;
  std::vector<std::vector<Quat>> poses;  // random rotations of every joint, up to 0.6 rad from rest
};

ScapeModel MakeHumanModel() {
  formats::MakeHumanOptions options;
  options.compute_normals = false;
  const auto mh =
      formats::LoadMakeHuman(formats::MakeHumanFolderPaths(ScapeSharedDir() + "/data/body_models/makehuman"), options);
  if (!mh.ok()) return {};
  auto rigid = RigidScapeModel(mh.value->skeleton, mh.value->skinned);
  return rigid.ok() ? std::move(*rigid.value) : ScapeModel{};
}

// Built in place: the body refers to the solver, which must not move.
void Load(ScapeFixture& f) {
  f.model = MakeHumanModel();
  if (f.model.triangles.empty()) return;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  for (double& a : f.model.pose_regression) a += u(rng);
  f.model.shape.components.resize(10 * f.model.shape.mean.size());
  for (double& c : f.model.shape.components) c = u(rng);
  f.model.shape.variances.assign(10, 1.0);
  f.beta = {0.5, -1, 0.25, 2, 0, 0.1, -0.3, 0.7, 1.5, -2};
  f.solver = ScapeSolver::Factor(f.model);
  if (f.solver) f.body = ScapeBody::Bind(f.model, *f.solver, f.beta);
  for (int p = 0; p < 16; ++p) {
    std::vector<Quat> pose;
    for (const Transform& t : f.model.skeleton.rest_local) {
      const Vec3 axis = Vec3(u(rng), u(rng), u(rng)).normalized();
      pose.push_back(t.rotation * Quat(Eigen::AngleAxisd(12 * std::abs(u(rng)), axis)));
    }
    f.poses.push_back(std::move(pose));
  }
}

const ScapeFixture& Fixture() {
  static ScapeFixture fixture;
  static const bool loaded = (Load(fixture), true);
  (void)loaded;
  return fixture;
}

bool Ready(benchmark::State& state) {
  if (Fixture().body) return true;
  state.SkipWithError("MakeHuman body missing (set MOCAP_SHARED_DIR)");
  return false;
}

void ScapeFactor(benchmark::State& state) {
  if (!Ready(state)) return;
  for (auto _ : state) benchmark::DoNotOptimize(ScapeSolver::Factor(Fixture().model));
  state.counters["factor_nnz"] = static_cast<double>(Fixture().solver->factor_nonzeros());
}

void ScapeBind(benchmark::State& state) {
  if (!Ready(state)) return;
  const ScapeFixture& f = Fixture();
  for (auto _ : state) benchmark::DoNotOptimize(ScapeBody::Bind(f.model, *f.solver, f.beta));
}

void ScapeFrame(benchmark::State& state) {
  if (!Ready(state)) return;
  const ScapeFixture& f = Fixture();
  std::vector<double> y(f.model.template_positions.size());
  ScapeSolver::Scratch scratch;
  size_t p = 0;
  for (auto _ : state) {
    f.body->Evaluate({f.poses[p++ % f.poses.size()], {}}, y, scratch);
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void ScapeEdges(benchmark::State& state) {
  if (!Ready(state)) return;
  const ScapeFixture& f = Fixture();
  std::vector<Vec3> edges(2 * f.model.triangle_count());
  size_t p = 0;
  for (auto _ : state) {
    f.body->PredictEdges({f.poses[p++ % f.poses.size()], {}}, edges);
    benchmark::DoNotOptimize(edges.data());
  }
}

void ScapeSolve(benchmark::State& state) {
  if (!Ready(state)) return;
  const ScapeFixture& f = Fixture();
  std::vector<Vec3> edges(2 * f.model.triangle_count());
  f.body->PredictEdges({f.poses[0], {}}, edges);
  const std::vector<Vec3> targets(f.solver->components().size(), Vec3::Zero());
  std::vector<double> y(f.model.template_positions.size());
  ScapeSolver::Scratch scratch;
  for (auto _ : state) {
    f.solver->Solve(edges, targets, y, scratch);
    benchmark::DoNotOptimize(y.data());
  }
}

void ScapeFrames(benchmark::State& state) {
  if (!Ready(state)) return;
  const ScapeFixture& f = Fixture();
  std::vector<ScapePose> poses;
  for (int i = 0; i < 64; ++i) poses.push_back({f.poses[static_cast<size_t>(i) % f.poses.size()], {}});
  std::vector<double> y(f.model.template_positions.size() * poses.size());
  for (auto _ : state) {
    f.body->EvaluateFrames(poses, y, static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * poses.size()), benchmark::Counter::kIsRate);
}

BENCHMARK(ScapeFactor)->Unit(benchmark::kMillisecond);
BENCHMARK(ScapeBind)->Unit(benchmark::kMillisecond);
BENCHMARK(ScapeFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(ScapeEdges)->Unit(benchmark::kMillisecond);
BENCHMARK(ScapeSolve)->Unit(benchmark::kMillisecond);
BENCHMARK(ScapeFrames)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
