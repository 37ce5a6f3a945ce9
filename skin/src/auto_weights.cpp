// SPDX-License-Identifier: MIT
#include "mocap/skin/auto_weights.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "parallel.h"

namespace mocap::skin {

std::vector<BoneSegment> BoneSegments(const Skeleton& skeleton, std::span<const Mat4> model_from_joint) {
  std::vector<BoneSegment> out;
  const size_t n = std::min(static_cast<size_t>(skeleton.joint_count()), model_from_joint.size());
  std::vector<int> owned(n, 0);
  const auto origin = [&](size_t j) -> Vec3 { return model_from_joint[j].topRightCorner<3, 1>(); };
  for (size_t j = 0; j < n; ++j) {
    const int32_t p = skeleton.parents[j];
    if (p >= 0 && static_cast<size_t>(p) < n) {
      out.push_back({p, origin(static_cast<size_t>(p)), origin(j)});
      ++owned[static_cast<size_t>(p)];
    }
  }
  for (const EndSite& e : skeleton.end_sites) {
    if (e.parent < 0 || static_cast<size_t>(e.parent) >= n) continue;
    const Mat4& m = model_from_joint[static_cast<size_t>(e.parent)];
    out.push_back({e.parent, origin(static_cast<size_t>(e.parent)),
                   Vec3(m.topLeftCorner<3, 3>() * e.offset + m.topRightCorner<3, 1>())});
    ++owned[static_cast<size_t>(e.parent)];
  }
  for (size_t j = 0; j < n; ++j) {
    if (owned[j] == 0) out.push_back({static_cast<int32_t>(j), origin(j), origin(j)});
  }
  return out;
}

double DistanceToSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

namespace {

int32_t MaxJoint(std::span<const BoneSegment> segments) {
  int32_t m = -1;
  for (const auto& s : segments) m = std::max(m, s.joint);
  return m;
}

}  // namespace

FixedInfluences AutoRigidWeights(const Mesh& mesh, std::span<const BoneSegment> segments) {
  FixedInfluences out;
  out.influences_per_vertex = 1;
  const size_t n = mesh.vertex_count();
  out.joints.assign(n, 0);
  out.weights.assign(n, segments.empty() ? 0.f : 1.f);
  for (size_t v = 0; v < n && !segments.empty(); ++v) {
    const Vec3 p(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
    double best = std::numeric_limits<double>::infinity();
    for (const auto& s : segments) {
      const double d = DistanceToSegment(p, s.a, s.b);
      if (d < best) {
        best = d;
        out.joints[v] = static_cast<uint16_t>(s.joint);
      }
    }
  }
  return out;
}

FixedInfluences AutoSmoothWeights(const Mesh& mesh, std::span<const BoneSegment> segments,
                                  const AutoWeightOptions& options) {
  FixedInfluences out;
  const int joints = MaxJoint(segments) + 1;
  const int k = std::clamp(options.influences, 1, 8);
  out.influences_per_vertex = k;
  const size_t n = mesh.vertex_count();
  const size_t kk = static_cast<size_t>(k);
  out.joints.assign(n * kk, 0);
  out.weights.assign(n * kk, 0.f);
  if (joints <= 0) return out;
  internal::ParallelRanges(n, options.thread_count, 1024, [&](size_t begin, size_t end) {
    std::vector<double> dist(static_cast<size_t>(joints));
    std::vector<int32_t> order(static_cast<size_t>(joints));
    for (size_t v = begin; v < end; ++v) {
      const Vec3 p(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
      std::fill(dist.begin(), dist.end(), std::numeric_limits<double>::infinity());
      for (const auto& s : segments) {
        double& d = dist[static_cast<size_t>(s.joint)];
        d = std::min(d, DistanceToSegment(p, s.a, s.b));
      }
      for (int32_t j = 0; j < joints; ++j) order[static_cast<size_t>(j)] = j;
      const size_t take = std::min(kk, static_cast<size_t>(joints));
      std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(take), order.end(),
                        [&](int32_t a, int32_t b) {
                          const double da = dist[static_cast<size_t>(a)], db = dist[static_cast<size_t>(b)];
                          return da != db ? da < db : a < b;
                        });
      double sum = 0;
      double raw[8] = {};
      for (size_t i = 0; i < take; ++i) {
        const double d = dist[static_cast<size_t>(order[i])];
        raw[i] = std::isfinite(d) ? 1.0 / std::pow(std::max(d, options.epsilon), options.power) : 0.0;
        sum += raw[i];
      }
      for (size_t i = 0; i < take && sum > 0; ++i) {
        out.joints[v * kk + i] = static_cast<uint16_t>(order[i]);
        out.weights[v * kk + i] = static_cast<float>(raw[i] / sum);
      }
    }
  });
  return out;
}

SkinBinding BindToSkeleton(const Skeleton& skeleton, std::span<const Mat4> bind_model_from_joint,
                           const FixedInfluences& weights) {
  SkinBinding b;
  const size_t n = std::min(static_cast<size_t>(skeleton.joint_count()), bind_model_from_joint.size());
  b.joints.resize(n);
  b.inverse_bind.resize(n);
  for (size_t j = 0; j < n; ++j) {
    b.joints[j] = static_cast<int32_t>(j);
    b.inverse_bind[j] = bind_model_from_joint[j].inverse();
  }
  b.influences = ToVariable(weights);
  return b;
}

}  // namespace mocap::skin
