// SPDX-License-Identifier: MIT
#include "mocap/skin/skinning_jobs.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/skin/simd_targets.h"
#include "mocap/skin/skinning_palette.h"
#include "skin_test_rig.h"
#include "test_math.h"

namespace mocap::skin {
namespace {

using test::Cylinder;
using test::MakeCylinder;

// Float kernels vs the double reference: positions are O(10) units, float epsilon 6e-8,
// ~50 float operations per vertex -> 1e-5 absolute leaves margin; unit normals likewise.
constexpr double kKernelTol = 2e-5;

// Job builders (the jobs are aggregates; these keep call sites short).
SkinningStreams Streams(std::span<const float> in, std::span<float> out, std::span<const float> in_n = {},
                        std::span<float> out_n = {}, int threads = 1, size_t grain = 4096) {
  SkinningStreams streams;
  streams.in_positions = in;
  streams.out_positions = out;
  streams.in_normals = in_n;
  streams.out_normals = out_n;
  streams.thread_count = threads;
  streams.grain = grain;
  return streams;
}
bool RunLbs(std::span<const Eigen::Matrix4f> m, int k, std::span<const uint16_t> j, std::span<const float> w,
            std::span<const float> in, std::span<float> out, std::span<const float> in_n = {},
            std::span<float> out_n = {}, int threads = 1, size_t grain = 4096) {
  return LinearSkinningJob{Streams(in, out, in_n, out_n, threads, grain), {k, j, w}, m}.Run();
}
bool RunDqs(std::span<const DualQuatf> d, std::span<const Eigen::Matrix4f> s, int k, std::span<const uint16_t> j,
            std::span<const float> w, std::span<const float> in, std::span<float> out,
            std::span<const float> in_n = {}, std::span<float> out_n = {}, int threads = 1, size_t grain = 4096) {
  return DualQuatSkinningJob{Streams(in, out, in_n, out_n, threads, grain), {k, j, w}, d, s}.Run();
}
BlendSkinningJob MakeBlend(const SkinningPalette& p, std::span<const float> amount, float uniform, int k,
                           std::span<const uint16_t> j, std::span<const float> w, std::span<const float> in,
                           std::span<float> out) {
  return BlendSkinningJob{Streams(in, out), {k, j, w}, p.matrices, p.dual_quats, p.scale_shear, amount, uniform};
}

Mat4 Translation(const Vec3& t) {
  Mat4 m = Mat4::Identity();
  m.topRightCorner<3, 1>() = t;
  return m;
}
Mat4 Rotation(double angle_rad, const Vec3& axis) {
  Mat4 m = Mat4::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
  return m;
}

// Cylinder bone 1 posed by `rotation` about the joint at x = 2.
struct PosedCylinder {
  Cylinder c = MakeCylinder();
  SkinBinding binding;
  SkinningPalette palette;
  explicit PosedCylinder(const Mat4& rotation) {
    binding.joints = {0, 1};
    binding.inverse_bind = {Mat4::Identity(), Translation(Vec3(-2, 0, 0))};
    const std::vector<Mat4> model = {Mat4::Identity(), Mat4(Translation(Vec3(2, 0, 0)) * rotation)};
    EXPECT_TRUE(BuildSkinningPalette(binding, Mat4::Identity(), model, PaletteOptions{}, palette));
  }
  std::vector<float> Lbs() const {
    std::vector<float> out(c.mesh.positions.size());
    EXPECT_TRUE(RunLbs(palette.matrices, 2, c.weights.joints, c.weights.weights, c.mesh.positions, out));
    return out;
  }
  std::vector<float> Dqs() const {
    std::vector<float> out(c.mesh.positions.size());
    EXPECT_TRUE(RunDqs(palette.dual_quats, palette.scale_shear, 2, c.weights.joints, c.weights.weights,
                       c.mesh.positions, out));
    return out;
  }
  // Smallest distance of the joint ring's vertices from the posed bone axis (the x axis for a
  // twist).
  double MinJointRingRadius(const std::vector<float>& p) const {
    double r = 1e9;
    for (int s = 0; s < c.segments; ++s) {
      const size_t v = static_cast<size_t>(c.joint_ring() * c.segments + s);
      r = std::min(r, std::hypot(static_cast<double>(p[3 * v + 1]), static_cast<double>(p[3 * v + 2])));
    }
    return r;
  }
};

TEST(CandyWrapper, LbsCollapsesAndDqsKeepsRadiusUnderHalfTurnTwist) {
  const PosedCylinder rig(Rotation(kPi, Vec3::UnitX()));
  const double lbs = rig.MinJointRingRadius(rig.Lbs());
  const double dqs = rig.MinJointRingRadius(rig.Dqs());
  std::printf("candy wrapper 180 deg twist: LBS ring radius %.3g r, DQS %.6f r\n", lbs, dqs);
  EXPECT_LE(lbs, 0.1 * rig.c.radius);
  EXPECT_GE(dqs, 0.95 * rig.c.radius);
}

TEST(CandyWrapper, RestVolumeMatchesCylinder) {
  const Cylinder c = MakeCylinder();
  const double v = test::MeshVolume(c.mesh.positions, c.mesh.triangles);
  // A 64-gon prism: area 0.5 * 64 * sin(2 pi / 64) * r^2.
  const double expected = 0.5 * 64 * std::sin(2 * kPi / 64) * 4.0;
  EXPECT_NEAR(v, expected, 1e-4 * expected);
}

TEST(CandyWrapper, DqsKeepsVolumeOverRightAngleBend) {
  const PosedCylinder rig(Rotation(kPi / 2, Vec3::UnitZ()));
  const double rest = test::MeshVolume(rig.c.mesh.positions, rig.c.mesh.triangles);
  const double lbs = test::MeshVolume(rig.Lbs(), rig.c.mesh.triangles) / rest;
  const double dqs = test::MeshVolume(rig.Dqs(), rig.c.mesh.triangles) / rest;
  std::printf("90 deg bend volume: LBS %.4f, DQS %.5f of rest\n", lbs, dqs);
  EXPECT_NEAR(dqs, 1.0, 0.01);
  EXPECT_LT(lbs, 0.98);  // LBS loses volume on the inside of the bend
}

// Random palette, weights and vertices for kernel-vs-reference tests.
struct RandomRig {
  std::vector<Mat4> transforms;
  FixedInfluences w;
  std::vector<float> positions, normals;
  SkinningPalette palette;
  RandomRig(int joints, int k, size_t vertices, bool scaled, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    for (int j = 0; j < joints; ++j) {
      Mat4 m = Mat4::Identity();
      const Quat q = Quat(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized());
      Mat3 a = q.toRotationMatrix();
      if (scaled) a = a * Eigen::Vector3d(1 + 0.5 * u(rng), 1 + 0.5 * u(rng), 1 + 0.5 * u(rng)).asDiagonal();
      m.topLeftCorner<3, 3>() = a;
      m.topRightCorner<3, 1>() = Vec3(u(rng), u(rng), u(rng)) * 3.0;
      transforms.push_back(m);
    }
    w.influences_per_vertex = k;
    for (size_t v = 0; v < vertices; ++v) {
      std::vector<double> ws(static_cast<size_t>(k));
      double sum = 0;
      for (auto& x : ws) sum += (x = 0.05 + std::abs(u(rng)));
      std::sort(ws.begin(), ws.end(), std::greater<>());
      for (int i = 0; i < k; ++i) {
        w.joints.push_back(static_cast<uint16_t>(rng() % static_cast<uint32_t>(joints)));
        w.weights.push_back(static_cast<float>(ws[static_cast<size_t>(i)] / sum));
      }
      const Vec3 n = Vec3(u(rng), u(rng), u(rng)).normalized();
      for (int c = 0; c < 3; ++c) {
        positions.push_back(static_cast<float>(2 * u(rng)));
        normals.push_back(static_cast<float>(n[c]));
      }
    }
    SkinBinding b;
    for (int j = 0; j < joints; ++j) {
      b.joints.push_back(j);
      b.inverse_bind.push_back(Mat4::Identity());
    }
    EXPECT_TRUE(BuildSkinningPalette(b, Mat4::Identity(), transforms, PaletteOptions{}, palette));
  }
  Vec3 P(size_t v) const { return Vec3(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]); }
  Vec3 N(size_t v) const { return Vec3(normals[3 * v], normals[3 * v + 1], normals[3 * v + 2]); }
};

Vec3 At(const std::vector<float>& a, size_t v) { return Vec3(a[3 * v], a[3 * v + 1], a[3 * v + 2]); }

void CheckAgainstReference(bool scaled) {
  for (int k = 1; k <= 8; ++k) {
    const RandomRig rig(12, k, 2000, scaled, 17u + static_cast<uint32_t>(k));
    if (scaled) {
      ASSERT_FALSE(rig.palette.scale_shear.empty());
    }
    std::vector<float> lp(rig.positions.size()), ln(lp.size()), dp(lp.size()), dn(lp.size());
    ASSERT_TRUE(RunLbs(rig.palette.matrices, k, rig.w.joints, rig.w.weights, rig.positions, lp, rig.normals, ln));
    ASSERT_TRUE(RunDqs(rig.palette.dual_quats, rig.palette.scale_shear, k, rig.w.joints, rig.w.weights,
                       rig.positions, dp, rig.normals, dn));
    test::ErrorStats lbs_p, lbs_n, dqs_p, dqs_n;
    const size_t kk = static_cast<size_t>(k);
    for (size_t v = 0; v < rig.positions.size() / 3; ++v) {
      const auto rl = test::RefLinear(rig.transforms, &rig.w.joints[v * kk], &rig.w.weights[v * kk], k, rig.P(v), rig.N(v));
      const auto rd = test::RefDualQuat(rig.transforms, &rig.w.joints[v * kk], &rig.w.weights[v * kk], k, rig.P(v), rig.N(v));
      lbs_p.Add((At(lp, v) - rl.p).norm());
      lbs_n.Add((At(ln, v) - rl.n).norm());
      dqs_p.Add((At(dp, v) - rd.p).norm());
      dqs_n.Add((At(dn, v) - rd.n).norm());
    }
    EXPECT_LT(lbs_p.max, kKernelTol) << "k=" << k << " " << lbs_p.Summary();
    EXPECT_LT(lbs_n.max, 1e-4) << "k=" << k << " " << lbs_n.Summary();  // normals of near-singular blends
    EXPECT_LT(dqs_p.max, kKernelTol) << "k=" << k << " " << dqs_p.Summary();
    EXPECT_LT(dqs_n.max, 1e-4) << "k=" << k << " " << dqs_n.Summary();
  }
}

TEST(SkinningJobs, MatchScalarReferenceForRigidTransforms) { CheckAgainstReference(false); }
TEST(SkinningJobs, MatchScalarReferenceWithNonUniformScale) { CheckAgainstReference(true); }

TEST(SkinningJobs, TwoThreadsEqualOneThread) {
  const RandomRig rig(20, 4, 50000, true, 5);
  std::vector<float> a(rig.positions.size()), b(a.size()), na(a.size()), nb(a.size());
  for (int method = 0; method < 3; ++method) {
    for (int threads : {1, 2}) {
      std::vector<float>& out = threads == 1 ? a : b;
      std::vector<float>& nout = threads == 1 ? na : nb;
      bool ok = false;
      if (method == 0) {
        ok = RunLbs(rig.palette.matrices, 4, rig.w.joints, rig.w.weights, rig.positions, out, rig.normals, nout,
                    threads, 1000);
      } else if (method == 1) {
        ok = RunDqs(rig.palette.dual_quats, rig.palette.scale_shear, 4, rig.w.joints, rig.w.weights,
                    rig.positions, out, rig.normals, nout, threads, 1000);
      } else {
        BlendSkinningJob job = MakeBlend(rig.palette, {}, 0.3f, 4, rig.w.joints, rig.w.weights, rig.positions, out);
        job.in_normals = rig.normals;
        job.out_normals = nout;
        job.thread_count = threads;
        job.grain = 1000;
        ok = job.Run();
      }
      ASSERT_TRUE(ok);
    }
    EXPECT_EQ(a, b) << "method " << method;
    EXPECT_EQ(na, nb) << "method " << method;
  }
}

TEST(SkinningJobs, SingleInfluenceMethodsAgree) {
  const RandomRig rig(6, 1, 3000, false, 9);
  std::vector<float> r(rig.positions.size()), l(r.size()), d(r.size()), rn(r.size()), ln(r.size()), dn(r.size());
  RigidSkinningJob rigid;
  rigid.skinning_matrices = rig.palette.matrices;
  rigid.joint_indices = rig.w.joints;
  rigid.in_positions = rig.positions;
  rigid.out_positions = r;
  rigid.in_normals = rig.normals;
  rigid.out_normals = rn;
  ASSERT_TRUE(rigid.Run());
  ASSERT_TRUE(RunLbs(rig.palette.matrices, 1, rig.w.joints, rig.w.weights, rig.positions, l, rig.normals, ln));
  ASSERT_TRUE(RunDqs(rig.palette.dual_quats, {}, 1, rig.w.joints, rig.w.weights, rig.positions, d, rig.normals, dn));
  for (size_t i = 0; i < r.size(); ++i) {
    ASSERT_NEAR(r[i], l[i], 1e-5);
    ASSERT_NEAR(r[i], d[i], 1e-5);
    ASSERT_NEAR(rn[i], dn[i], 1e-5);
    ASSERT_NEAR(rn[i], ln[i], 1e-5);
  }
}

TEST(SkinningJobs, DqsIgnoresQuaternionSign) {
  RandomRig rig(8, 4, 1000, false, 3);
  std::vector<float> a(rig.positions.size()), b(a.size());
  ASSERT_TRUE(RunDqs(rig.palette.dual_quats, {}, 4, rig.w.joints, rig.w.weights, rig.positions, a));
  for (size_t j = 0; j < rig.palette.dual_quats.size(); j += 2) {
    rig.palette.dual_quats[j].real = -rig.palette.dual_quats[j].real;
    rig.palette.dual_quats[j].dual = -rig.palette.dual_quats[j].dual;
  }
  ASSERT_TRUE(RunDqs(rig.palette.dual_quats, {}, 4, rig.w.joints, rig.w.weights, rig.positions, b));
  for (size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], 1e-5);
}

// The SIMD kernels (kAuto on an AVX2 or AVX-512 CPU) against the scalar ones, on what the SIMD
// path must hand back or get right: a vertex count that is no multiple of 16, zero normals,
// unsorted weights (that group of 4 or 8 vertices goes scalar), exactly antipodal equal-weight pairs
// (the blend's real part vanishes: that vertex goes scalar), every influence count.
struct BackendCase {
  RandomRig rig;
  explicit BackendCase(int k) : rig(16, k, 2003, false, 99u + static_cast<uint32_t>(k)) {
    const size_t kk = static_cast<size_t>(k);
    for (size_t c = 0; c < 3; ++c) rig.normals[3 * 5 + c] = 0.f;  // zero normal stays zero
    if (k >= 2) {
      // Vertex 21: two joints whose dual quaternions are exact negatives, equal weights.
      rig.palette.dual_quats[15].real = -rig.palette.dual_quats[14].real;
      rig.palette.dual_quats[15].dual = -rig.palette.dual_quats[14].dual;
      for (size_t i = 0; i < kk; ++i) {
        rig.w.joints[21 * kk + i] = static_cast<uint16_t>(i % 2 == 0 ? 14 : 15);
        rig.w.weights[21 * kk + i] = i < 2 ? 0.5f : 0.f;
      }
      // Vertices 40..47: weights in increasing order (the pivot is the last influence).
      for (size_t v = 40; v < 48; ++v) std::reverse(rig.w.weights.begin() + v * kk, rig.w.weights.begin() + (v + 1) * kk);
    }
  }
};

// Largest differences between kAuto (what it runs now) and the scalar kernels on one case.
struct BackendDiff {
  double positions = 0, normals = 0;
  double position_scale = 0;  // largest |coordinate| of the scalar output
};
// method 0: LBS, 1: DQS.
BackendDiff CompareBackends(const RandomRig& rig, int k, int method) {
  const size_t n = rig.positions.size();
  std::vector<float> p[2], nn[2];
  for (int b = 0; b < 2; ++b) {
    p[b].assign(n, -1.f);
    nn[b].assign(n, -1.f);
    const SkinningBackend backend = b == 0 ? SkinningBackend::kAuto : SkinningBackend::kScalar;
    const auto run = [&](auto& job) {
      job.influences_per_vertex = k;
      job.joint_indices = rig.w.joints;
      job.joint_weights = rig.w.weights;
      job.in_positions = rig.positions;
      job.out_positions = p[b];
      job.in_normals = rig.normals;
      job.out_normals = nn[b];
      job.backend = backend;
      return job.Run();
    };
    bool ok = false;
    if (method == 0) {
      LinearSkinningJob job;
      job.skinning_matrices = rig.palette.matrices;
      ok = run(job);
    } else {
      DualQuatSkinningJob job;
      job.dual_quats = rig.palette.dual_quats;
      ok = run(job);
    }
    EXPECT_TRUE(ok) << "k=" << k << " method " << method;
  }
  BackendDiff diff;
  for (size_t i = 0; i < n; ++i) {
    EXPECT_TRUE(std::isfinite(p[0][i]) && std::isfinite(nn[0][i])) << "k=" << k << " method " << method << " at " << i / 3;
    diff.positions = std::max(diff.positions, static_cast<double>(std::abs(p[0][i] - p[1][i])));
    diff.normals = std::max(diff.normals, static_cast<double>(std::abs(nn[0][i] - nn[1][i])));
    diff.position_scale = std::max(diff.position_scale, static_cast<double>(std::abs(p[1][i])));
  }
  for (size_t axis = 0; axis < 3; ++axis) EXPECT_EQ(nn[0][3 * 5 + axis], 0.f) << "k=" << k << " method " << method;
  return diff;
}

// Positions are O(5) units: a few float ulps of difference (fused multiply-adds, another order
// of additions): at most 32 ulps of the largest coordinate (2^-23 relative each). DQS normals
// differ by the refined rsqrt's ~2^-22; LBS normals also by the cofactor of blends of random
// rotations, some near-singular (as in CheckAgainstReference, which allows 1e-4 against double
// precision).
constexpr double kSimdPositionUlps = 32;
constexpr double kSimdPositionAbs = 1e-5;
constexpr double kSimdLbsNormalTol = 5e-5;
constexpr double kSimdDqsNormalTol = 2e-6;

void ExpectKernelsMatchScalar(std::string_view target) {
  for (int k = 1; k <= kMaxInfluences; ++k) {
    const BackendCase c(k);
    for (int method = 0; method < 2; ++method) {
      const BackendDiff d = CompareBackends(c.rig, k, method);
      EXPECT_LE(d.positions, kSimdPositionUlps * std::ldexp(d.position_scale, -23))
          << target << " k=" << k << " method " << method;
      // And the absolute bound the AVX2 kernels were held to (the rig's coordinates reach about
      // 6, where 32 ulps alone would allow 2.3e-5; the kernels differ by 1.9e-6 at most).
      EXPECT_LT(d.positions, kSimdPositionAbs) << target << " k=" << k << " method " << method;
      EXPECT_LT(d.normals, method == 0 ? kSimdLbsNormalTol : kSimdDqsNormalTol) << target << " k=" << k << " method " << method;
    }
  }
}

TEST(SkinningJobs, SimdKernelsMatchScalarKernels) {
  std::printf("skinning kernels on this machine: %s\n", std::string(ActiveSkinningKernels()).c_str());
  ExpectKernelsMatchScalar(ActiveSkinningKernels());
}

// Each target this CPU runs (on an AVX-512 machine: avx3, avx2 and sse4), pinned in turn.
TEST(SkinningJobs, EachSimdTargetMatchesScalarKernels) {
  const std::vector<std::string_view> targets = AvailableSimdTargets();
  std::string list;
  for (std::string_view t : targets) list += std::string(t) + " ";
  std::printf("SIMD targets on this machine: %s\n", list.c_str());
  if (!targets.empty()) {
    EXPECT_EQ(targets.front(), ActiveSkinningKernels());
  }
  for (std::string_view t : targets) {
    ASSERT_TRUE(ForceSimdTarget(t)) << t;
    EXPECT_EQ(ActiveSkinningKernels(), t);
    ExpectKernelsMatchScalar(t);
  }
  ASSERT_TRUE(ForceSimdTarget("scalar"));
  EXPECT_EQ(ActiveSkinningKernels(), "scalar");
  EXPECT_FALSE(ForceSimdTarget("no-such-target"));
  EXPECT_EQ(ActiveSkinningKernels(), "scalar");
  ASSERT_TRUE(ForceSimdTarget(""));
  EXPECT_EQ(ActiveSkinningKernels(), targets.empty() ? std::string_view("scalar") : targets.front());
}

TEST(SkinningJobs, EmptyMeshAndPaletteRunAndDoNothing) {
  LinearSkinningJob lbs;  // every span empty
  EXPECT_TRUE(lbs.Run());
  DualQuatSkinningJob dqs;
  EXPECT_TRUE(dqs.Run());
}

TEST(SkinningJobs, ResultsDoNotDependOnGrainOrThreads) {
  const BackendCase c(4);
  const RandomRig& rig = c.rig;
  std::vector<float> ref(rig.positions.size()), out(ref.size());
  ASSERT_TRUE(RunDqs(rig.palette.dual_quats, {}, 4, rig.w.joints, rig.w.weights, rig.positions, ref, {}, {}, 1));
  for (size_t grain : {1u, 7u, 13u, 100u}) {
    for (int threads : {2, 3}) {
      ASSERT_TRUE(RunDqs(rig.palette.dual_quats, {}, 4, rig.w.joints, rig.w.weights, rig.positions, out, {}, {}, threads, grain));
      EXPECT_EQ(out, ref) << "grain " << grain << " threads " << threads;
    }
  }
}

TEST(SkinningJobs, BlendEndpointsEqualLbsAndDqs) {
  const RandomRig rig(8, 3, 1000, true, 4);
  std::vector<float> l(rig.positions.size()), d(l.size()), b0(l.size()), b1(l.size());
  ASSERT_TRUE(RunLbs(rig.palette.matrices, 3, rig.w.joints, rig.w.weights, rig.positions, l));
  ASSERT_TRUE(RunDqs(rig.palette.dual_quats, rig.palette.scale_shear, 3, rig.w.joints, rig.w.weights, rig.positions, d));
  std::vector<float> amount(rig.positions.size() / 3, 0.f);
  ASSERT_TRUE(MakeBlend(rig.palette, amount, 1.f, 3, rig.w.joints, rig.w.weights, rig.positions, b0).Run());
  ASSERT_TRUE(MakeBlend(rig.palette, {}, 1.f, 3, rig.w.joints, rig.w.weights, rig.positions, b1).Run());
  for (size_t i = 0; i < l.size(); ++i) {
    ASSERT_NEAR(b0[i], l[i], 1e-6);
    ASSERT_NEAR(b1[i], d[i], 1e-6);
  }
}

TEST(SkinningJobs, ValidateRejectsBadSpans) {
  const RandomRig rig(4, 2, 10, false, 1);
  std::vector<float> out(rig.positions.size()), short_out(rig.positions.size() - 1);
  LinearSkinningJob ok;
  ok.skinning_matrices = rig.palette.matrices;
  ok.influences_per_vertex = 2;
  ok.joint_indices = rig.w.joints;
  ok.joint_weights = rig.w.weights;
  ok.in_positions = rig.positions;
  ok.out_positions = out;
  EXPECT_TRUE(ok.Validate());
  LinearSkinningJob bad = ok;
  bad.out_positions = short_out;
  EXPECT_FALSE(bad.Validate());
  EXPECT_FALSE(bad.Run());
  bad = ok;
  bad.influences_per_vertex = 9;
  EXPECT_FALSE(bad.Validate());
  bad = ok;
  bad.skinning_matrices = bad.skinning_matrices.first(1);  // joint indices now out of range
  EXPECT_FALSE(bad.Validate());
  bad = ok;
  bad.in_normals = rig.normals;  // normals in without normals out
  EXPECT_FALSE(bad.Validate());
  EXPECT_FALSE(RunDqs(rig.palette.dual_quats, {}, 2, rig.w.joints, std::span<const float>(rig.w.weights).first(2),
                      rig.positions, out));
  RigidSkinningJob rj;  // 2 indices per vertex: wrong size
  rj.skinning_matrices = rig.palette.matrices;
  rj.joint_indices = rig.w.joints;
  rj.in_positions = rig.positions;
  rj.out_positions = out;
  EXPECT_FALSE(rj.Validate());
}

TEST(SkinningPalette, PolarDecompositionReconstructsAndIsProper) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 100; ++i) {
    Mat3 a;
    for (int c = 0; c < 9; ++c) a(c / 3, c % 3) = u(rng);
    Mat3 r, s;
    PolarDecompose(a, r, s);
    EXPECT_LT((r * s - a).norm(), 1e-12);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
    EXPECT_LT((r.transpose() * r - Mat3::Identity()).norm(), 1e-12);
    EXPECT_LT((s - s.transpose()).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace mocap::skin
