// SPDX-License-Identifier: MIT
// Skinner's precision choice: the float kernels' error against the double path stays within
// FloatSkinningErrorBound on rigs near and far from the origin, and kAuto runs float exactly
// where that bound is within its tolerance of the mesh's extent, double elsewhere.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "mocap/skin/skinner.h"

namespace mocap::skin {
namespace {

// `count` vertices in a 2 x 2 x 2 box around `centre`, each bound to up to 8 of 8 joints with
// random weights summing to 1 (inverse binds identity: the joint matrices are the palette).
SkinnedMesh RandomMesh(size_t count, const Eigen::Vector3d& centre, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1, 1), positive(0.05, 1);
  std::uniform_int_distribution<int> k_of(1, 8);
  SkinnedMesh m;
  std::vector<std::vector<std::pair<uint16_t, float>>> lists(count);
  for (size_t v = 0; v < count; ++v) {
    for (int c = 0; c < 3; ++c) m.mesh.positions.push_back(static_cast<float>(centre[c] + unit(rng)));
    const int k = k_of(rng);
    std::vector<double> w(static_cast<size_t>(k));
    double sum = 0;
    for (double& x : w) sum += x = positive(rng);
    for (int i = 0; i < k; ++i) lists[v].push_back({static_cast<uint16_t>(i), static_cast<float>(w[static_cast<size_t>(i)] / sum)});
  }
  for (size_t v = 0; v + 2 < count; v += 3) {
    m.mesh.triangles.insert(m.mesh.triangles.end(), {uint32_t(v), uint32_t(v + 1), uint32_t(v + 2)});
  }
  m.binding.influences = InfluencesFromLists(lists);
  for (uint16_t j = 0; j < 8; ++j) {
    m.binding.joints.push_back(j);
    m.binding.inverse_bind.push_back(Eigen::Matrix4d::Identity());
  }
  return m;
}

// 8 joint matrices: random rotations, uniform scale in [0.8, 1.25], translations of about
// `reach` in magnitude.
std::vector<Mat4> RandomPose(double reach, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1, 1), scale(0.8, 1.25);
  std::vector<Mat4> model(8, Mat4::Identity());
  for (Mat4& m : model) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng)).normalized();
    m.topLeftCorner<3, 3>() = scale(rng) * q.toRotationMatrix();
    m.topRightCorner<3, 1>() = reach * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
  }
  return model;
}

std::vector<float> Skin(const SkinnedMesh& mesh, SkinningMethod method, SkinPrecision precision,
                        std::span<const Mat4> model, Skinner& skinner) {
  SkinnerOptions options;
  options.method = method;
  options.max_influences = 8;
  options.precision = precision;
  options.thread_count = 2;
  WeightReport report;
  std::string error;
  EXPECT_TRUE(skinner.Init(mesh, options, report, error)) << error;
  std::vector<float> out(mesh.mesh.positions.size());
  EXPECT_TRUE(skinner.Run(model, out, {}));
  return out;
}

double MaxAbs(const std::vector<float>& v) {
  double m = 0;
  for (float x : v) m = std::max(m, std::abs(double{x}));
  return m;
}

TEST(SkinnerPrecision, FloatKernelsStayWithinTheirBoundNearAndFarFromTheOrigin) {
  std::mt19937 rng(7);
  double worst_ulps = 0;  // measured |float - double| in units of 2^-24 * the bound's reach
  for (const double offset : {0.0, 30.0, 1e4}) {
    const SkinnedMesh mesh = RandomMesh(4000, Eigen::Vector3d(offset, -0.5 * offset, 0.25 * offset), rng);
    const double max_abs_vertex = MaxAbs(mesh.mesh.positions);
    for (const double reach : {0.0, 1.0, 100.0, 1e5, 1e7}) {
      for (const SkinningMethod method : {SkinningMethod::kLinear, SkinningMethod::kRigid}) {
        const std::vector<Mat4> model = RandomPose(reach, rng);
        Skinner fs, ds;
        const std::vector<float> f = Skin(mesh, method, SkinPrecision::kFloat, model, fs);
        const std::vector<float> d = Skin(mesh, method, SkinPrecision::kDouble, model, ds);
        double diff = 0;
        for (size_t i = 0; i < f.size(); ++i) diff = std::max(diff, std::abs(double{f[i]} - double{d[i]}));
        const double bound = FloatSkinningErrorBound(fs.palette().matrices, max_abs_vertex);
        EXPECT_LE(diff, bound) << "offset " << offset << " reach " << reach << " " << SkinningMethodName(method);
        worst_ulps = std::max(worst_ulps, diff / (bound / kFloatErrorUlps));
        EXPECT_EQ(fs.precision_stats().float_frames, 1);
        EXPECT_EQ(ds.precision_stats().double_frames, 1);
      }
    }
  }
  std::printf("worst float error: %.2f x 2^-24 x the output's reach (bound %.0f)\n", worst_ulps, kFloatErrorUlps);
  EXPECT_GT(worst_ulps, 1.0);  // float does round, and the bound is within 16x of what it reaches
}

TEST(SkinnerPrecision, AutoRunsFloatWithinTheToleranceAndDoubleBeyondIt) {
  std::mt19937 rng(11);
  const SkinnedMesh mesh = RandomMesh(3000, Eigen::Vector3d(0, 1, 0), rng);
  const double max_abs_vertex = MaxAbs(mesh.mesh.positions);
  int float_cases = 0, double_cases = 0;
  for (const double reach : {0.5, 3.0, 20.0, 100.0, 1e3, 1e5}) {
    const std::vector<Mat4> model = RandomPose(reach, rng);
    Skinner as, fs, ds;
    const std::vector<float> a = Skin(mesh, SkinningMethod::kLinear, SkinPrecision::kAuto, model, as);
    const std::vector<float> f = Skin(mesh, SkinningMethod::kLinear, SkinPrecision::kFloat, model, fs);
    const std::vector<float> d = Skin(mesh, SkinningMethod::kLinear, SkinPrecision::kDouble, model, ds);
    const SkinPrecisionStats& stats = as.precision_stats();
    const double bound = FloatSkinningErrorBound(fs.palette().matrices, max_abs_vertex);
    const bool within = bound <= SkinnerOptions{}.auto_tolerance * stats.rest_extent;
    EXPECT_GT(stats.rest_extent, 3.0);  // the box's diagonal, about 2 sqrt(3)
    EXPECT_EQ(stats.float_frames, within ? 1 : 0) << reach;
    EXPECT_EQ(stats.double_frames, within ? 0 : 1) << reach;
    EXPECT_EQ(a, within ? f : d) << reach;  // the same kernels, so the same bytes
    (within ? float_cases : double_cases)++;
  }
  // The reaches straddle the threshold (about 20 x the extent for 1e-5 and 16 ulps).
  EXPECT_GT(float_cases, 0);
  EXPECT_GT(double_cases, 0);
}

TEST(SkinnerPrecision, DualQuaternionFramesOverTheBoundAreCountedNotHidden) {
  std::mt19937 rng(5);
  const SkinnedMesh mesh = RandomMesh(500, Eigen::Vector3d::Zero(), rng);
  std::vector<Mat4> model = RandomPose(1e6, rng);
  for (Mat4& m : model) m.topLeftCorner<3, 3>() = Eigen::Quaterniond(m.topLeftCorner<3, 3>()).normalized().toRotationMatrix();
  Skinner s;
  Skin(mesh, SkinningMethod::kDualQuat, SkinPrecision::kAuto, model, s);
  EXPECT_EQ(s.precision_stats().float_frames, 1);
  EXPECT_EQ(s.precision_stats().over_bound_frames, 1);
  EXPECT_EQ(s.precision_stats().double_frames, 0);
}

TEST(SkinnerPrecision, NamesParseBack) {
  for (const SkinPrecision p : {SkinPrecision::kAuto, SkinPrecision::kFloat, SkinPrecision::kDouble}) {
    EXPECT_EQ(ParseSkinPrecision(SkinPrecisionName(p)), p);
  }
  EXPECT_FALSE(ParseSkinPrecision("half"));
}

}  // namespace
}  // namespace mocap::skin
