// SPDX-License-Identifier: MIT
// Non-rigid registration and deformation transfer (issue 15's figures):
//  - Register: the MakeHuman body template (13,380 vertices, 26,756 triangles) registered with
//    the default schedule to a 10,000-point cloud of the same body reshaped by a shape target
//    (female-young-averagemuscle-averageweight-maxheight: 20% taller), area-uniform samples with
//    their triangles' normals, shuffled, noise 0.1% of the height, 20 markers; one iteration
//    (seconds; counters: the mean vertex error against the reshaped body and the mean distance
//    of the result to the nearest cloud point, in percent of the body's height).
//  - TransferFactor: horse -> camel (Sumner & Popovic's data, 107 marker pairs): the triangle
//    correspondence and the factorization of the transfer, once.
//  - TransferFrame: one frame (horse-01) after both: the right-hand side, the solve, placement.
// Inputs come from MOCAP_SHARED_DIR (or the build-time default); skipped when missing.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "mocap/base/file_io.h"
#include "mocap/body/deformation_transfer.h"
#include "mocap/body/registration.h"
#include "mocap/formats/makehuman.h"
#include "mocap/formats/vertex_cache.h"

namespace {

using namespace mocap;
using namespace mocap::body;

std::string SharedDir() {
  if (const char* env = std::getenv("MOCAP_SHARED_DIR"); env && *env) return env;
  return MOCAP_SHARED_DIR_DEFAULT;
}

Eigen::Vector3d At(std::span<const float> p, size_t i) { return Eigen::Vector3d(p[3 * i], p[3 * i + 1], p[3 * i + 2]); }

struct RegistrationInput {
  std::vector<float> template_positions, truth, points, normals;
  std::vector<uint32_t> triangles;
  std::vector<MarkerPair> markers;
  double height = 0;
};

// The body's kept vertices reshaped by `target` (weight 1).
std::vector<float> Reshaped(const formats::MakeHumanBody& body, const std::string& target) {
  auto t = formats::ReadMakeHumanTarget(SharedDir() + "/data/body_models/makehuman/targets/" + target,
                                        body.obj_vertex_count);
  std::vector<float> full(3 * body.obj_vertex_count, 0.0f);
  const std::vector<float>& kept = body.skinned.mesh.positions;
  for (size_t k = 0; k < body.source_vertex.size(); ++k) std::copy_n(&kept[3 * k], 3, &full[3 * body.source_vertex[k]]);
  if (t.ok()) formats::ApplyMakeHumanTarget(*t.value, 1.0, full);
  std::vector<float> out(kept.size());
  for (size_t k = 0; k < body.source_vertex.size(); ++k) std::copy_n(&full[3 * body.source_vertex[k]], 3, &out[3 * k]);
  return out;
}

// 10,000 area-uniform points on the reshaped body (shuffled by construction: each is drawn at
// random), noised, with their triangles' normals; markers on every 669th vertex, each on the
// cloud point nearest to the vertex's true position.
void SampleCloud(RegistrationInput& in) {
  float lo = INFINITY, hi = -INFINITY;
  for (size_t i = 1; i < in.truth.size(); i += 3) lo = std::min(lo, in.truth[i]), hi = std::max(hi, in.truth[i]);
  in.height = hi - lo;
  std::mt19937_64 random(1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.001 * in.height);
  std::vector<double> cumulative;
  double area = 0;
  for (size_t f = 0; f < in.triangles.size(); f += 3) {
    const Eigen::Vector3d a = At(in.truth, in.triangles[f]), b = At(in.truth, in.triangles[f + 1]),
                          c = At(in.truth, in.triangles[f + 2]);
    cumulative.push_back(area += (b - a).cross(c - a).norm());
  }
  for (int k = 0; k < 10000; ++k) {
    const size_t f =
        3 * static_cast<size_t>(std::lower_bound(cumulative.begin(), cumulative.end(), unit(random) * area) -
                                cumulative.begin());
    const Eigen::Vector3d a = At(in.truth, in.triangles[f]), b = At(in.truth, in.triangles[f + 1]),
                          c = At(in.truth, in.triangles[f + 2]);
    double r1 = unit(random), r2 = unit(random);
    if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
    const Eigen::Vector3d p =
        a + r1 * (b - a) + r2 * (c - a) + Eigen::Vector3d(noise(random), noise(random), noise(random));
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    in.points.insert(in.points.end(), {float(p.x()), float(p.y()), float(p.z())});
    in.normals.insert(in.normals.end(), {float(n.x()), float(n.y()), float(n.z())});
  }
  for (uint32_t v = 0; v < 20 * 669; v += 669) {
    uint32_t nearest = 0;
    double best = INFINITY;
    for (uint32_t i = 0; i < in.points.size() / 3; ++i) {
      if (const double d = (At(in.points, i) - At(in.truth, v)).squaredNorm(); d < best) best = d, nearest = i;
    }
    in.markers.push_back({v, nearest});
  }
}

const std::optional<RegistrationInput>& Registration() {
  static const std::optional<RegistrationInput> input = []() -> std::optional<RegistrationInput> {
    formats::MakeHumanOptions options;
    options.compute_normals = false;
    auto mh =
        formats::LoadMakeHuman(formats::MakeHumanFolderPaths(SharedDir() + "/data/body_models/makehuman"), options);
    if (!mh.ok()) return std::nullopt;
    RegistrationInput in;
    in.template_positions = mh.value->skinned.mesh.positions;
    in.triangles = mh.value->skinned.mesh.triangles;
    in.truth = Reshaped(*mh.value, "female-young-averagemuscle-averageweight-maxheight.target");
    SampleCloud(in);
    return in;
  }();
  return input;
}

void Register(benchmark::State& state) {
  const auto& in = Registration();
  if (!in) {
    state.SkipWithError("MakeHuman body missing (set MOCAP_SHARED_DIR)");
    return;
  }
  std::optional<RegistrationResult> r;
  for (auto _ : state)
    r = RegisterTemplate(in->template_positions, in->triangles, {in->points, in->normals, {}}, in->markers, {});
  if (!r) {
    state.SkipWithError("registration failed");
    return;
  }
  double error = 0;
  for (size_t i = 0; i < in->truth.size() / 3; ++i) error += (At(r->positions, i) - At(in->truth, i)).norm();
  state.counters["vertices"] = static_cast<double>(in->truth.size() / 3);
  state.counters["points"] = static_cast<double>(in->points.size() / 3);
  state.counters["error_%height"] = 100 * error / static_cast<double>(in->truth.size() / 3) / in->height;
  state.counters["distance_%height"] = 100 * r->mean_distance / in->height;
}

struct TransferInput {
  formats::ObjMesh horse, camel, posed;
  std::vector<VertexPair> markers;
  std::optional<TriangleCorrespondence> correspondence;
  std::optional<DeformationTransfer> transfer;
};

// Sumner's .cons: the count, then "source, target" per line.
std::vector<VertexPair> ReadCons(const std::string& path) {
  Diagnostics d;
  const std::optional<std::string> text = ReadFileBytes(path, 1 << 20, d);
  std::vector<uint32_t> numbers;
  for (size_t i = 0; text && i < text->size();) {
    uint32_t v = 0;
    const auto r = std::from_chars(text->data() + i, text->data() + text->size(), v);
    if (r.ec == std::errc()) numbers.push_back(v);
    i = r.ec == std::errc() ? static_cast<size_t>(r.ptr - text->data()) : i + 1;
  }
  std::vector<VertexPair> pairs;
  for (size_t k = 1; k + 1 < numbers.size(); k += 2) pairs.push_back({numbers[k], numbers[k + 1]});
  return pairs;
}

TransferInput* Transfer() {
  static std::optional<TransferInput> input = []() -> std::optional<TransferInput> {
    const std::string dir = SharedDir() + "/data/body_models/sumner_deftransfer/";
    auto horse = formats::ReadObj(dir + "horse_ref.obj"), camel = formats::ReadObj(dir + "camel_ref.obj");
    auto posed = formats::ReadObj(dir + "horse-01.obj");
    if (!horse.ok() || !camel.ok() || !posed.ok()) return std::nullopt;
    return TransferInput{std::move(*horse.value),
                         std::move(*camel.value),
                         std::move(*posed.value),
                         ReadCons(dir + "horse_camel.cons"),
                         {},
                         {}};
  }();
  return input ? &*input : nullptr;
}

TriangleMeshView View(const formats::ObjMesh& m) { return {m.mesh.positions, m.mesh.triangles}; }

// Correspondence and factorization, once; what TransferFrame needs.
bool Factor(TransferInput& in) {
  in.correspondence = FindTriangleCorrespondence(View(in.horse), View(in.camel), in.markers);
  if (in.correspondence)
    in.transfer = DeformationTransfer::Factor(View(in.horse), View(in.camel), in.correspondence->pairs, in.markers);
  return in.transfer.has_value();
}

void TransferFactor(benchmark::State& state) {
  TransferInput* in = Transfer();
  if (!in) {
    state.SkipWithError("Sumner's horse and camel missing (set MOCAP_SHARED_DIR)");
    return;
  }
  bool ok = false;
  for (auto _ : state) ok = Factor(*in);
  if (!ok)
    state.SkipWithError("correspondence or factorization failed");
  else
    state.counters["pairs"] = static_cast<double>(in->correspondence->pairs.size());
}

void TransferFrame(benchmark::State& state) {
  TransferInput* in = Transfer();
  if (!in || (!in->transfer && !Factor(*in))) {
    state.SkipWithError("Sumner's horse and camel missing, or the transfer failed (set MOCAP_SHARED_DIR)");
    return;
  }
  std::vector<float> out(in->camel.mesh.positions.size());
  for (auto _ : state) {
    in->transfer->Transfer(in->posed.mesh.positions, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["unknowns"] = static_cast<double>(in->transfer->unknowns());
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

BENCHMARK(Register)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(TransferFactor)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(TransferFrame)->Unit(benchmark::kMillisecond);

}  // namespace
