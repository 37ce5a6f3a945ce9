// SPDX-License-Identifier: MIT
// SCAPE evaluation on the MakeHuman body template (13,380 vertices, 26,756 triangles,
// dominant-joint parts), with a dense pose regression (every one of the 63 coefficients per
// triangle nonzero) and 10 shape components, so that a frame costs what a trained model's does:
//  - ScapeFactor: building and factoring G^T G (once per template).
//  - ScapeBind: folding S(beta) and the pose coefficients into the per-triangle edge maps (once per shape).
//  - ScapeFrame: one frame on one core after both (part rotations and twists, predicted edges,
//    right-hand side, triangular solves, placement); ScapeEdges and ScapeSolve split it.
//  - ScapeFrames/threads: EvaluateFrames over 64 frames, frames per second.
//  - ScapeTrain: LearnPoseModel + LearnShapeModel (variance 0.99) on the set `mocap scape synth
//    --poses 100 --shapes 100 --seed 1` writes (random poses by DQS, shapes mixing up to 3 targets),
//    made in memory with synth's steps outside the timed region, on train's template (the 20
//    merged parts); one iteration. Counters: the trained model's bytes in memory (template,
//    pose regression, shape basis), its vertex solve's factor (nonzeros x (8-byte value + 4-byte
//    row index)) and the process's peak RSS after training (getrusage; the training set included,
//    and whatever ran before: run it alone, --benchmark_filter=ScapeTrain).
//  - ScapeProcrustes: the rotations of one posed mesh by per-part Procrustes (scape_procrustes.h).
//  - ScapeSilhouetteFit/views: FitSilhouettes (silhouette_fit.h) of a body of unseen coefficients
//    from 2 or 4 orthographic 512-pixel silhouettes (yaw 0, 90 / 0, 45, 90, 135), on the rigid
//    template with a shape basis learned from 16 of synth's bodies (8 components); the shape space
//    (K + 1 evaluations) is made outside the timed region. Counters: Gauss-Newton steps, worst IoU.
//  - ScapeSilhouettePoseFit/views: FitSilhouettesAndPose from the rest pose of that body with both
//    upper arms turned 20 degrees and an elbow 30, from 2 or 4 of those views. Counters: steps,
//    fitted joints, worst IoU.
//  - ScapeRender / ScapeRenderShaded: one 512-pixel view of that body (body_raster.h), silhouette
//    and flat-shaded preview.
// Inputs come from MOCAP_SHARED_DIR (or the build-time default); skipped when missing. For stable
// figures on a shared machine: scripts/bench_best.py build/bench/mocap_bench_scape --repetitions 10
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "mocap/body/body_raster.h"
#include "mocap/body/scape_body.h"
#include "mocap/body/scape_procrustes.h"
#include "mocap/body/scape_shape_space.h"
#include "mocap/body/scape_training.h"
#include "mocap/body/silhouette_fit.h"
#include "mocap/body/training_set.h"
#include "mocap/formats/makehuman.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skin/skinner.h"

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

std::string MakeHumanFolder() { return ScapeSharedDir() + "/data/body_models/makehuman"; }

std::optional<formats::MakeHumanBody> LoadBody() {
  formats::MakeHumanOptions options;
  options.compute_normals = false;
  auto mh = formats::LoadMakeHuman(formats::MakeHumanFolderPaths(MakeHumanFolder()), options);
  if (!mh.ok()) return std::nullopt;
  return std::move(*mh.value);
}

ScapeModel RigidModel(const formats::MakeHumanBody& body) {
  auto rigid = RigidScapeModel(body.skeleton, body.skinned);
  return rigid.ok() ? std::move(*rigid.value) : ScapeModel{};
}

ScapeModel MakeHumanModel() {
  const std::optional<formats::MakeHumanBody> body = LoadBody();
  return body ? RigidModel(*body) : ScapeModel{};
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

// ---- training ----------------------------------------------------------------------------------

struct TrainingSet {
  ScapeModel model;  // train's template: rigid dominant-joint parts merged into the 20 MakeHuman parts
  std::vector<ScapeTrainingMesh> poses;
  std::vector<std::vector<double>> bodies;
};

// synth's poses: RandomPose per pose, skinned by DQS with the body's influences, root at rest.
bool PoseBodies(const formats::MakeHumanBody& body, int count, TrainingRandom& random, TrainingSet& set) {
  skin::SkinnerOptions options;
  options.method = skin::SkinningMethod::kDualQuat;
  options.max_influences = static_cast<int>(std::clamp<uint32_t>(body.max_influences, 1, 8));
  skin::Skinner skinner;
  skin::WeightReport report;
  std::string error;
  if (!skinner.Init(body.skinned, options, report, error)) return false;
  const Skeleton& sk = body.skeleton;
  std::vector<Transform> local(sk.rest_local.begin(), sk.rest_local.end());
  std::vector<Mat4> model(local.size());
  std::vector<float> positions(body.skinned.mesh.positions.size());
  for (int i = 0; i < count; ++i) {
    ScapeTrainingMesh mesh;
    mesh.local_rotations = RandomPose(sk, random);
    for (size_t j = 0; j < local.size(); ++j) local[j].rotation = mesh.local_rotations[j];
    if (!LocalToModelJob{sk.parents, local, model}.Run() || !skinner.Run(model, positions, {})) return false;
    mesh.positions.assign(positions.begin(), positions.end());
    set.poses.push_back(std::move(mesh));
  }
  return true;
}

// synth's shapes: base.obj plus a convex mix of up to 3 of targets/*.target (in name order).
bool ShapeBodies(const formats::MakeHumanBody& body, int count, TrainingRandom& random, TrainingSet& set) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(MakeHumanFolder() + "/targets", ec)) {
    if (e.path().extension() == ".target") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<formats::MakeHumanTarget> targets;
  for (const auto& f : files) {
    auto t = formats::ReadMakeHumanTarget(f.string(), body.obj_vertex_count);
    if (!t.ok()) return false;
    targets.push_back(std::move(*t.value));
  }
  const std::vector<float>& kept = body.skinned.mesh.positions;
  std::vector<float> full(3 * body.obj_vertex_count);
  for (int i = 0; i < count; ++i) {
    std::fill(full.begin(), full.end(), 0.0f);
    for (size_t k = 0; k < body.source_vertex.size(); ++k) std::copy_n(&kept[3 * k], 3, &full[3 * size_t(body.source_vertex[k])]);
    const ShapeMix mix = RandomShapeMix(static_cast<uint32_t>(targets.size()), 3, random);
    for (size_t t = 0; t < mix.targets.size(); ++t) formats::ApplyMakeHumanTarget(targets[mix.targets[t]], mix.weights[t], full);
    std::vector<double>& b = set.bodies.emplace_back(kept.size());
    for (size_t k = 0; k < body.source_vertex.size(); ++k) std::copy_n(&full[3 * size_t(body.source_vertex[k])], 3, &b[3 * k]);
  }
  return !targets.empty();
}

void LoadTrainingSet(TrainingSet& set) {
  const std::optional<formats::MakeHumanBody> body = LoadBody();
  if (!body) return;
  ScapeModel model = RigidModel(*body);
  if (model.triangles.empty() || !MergeScapeParts(model, MakeHumanPartJoints(model.skeleton)).empty()) return;
  TrainingRandom random(1);  // synth draws every pose, then every shape, from one generator
  if (!PoseBodies(*body, 100, random, set) || !ShapeBodies(*body, 100, random, set)) return;
  set.model = std::move(model);
}

const TrainingSet& Training() {
  static TrainingSet set;
  static const bool loaded = (LoadTrainingSet(set), true);
  (void)loaded;
  return set;
}

bool TrainingReady(benchmark::State& state) {
  if (!Training().model.triangles.empty()) return true;
  state.SkipWithError("MakeHuman body or targets missing (set MOCAP_SHARED_DIR)");
  return false;
}

template <class T>
double Bytes(const std::vector<T>& v) {
  return static_cast<double>(v.size() * sizeof(T));
}

void ScapeTrain(benchmark::State& state) {
  if (!TrainingReady(state)) return;
  const TrainingSet& set = Training();
  ScapeModel model;
  for (auto _ : state) {
    model = set.model;
    if (const std::string e = LearnPoseModel(model, set.poses); !e.empty()) state.SkipWithError(e.c_str());
    ShapeTrainingReport report;
    if (const std::string e = LearnShapeModel(model, set.bodies, 0, 0.99, &report); !e.empty()) state.SkipWithError(e.c_str());
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const std::optional<ScapeSolver> solver = ScapeSolver::Factor(model);
  const ScapeShapeBasis& shape = model.shape;
  state.counters["poses"] = static_cast<double>(set.poses.size());
  state.counters["shapes"] = static_cast<double>(set.bodies.size());
  state.counters["components"] = static_cast<double>(shape.component_count());
  state.counters["template_MB"] =
      (Bytes(model.template_positions) + Bytes(model.triangles) + Bytes(model.triangle_parts)) / 1e6;
  state.counters["regression_MB"] = Bytes(model.pose_regression) / 1e6;
  state.counters["shape_basis_MB"] = (Bytes(shape.mean) + Bytes(shape.components) + Bytes(shape.variances)) / 1e6;
  state.counters["factor_MB"] = solver ? static_cast<double>(solver->factor_nonzeros()) * 12 / 1e6 : 0.0;
  state.counters["peak_rss_MB"] = static_cast<double>(usage.ru_maxrss) * 1024 / 1e6;  // Linux: kilobytes
}

void ScapeProcrustes(benchmark::State& state) {
  if (!TrainingReady(state)) return;
  const TrainingSet& set = Training();
  size_t p = 0;
  for (auto _ : state) benchmark::DoNotOptimize(EstimatePoseRotations(set.model, set.poses[p++ % set.poses.size()].positions));
}


// ---- silhouettes -------------------------------------------------------------------------------

struct SilhouetteSet {
  ScapeModel model;
  std::optional<ScapeSolver> solver;
  std::optional<ScapeShapeSpace> space;
  std::vector<double> truth;
  std::vector<SilhouetteView> views;  // yaw 0, 90, 45, 135
  std::vector<SilhouetteView> posed;  // the same views of the body with its arms turned
};

// In place: the space was made with the solver, which must not move.
void LoadSilhouettes(SilhouetteSet& s) {
  const std::optional<formats::MakeHumanBody> body = LoadBody();
  if (!body) return;
  TrainingSet shapes;
  TrainingRandom random(1);
  if (!ShapeBodies(*body, 16, random, shapes)) return;
  s.model = RigidModel(*body);
  if (s.model.triangles.empty() || !LearnShapeModel(s.model, shapes.bodies, 8, 1.0).empty()) return;
  s.solver = ScapeSolver::Factor(s.model);
  if (!s.solver) return;
  std::vector<Quat> rest;
  for (const Transform& t : s.model.skeleton.rest_local) rest.push_back(t.rotation);
  s.space = ScapeShapeSpace::Make(s.model, *s.solver, {rest, {}});
  if (!s.space) return;
  std::vector<double> beta;  // +-1.5 standard deviations, alternating: no training body's
  for (size_t i = 0; i < s.model.shape.component_count(); ++i)
    beta.push_back((i % 2 ? -1.5 : 1.5) * std::sqrt(s.model.shape.variances[i]));
  s.truth = s.space->Positions(beta);
  for (double yaw : {0.0, 90.0, 45.0, 135.0}) {
    const double a = yaw * kPi / 180;
    const Camera c = OrthographicCamera(Vec3(-std::sin(a), 0, -std::cos(a)), Vec3::UnitY(), Vec3(0, 0.16, 1.1), 27, 512, 512);
    s.views.push_back({c, RenderSilhouette(c, s.truth, s.model.triangles)});
  }
  // Both upper arms turned by 20 degrees about their parents' z axes, and an elbow by 30 about x.
  std::vector<Quat> turned = rest;
  for (const auto& [name, axis, degrees] : {std::tuple{"upperarm01.L", Vec3::UnitZ(), 20.0},
                                            std::tuple{"upperarm01.R", Vec3::UnitZ(), -20.0},
                                            std::tuple{"lowerarm01.L", Vec3::UnitX(), 30.0}}) {
    const std::optional<int32_t> j = s.model.skeleton.FindJoint(name);
    if (!j) return;
    turned[static_cast<size_t>(*j)] = Quat(Eigen::AngleAxisd(degrees * kPi / 180, axis)) * turned[static_cast<size_t>(*j)];
  }
  std::vector<double> posed;
  if (!EvaluateScape(s.model, *s.solver, turned, beta, posed)) return;
  for (const SilhouetteView& v : s.views) s.posed.push_back({v.camera, RenderSilhouette(v.camera, posed, s.model.triangles)});
}

const SilhouetteSet& Silhouettes() {
  static SilhouetteSet set;
  static const bool loaded = (LoadSilhouettes(set), true);
  (void)loaded;
  return set;
}

bool SilhouettesReady(benchmark::State& state) {
  if (Silhouettes().space) return true;
  state.SkipWithError("MakeHuman body or targets missing (set MOCAP_SHARED_DIR)");
  return false;
}

void ScapeSilhouetteFit(benchmark::State& state) {
  if (!SilhouettesReady(state)) return;
  const SilhouetteSet& s = Silhouettes();
  const std::span<const SilhouetteView> views(s.views.data(), static_cast<size_t>(state.range(0)));
  SilhouetteFitResult r;
  for (auto _ : state) r = FitSilhouettes(*s.space, s.model.triangles, s.model.shape.variances, views);
  state.counters["steps"] = r.iterations;
  state.counters["min_iou"] = *std::min_element(r.iou.begin(), r.iou.end());
  state.counters["ok"] = r.ok;
}

void ScapeSilhouettePoseFit(benchmark::State& state) {
  if (!SilhouettesReady(state)) return;
  const SilhouetteSet& s = Silhouettes();
  if (s.posed.empty()) return state.SkipWithError("the MakeHuman skeleton has no upperarm01.L/R, lowerarm01.L");
  const std::span<const SilhouetteView> views(s.posed.data(), static_cast<size_t>(state.range(0)));
  std::vector<Quat> rest;
  for (const Transform& t : s.model.skeleton.rest_local) rest.push_back(t.rotation);
  SilhouettePoseFitResult r;
  for (auto _ : state) r = FitSilhouettesAndPose(s.model, *s.solver, {rest, {}}, views);
  state.counters["steps"] = r.fit.iterations;
  state.counters["joints"] = static_cast<double>(r.fitted_joints.size());
  state.counters["min_iou"] = *std::min_element(r.fit.iou.begin(), r.fit.iou.end());
  state.counters["ok"] = r.fit.ok;
}

void ScapeRender(benchmark::State& state) {
  if (!SilhouettesReady(state)) return;
  const SilhouetteSet& s = Silhouettes();
  for (auto _ : state) benchmark::DoNotOptimize(RenderSilhouette(s.views[0].camera, s.truth, s.model.triangles));
}

void ScapeRenderShaded(benchmark::State& state) {
  if (!SilhouettesReady(state)) return;
  const SilhouetteSet& s = Silhouettes();
  for (auto _ : state) benchmark::DoNotOptimize(RenderShaded(s.views[0].camera, s.truth, s.model.triangles));
}

BENCHMARK(ScapeFactor)->Unit(benchmark::kMillisecond);
BENCHMARK(ScapeBind)->Unit(benchmark::kMillisecond);
BENCHMARK(ScapeFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(ScapeEdges)->Unit(benchmark::kMillisecond);
BENCHMARK(ScapeSolve)->Unit(benchmark::kMillisecond);
BENCHMARK(ScapeFrames)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(ScapeTrain)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(ScapeProcrustes)->Unit(benchmark::kMillisecond);
BENCHMARK(ScapeSilhouetteFit)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(ScapeSilhouettePoseFit)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(ScapeRender)->Unit(benchmark::kMillisecond);
BENCHMARK(ScapeRenderShaded)->Unit(benchmark::kMillisecond);

}  // namespace
