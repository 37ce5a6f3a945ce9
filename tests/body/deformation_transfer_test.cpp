// SPDX-License-Identifier: MIT
// Deformation transfer (deformation_transfer.h): exact cases (a source onto itself, rest poses)
// and the horse -> camel transfer of Sumner & Popovic's data (shared/data/body_models/sumner_deftransfer).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <Eigen/Geometry>

#include "mocap/body/deformation_transfer.h"
#include "mocap/body/mesh_check.h"
#include "mocap/formats/vertex_cache.h"
#include "test_data.h"

namespace mocap::body {
namespace {

// Issue 15: a source transferred to itself reproduces its pose to 1e-6 of the extent; rest poses
// transfer exactly (the same bound: float output).
constexpr double kExactFraction = 1e-6;

std::filesystem::path SumnerDir() { return mocap::test::SharedData() / "body_models" / "sumner_deftransfer"; }

skin::Mesh ReadMesh(const std::string& name) {
  auto obj = formats::ReadObj((SumnerDir() / name).string());
  EXPECT_TRUE(obj.ok()) << obj.diagnostics.FormatAll();
  return obj.ok() ? obj.value->mesh : skin::Mesh{};
}

// horse_camel.cons: the count, then "source, target" per line.
std::vector<VertexPair> ReadCons() {
  std::ifstream in(SumnerDir() / "horse_camel.cons");
  size_t count = 0;
  in >> count;
  std::vector<VertexPair> pairs(count);
  char comma;
  for (VertexPair& p : pairs) in >> p.source >> comma >> p.target;
  return pairs;
}

double Extent(std::span<const float> p) {
  Eigen::AlignedBox3d box;
  for (size_t v = 0; v < p.size() / 3; ++v) box.extend(Eigen::Vector3d(p[3 * v], p[3 * v + 1], p[3 * v + 2]));
  return box.diagonal().norm();
}

// max |a_v - b_v - mean(a - b)|: the difference after the best translation.
double MaxDifferenceAfterTranslation(std::span<const float> a, std::span<const float> b) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  const size_t n = a.size() / 3;
  for (size_t v = 0; v < n; ++v) mean += Eigen::Vector3d(a[3 * v] - b[3 * v], a[3 * v + 1] - b[3 * v + 1], a[3 * v + 2] - b[3 * v + 2]);
  mean /= static_cast<double>(n);
  double worst = 0;
  for (size_t v = 0; v < n; ++v) {
    const Eigen::Vector3d d(a[3 * v] - b[3 * v], a[3 * v + 1] - b[3 * v + 1], a[3 * v + 2] - b[3 * v + 2]);
    worst = std::max(worst, (d - mean).norm());
  }
  return worst;
}

double MaxDifference(std::span<const float> a, std::span<const float> b) {
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(double(a[i]) - double(b[i])));
  return worst;
}

TEST(DeformationTransfer, SourceOntoItselfReproducesThePose) {
  MOCAP_REQUIRE_SHARED();
  const skin::Mesh ref = ReadMesh("horse_ref.obj"), posed = ReadMesh("horse-01.obj");
  ASSERT_EQ(FirstTopologyDifference(ref.triangles, posed.triangles), -1);
  std::string error;
  auto transfer = DeformationTransfer::Factor({ref.positions, ref.triangles}, {ref.positions, ref.triangles},
                                              IdentityCorrespondence(ref.triangle_count()), {}, &error);
  ASSERT_TRUE(transfer) << error;
  std::vector<float> out(ref.positions.size());
  transfer->Transfer(posed.positions, out);
  const double extent = Extent(ref.positions);
  std::printf("horse onto itself: max error after translation %.3g of the extent\n",
              MaxDifferenceAfterTranslation(out, posed.positions) / extent);
  EXPECT_LT(MaxDifferenceAfterTranslation(out, posed.positions), kExactFraction * extent);
  transfer->Transfer(ref.positions, out);
  EXPECT_LT(MaxDifference(out, ref.positions), kExactFraction * extent);
}

TEST(DeformationTransfer, FactorRefusesAnUnpairedTargetTriangle) {
  const std::vector<float> p = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  const std::vector<uint32_t> t = {0, 1, 2, 1, 3, 2};
  std::string error;
  EXPECT_FALSE(DeformationTransfer::Factor({p, t}, {p, t}, {{0, 0}}, {}, &error));
  EXPECT_EQ(error, "target triangle 1 has no source triangle");
  EXPECT_FALSE(DeformationTransfer::Factor({p, t}, {p, t}, {{0, 0}, {5, 1}}, {}, &error));
  EXPECT_EQ(error, "triangle pair (5, 1) is out of range");
}

// Sumner & Popovic's horse and camel: the correspondence from their 107 marker pairs, then horse-01.
TEST(DeformationTransfer, HorseToCamel) {
  MOCAP_REQUIRE_SHARED();
  const skin::Mesh horse = ReadMesh("horse_ref.obj"), horse01 = ReadMesh("horse-01.obj"), camel = ReadMesh("camel_ref.obj");
  const std::vector<VertexPair> markers = ReadCons();
  ASSERT_EQ(markers.size(), 107u);
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  std::string error;
  const auto correspondence =
      FindTriangleCorrespondence({horse.positions, horse.triangles}, {camel.positions, camel.triangles}, markers, {}, &error);
  ASSERT_TRUE(correspondence) << error;
  const double correspond_s = std::chrono::duration<double>(Clock::now() - start).count();
  auto transfer = DeformationTransfer::Factor({horse.positions, horse.triangles}, {camel.positions, camel.triangles},
                                              correspondence->pairs, markers, &error);
  ASSERT_TRUE(transfer) << error;
  const double factor_s = std::chrono::duration<double>(Clock::now() - start).count() - correspond_s;
  std::vector<float> out(camel.positions.size());
  const int frames = 5;
  const Clock::time_point frame_start = Clock::now();
  for (int f = 0; f < frames; ++f) transfer->Transfer(horse01.positions, out);
  const double frame_ms = 1e3 * std::chrono::duration<double>(Clock::now() - frame_start).count() / frames;
  const GradientAgreement a = transfer->Agreement(horse01.positions, out);
  const double extent = Extent(camel.positions);
  std::printf("horse -> camel: %zu triangle pairs (%zu horse triangles unmatched), fit %.4g of the extent; "
              "correspondence %.2f s, factor %.2f s (%zu unknowns), %.1f ms per frame; gradient agreement "
              "|S - T| / |S| mean %.4f median %.4f max %.3f\n",
              correspondence->pairs.size(), correspondence->unmatched_source, correspondence->mean_fit_distance / extent,
              correspond_s, factor_s, transfer->unknowns(), frame_ms, a.mean, a.median, a.max);
  // The deformed horse lies on the camel (the correspondence step converged).
  EXPECT_LT(correspondence->mean_fit_distance, 0.01 * extent);
  EXPECT_GE(correspondence->pairs.size(), camel.triangle_count());
  EXPECT_LT(a.median, 0.1);
  // The camel moved: horse-01 is not its rest pose, and the result differs from the rest camel
  // about as much as the posed horse from the rest horse, relative to their sizes.
  const double horse_move = MaxDifferenceAfterTranslation(horse01.positions, horse.positions) / Extent(horse.positions);
  const double camel_move = MaxDifferenceAfterTranslation(out, camel.positions) / extent;
  EXPECT_GT(camel_move, 0.5 * horse_move);
  EXPECT_LT(camel_move, 2.0 * horse_move);
  // Every rest pose transfers to the target's rest pose.
  transfer->Transfer(horse.positions, out);
  EXPECT_LT(MaxDifference(out, camel.positions), kExactFraction * extent);
}

}  // namespace
}  // namespace mocap::body
