// SPDX-License-Identifier: MIT
#include "mocap/skeleton/motion_diff.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skeleton/resample.h"

namespace mocap {
namespace {

double RestDiagonal(const Skeleton& s) {
  const std::vector<Mat4> rest = RestModelTransforms(s);
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  auto add = [&](const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  for (const Mat4& m : rest) add(m.topRightCorner<3, 1>());
  for (const EndSite& e : s.end_sites) {
    const Mat4& m = rest[static_cast<size_t>(e.parent)];
    add(m.topLeftCorner<3, 3>() * e.offset + m.topRightCorner<3, 1>());
  }
  return lo.allFinite() ? (hi - lo).norm() : 0.0;
}

void ModelFromLocal(const Skeleton& s, const std::vector<Transform>& local, std::vector<Mat4>& model) {
  model.resize(local.size());
  LocalToModelJob job{s.parents, local, model};
  job.Run();
}

Quat RotationOf(const Mat4& m) {
  // Normalize columns so a uniform or axis scale does not leak into the angle.
  Mat3 r = m.topLeftCorner<3, 3>();
  for (int c = 0; c < 3; ++c) {
    const double n = r.col(c).norm();
    if (n > 0) r.col(c) /= n;
  }
  return Quat(r).normalized();
}

}  // namespace

DiffReport DiffMotions(const Motion& a, const Motion& b, const DiffOptions& options) {
  DiffReport report;
  report.extent = RestDiagonal(a.skeleton);
  report.shell_distance = options.shell_distance > 0 ? options.shell_distance : 0.02 * report.extent;

  std::unordered_map<std::string, std::string> map(options.joint_map.begin(), options.joint_map.end());
  std::vector<std::pair<int32_t, int32_t>> pairs;
  std::vector<bool> b_used(static_cast<size_t>(b.skeleton.joint_count()), false);
  for (int32_t ja = 0; ja < a.skeleton.joint_count(); ++ja) {
    const std::string& name = a.skeleton.names[static_cast<size_t>(ja)];
    auto it = map.find(name);
    const std::string& target = it != map.end() ? it->second : name;
    if (auto jb = b.skeleton.FindJoint(target)) {
      pairs.emplace_back(ja, *jb);
      b_used[static_cast<size_t>(*jb)] = true;
      JointDiff d;
      d.name_a = name;
      d.name_b = target;
      report.joints.push_back(d);
    } else {
      report.unmatched_a.push_back(name);
    }
  }
  for (int32_t jb = 0; jb < b.skeleton.joint_count(); ++jb) {
    if (!b_used[static_cast<size_t>(jb)]) report.unmatched_b.push_back(b.skeleton.names[static_cast<size_t>(jb)]);
  }

  const Clip& ca = a.clip;
  const Clip& cb = b.clip;
  const bool same_timing = ca.frame_time_s == cb.frame_time_s && ca.start_time_s == cb.start_time_s;
  report.resampled = !same_timing;
  int64_t frames = 0;
  if (same_timing) {
    frames = std::min(ca.frame_count, cb.frame_count);
  } else if (ca.frame_count > 0 && cb.frame_count > 0) {
    const double b_end = cb.start_time_s + cb.duration_s();
    for (int64_t k = 0; k < ca.frame_count; ++k) {
      const double t = ca.start_time_s + static_cast<double>(k) * ca.frame_time_s;
      if (t < cb.start_time_s - 1e-9 || t > b_end + 1e-9) {
        if (frames > 0) break;
        continue;
      }
      ++frames;
    }
  }
  report.frames_compared = frames;

  std::vector<Transform> local_a(static_cast<size_t>(a.skeleton.joint_count()));
  std::vector<Transform> local_b(static_cast<size_t>(b.skeleton.joint_count()));
  std::vector<Mat4> model_a, model_b;
  std::vector<double> sum(pairs.size(), 0.0);
  std::vector<double> worst_score(pairs.size(), -1.0);
  const ResampleOptions sample;
  int64_t compared = 0;
  for (int64_t k = 0; k < ca.frame_count && compared < frames; ++k) {
    const double t = ca.start_time_s + static_cast<double>(k) * ca.frame_time_s;
    if (same_timing) {
      for (int32_t j = 0; j < b.skeleton.joint_count(); ++j) local_b[static_cast<size_t>(j)] = cb.Local(k, j);
    } else {
      if (t < cb.start_time_s - 1e-9 || t > cb.start_time_s + cb.duration_s() + 1e-9) continue;
      SampleLocalPose(cb, t, sample, local_b);
    }
    for (int32_t j = 0; j < a.skeleton.joint_count(); ++j) local_a[static_cast<size_t>(j)] = ca.Local(k, j);
    ModelFromLocal(a.skeleton, local_a, model_a);
    ModelFromLocal(b.skeleton, local_b, model_b);
    for (size_t p = 0; p < pairs.size(); ++p) {
      const Mat4& ma = model_a[static_cast<size_t>(pairs[p].first)];
      const Mat4& mb = model_b[static_cast<size_t>(pairs[p].second)];
      JointDiff& d = report.joints[p];
      const double pos = (ma.topRightCorner<3, 1>() - mb.topRightCorner<3, 1>()).norm();
      const double world_deg = RotationAngle(RotationOf(ma), RotationOf(mb)) * kRadToDeg;
      const double local_deg =
          RotationAngle(local_a[static_cast<size_t>(pairs[p].first)].rotation, local_b[static_cast<size_t>(pairs[p].second)].rotation) *
          kRadToDeg;
      double vv = 0;
      for (int axis = 0; axis < 3; ++axis) {
        Eigen::Vector4d v = Eigen::Vector4d::Zero();
        v[axis] = report.shell_distance;
        v[3] = 1;
        vv = std::max(vv, (ma * v - mb * v).head<3>().norm());
      }
      d.max_position = std::max(d.max_position, pos);
      d.max_world_rotation_deg = std::max(d.max_world_rotation_deg, world_deg);
      d.max_local_rotation_deg = std::max(d.max_local_rotation_deg, local_deg);
      d.max_virtual_vertex = std::max(d.max_virtual_vertex, vv);
      const double score = pos + world_deg;
      if (score > worst_score[p]) {
        worst_score[p] = score;
        d.worst_frame = k;
      }
      sum[p] += pos;
    }
    ++compared;
  }
  report.frames_compared = compared;
  double worst_local = -1, worst_pos = -1;
  std::string by_pos;
  for (size_t p = 0; p < pairs.size(); ++p) {
    JointDiff& d = report.joints[p];
    d.mean_position = compared ? sum[p] / static_cast<double>(compared) : 0;
    report.max_position = std::max(report.max_position, d.max_position);
    report.max_world_rotation_deg = std::max(report.max_world_rotation_deg, d.max_world_rotation_deg);
    report.max_local_rotation_deg = std::max(report.max_local_rotation_deg, d.max_local_rotation_deg);
    report.max_virtual_vertex = std::max(report.max_virtual_vertex, d.max_virtual_vertex);
    if (d.max_local_rotation_deg > worst_local) {
      worst_local = d.max_local_rotation_deg;
      report.worst_joint = d.name_a;
    }
    if (d.max_position > worst_pos) {
      worst_pos = d.max_position;
      by_pos = d.name_a;
    }
  }
  if (worst_local <= 0) report.worst_joint = worst_pos > 0 ? by_pos : std::string();
  return report;
}

}  // namespace mocap
