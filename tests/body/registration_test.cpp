// SPDX-License-Identifier: MIT
// Non-rigid registration (registration.h): known answers on synthetic shapes, the refusals, and
// the acceptance figures of issue 15 on the MakeHuman body.
#include <gtest/gtest.h>

#include <iterator>
#include <span>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "body_scan_fixture.h"
#include "mocap/body/registration.h"

namespace mocap::body {
namespace {

using test::At;
using test::MeanVertexError;

// Issue 15 asks for a mean vertex error below 0.5% of the body's height. Measured (README) over
// the five targets and seven scan seeds each (35 scans): 0.20% to 0.47% with a hole of radius 6%
// of the height around a hand (1,600 of the 13,380 vertices in it), the vertices outside the hole
// 0.18% to 0.42%, those in it 0.24% to 1.43% (the forearm is a cylinder ending in the hole, so
// nothing but the markers and the stiffness says how far it stretches).
constexpr double kBodyErrorFraction = 0.005;
constexpr double kOutsideHoleFraction = 0.0045;
constexpr double kInHoleFraction = 0.016;

// A closed egg: a UV sphere of `rings` x `segments`, 2 ry tall along y, then warped so that no
// mirror or rotation maps it onto itself (its principal axes and their signs are then defined).
struct Grid {
  std::vector<float> positions;
  std::vector<uint32_t> triangles;
};
Grid Egg(int rings, int segments, double ry) {
  Grid g;
  g.positions.insert(g.positions.end(), {static_cast<float>(0.15 * ry * ry), static_cast<float>(-ry), 0.f});
  for (int r = 1; r < rings; ++r) {
    const double theta = std::numbers::pi * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double phi = 2 * std::numbers::pi * s / segments;
      const double x = std::sin(theta) * std::cos(phi), y = -ry * std::cos(theta), z = std::sin(theta) * std::sin(phi);
      g.positions.insert(g.positions.end(), {static_cast<float>(x * (1 + 0.25 * y / ry) + 0.15 * y * y),
                                             static_cast<float>(y), static_cast<float>(0.6 * z * (1 + 0.3 * x))});
    }
  }
  g.positions.insert(g.positions.end(), {static_cast<float>(0.15 * ry * ry), static_cast<float>(ry), 0.f});
  const auto ring = [&](int r, int s) { return static_cast<uint32_t>(1 + (r - 1) * segments + (s % segments)); };
  const auto top = static_cast<uint32_t>(g.positions.size() / 3 - 1);
  for (int s = 0; s < segments; ++s) {
    g.triangles.insert(g.triangles.end(), {0u, ring(1, s + 1), ring(1, s)});
    g.triangles.insert(g.triangles.end(), {top, ring(rings - 1, s), ring(rings - 1, s + 1)});
    for (int r = 1; r + 1 < rings; ++r) {
      g.triangles.insert(g.triangles.end(), {ring(r, s), ring(r, s + 1), ring(r + 1, s + 1)});
      g.triangles.insert(g.triangles.end(), {ring(r, s), ring(r + 1, s + 1), ring(r + 1, s)});
    }
  }
  return g;
}

std::vector<float> Transformed(const std::vector<float>& p, const Eigen::Matrix4d& m) {
  std::vector<float> out(p.size());
  for (size_t i = 0; i < p.size() / 3; ++i) {
    const Eigen::Vector3d q = (m * At(p, i).homogeneous()).head<3>();
    for (int c = 0; c < 3; ++c) out[3 * i + static_cast<size_t>(c)] = static_cast<float>(q[c]);
  }
  return out;
}

Eigen::Matrix4d Similarity(double scale, double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = scale * Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  m.topRightCorner<3, 1>() = t;
  return m;
}

TEST(RegisterTemplate, RecoversASimilarityOfItselfWithoutMarkers) {
  const Grid g = Egg(16, 24, 2.0);
  const Eigen::Matrix4d m = Similarity(1.7, 0.4, {1, 2, 3}, {3, -1, 2});
  const std::vector<float> target = Transformed(g.positions, m);
  const std::optional<RegistrationResult> r = RegisterTemplate(g.positions, g.triangles, {target, {}, g.triangles}, {}, {});
  ASSERT_TRUE(r);
  // The principal axes give the similarity (the egg's axes and their signs are distinct),
  // and a mesh that already fits moves no further.
  EXPECT_LT((r->target_from_template - m).cwiseAbs().maxCoeff(), 0.05);
  EXPECT_LT(MeanVertexError(r->positions, target), 1e-3 * 1.7 * 4);
}

TEST(RegisterTemplate, MarkersAlignAShuffledCloudOfAnAffineCopy) {
  const Grid g = Egg(20, 32, 1.5);
  Eigen::Matrix4d m = Similarity(0.8, -1.1, {0, 1, 1}, {0.5, 0.2, -4});
  m.topLeftCorner<3, 3>() *= Eigen::Vector3d(1.2, 1.0, 0.9).asDiagonal();  // an anisotropic stretch, too
  const std::vector<float> truth = Transformed(g.positions, m);
  std::vector<uint32_t> order(truth.size() / 3);
  for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), std::mt19937(7));
  std::vector<float> cloud(truth.size());
  std::vector<uint32_t> slot_of_vertex(order.size());
  for (size_t k = 0; k < order.size(); ++k) {
    std::copy_n(&truth[3 * order[k]], 3, &cloud[3 * k]);
    slot_of_vertex[order[k]] = static_cast<uint32_t>(k);
  }
  std::vector<MarkerPair> markers;
  for (uint32_t v : {0u, 100u, 250u, 400u, 555u}) markers.push_back({v, slot_of_vertex[v]});
  const std::optional<RegistrationResult> r = RegisterTemplate(g.positions, g.triangles, {cloud, {}, {}}, markers, {});
  ASSERT_TRUE(r);
  // Every template vertex has its own point in the cloud. The data term pulls along the (estimated)
  // normals only, so what the similarity left of the stretch along the surface goes through the
  // five markers and the stiffness: within 0.1% of the egg's size (about 3.6), not exactly.
  EXPECT_LT(MeanVertexError(r->positions, truth), 3.6e-3) << "mean distance " << r->mean_distance;
  ASSERT_EQ(r->stages.size(), DefaultRegistrationStages().size());
  EXPECT_GT(r->stages.back().correspondences, order.size() * 9 / 10);
}

TEST(RegisterTemplate, RefusesMarkersOutOfRange) {
  const Grid g = Egg(6, 8, 1.0);
  const std::vector<MarkerPair> markers = {{0, 1000}};
  std::string error;
  EXPECT_FALSE(RegisterTemplate(g.positions, g.triangles, {g.positions, {}, {}}, markers, {}, {}, &error));
  EXPECT_NE(error.find("marker 0 (0, 1000) is out of range"), std::string::npos) << error;
  EXPECT_FALSE(RegisterTemplate(g.positions, {}, {g.positions, {}, {}}, {}, {}, {}, &error));
  EXPECT_NE(error.find("no triangles"), std::string::npos) << error;
}

// Issue 15's acceptance: five shape targets of the MakeHuman body, each resampled to a shuffled,
// noised cloud with a hole around a hand, registered with 20 markers.
TEST(RegisterTemplate, MakeHumanShapeTargetsFromNoisyCloudsWithAHole) {
  MOCAP_REQUIRE_SHARED();
  const auto& body = test::MakeHumanBodyOnce();
  ASSERT_TRUE(body);
  const skin::Mesh& mesh = body->skinned.mesh;
  ASSERT_EQ(mesh.vertex_count(), 13380u);
  const char* targets[] = {"female-young-averagemuscle-averageweight-maxheight.target",
                           "male-young-averagemuscle-averageweight-uncommonproportions.target",
                           "measure-upperarm-length-incr.target", "measure-upperleg-height-decr.target",
                           "female-young-averagemuscle-averageweight-minheight.target"};
  // Under the sanitizers (CI's second run, many times slower) one target: the five run in the
  // Release suite; the sanitizers look for memory and UB errors, which one target exercises fully.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_UNDEFINED__)
  constexpr size_t kTargets = 1;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(undefined_behavior_sanitizer)
  constexpr size_t kTargets = 1;
#else
  constexpr size_t kTargets = std::size(targets);
#endif
#else
  constexpr size_t kTargets = std::size(targets);
#endif
  uint32_t seed = 1;
  for (const char* target : std::span(targets).first(kTargets)) {
    test::ScanOptions options;
    options.seed = seed++;
    const test::Scan scan = test::MakeScan(test::ReshapedBody(*body, target, 1.0), mesh.triangles, options);
    const std::optional<RegistrationResult> r =
        RegisterTemplate(mesh.positions, mesh.triangles, {scan.points, scan.normals, {}}, scan.markers, {});
    ASSERT_TRUE(r);
    // Split at the hole: its vertices have no data and follow the smoothness alone.
    double in_hole = 0, outside = 0;
    size_t holed = 0;
    for (size_t i = 0; i < mesh.vertex_count(); ++i) {
      const double d = (At(r->positions, i) - At(scan.truth, i)).norm();
      const bool in = (At(scan.truth, i) - scan.hole_centre).norm() < options.hole_radius * scan.height;
      (in ? in_hole : outside) += d;
      holed += in;
    }
    in_hole /= static_cast<double>(holed) * scan.height;
    outside /= static_cast<double>(mesh.vertex_count() - holed) * scan.height;
    const double error = MeanVertexError(r->positions, scan.truth) / scan.height;
    const double before = MeanVertexError(mesh.positions, scan.truth) / scan.height;
    std::printf("register %s: %zu points, unregistered %.4f, registered mean error %.5f of height (%zu vertices in the "
                "hole %.5f, the others %.5f), %.1f s\n",
                target, scan.points.size() / 3, before, error, holed, in_hole, outside, r->seconds);
    for (const RegistrationStageReport& s : r->stages)
      std::printf("  alpha %g beta %g: %d iterations (%d factorizations), %zu correspondences, "
                  "residual mean %.4g max %.4g, markers %.4g, %.2f s\n",
                  s.stage.stiffness, s.stage.marker_weight, s.iterations, s.factorizations, s.correspondences,
                  s.mean_residual, s.max_residual, s.marker_rms, s.seconds);
    EXPECT_LT(error, kBodyErrorFraction) << target;
    EXPECT_LT(outside, kOutsideHoleFraction) << target;
    EXPECT_LT(in_hole, kInHoleFraction) << target;
    EXPECT_LT(error, before) << target;
  }
}

}  // namespace
}  // namespace mocap::body
