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

// Pairs each joint of A with B's joint of the same name (or its name in the joint map); the
// report gets one JointDiff per pair and the names left unmatched on each side.
std::vector<std::pair<int32_t, int32_t>> MatchJoints(const Skeleton& a, const Skeleton& b, const DiffOptions& options,
                                                     DiffReport& report) {
  std::unordered_map<std::string, std::string> map(options.joint_map.begin(), options.joint_map.end());
  std::vector<std::pair<int32_t, int32_t>> pairs;
  std::vector<bool> b_used(static_cast<size_t>(b.joint_count()), false);
  for (int32_t ja = 0; ja < a.joint_count(); ++ja) {
    const std::string& name = a.names[static_cast<size_t>(ja)];
    auto it = map.find(name);
    const std::string& target = it != map.end() ? it->second : name;
    if (auto jb = b.FindJoint(target)) {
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
  for (int32_t jb = 0; jb < b.joint_count(); ++jb) {
    if (!b_used[static_cast<size_t>(jb)]) report.unmatched_b.push_back(b.names[static_cast<size_t>(jb)]);
  }
  return pairs;
}

// Whether A's frame time `t` lies within B's clip (1e-9 s of slack at both ends).
bool WithinClip(const Clip& clip, double t) {
  return t >= clip.start_time_s - 1e-9 && t <= clip.start_time_s + clip.duration_s() + 1e-9;
}

// How many of A's frames can be compared: all common frames when the timings agree, else the
// first run of A's frame times that fall within B's clip.
int64_t ComparableFrames(const Clip& ca, const Clip& cb, bool same_timing) {
  if (same_timing) return std::min(ca.frame_count, cb.frame_count);
  int64_t frames = 0;
  if (ca.frame_count <= 0 || cb.frame_count <= 0) return 0;
  for (int64_t k = 0; k < ca.frame_count; ++k) {
    if (!WithinClip(cb, ca.start_time_s + static_cast<double>(k) * ca.frame_time_s)) {
      if (frames > 0) break;
      continue;
    }
    ++frames;
  }
  return frames;
}

// The errors of one joint pair on one frame, folded into its JointDiff.
struct PairErrors {
  double position = 0, world_deg = 0, local_deg = 0, virtual_vertex = 0;  // units, degrees, degrees, units
};

PairErrors MeasurePair(const Mat4& ma, const Mat4& mb, const Quat& local_a, const Quat& local_b, double shell) {
  PairErrors e;
  e.position = (ma.topRightCorner<3, 1>() - mb.topRightCorner<3, 1>()).norm();
  e.world_deg = RotationAngle(RotationOf(ma), RotationOf(mb)) * kRadToDeg;
  e.local_deg = RotationAngle(local_a, local_b) * kRadToDeg;
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::Vector4d v = Eigen::Vector4d::Zero();
    v[axis] = shell;
    v[3] = 1;
    e.virtual_vertex = std::max(e.virtual_vertex, (ma * v - mb * v).head<3>().norm());
  }
  return e;
}

// Maxima over the pairs, and the worst joint: by local rotation, else by position.
void Summarize(const std::vector<double>& position_sums, int64_t compared, DiffReport& report) {
  double worst_local = -1, worst_pos = -1;
  std::string by_pos;
  for (size_t p = 0; p < report.joints.size(); ++p) {
    JointDiff& d = report.joints[p];
    d.mean_position = compared ? position_sums[p] / static_cast<double>(compared) : 0;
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
}

}  // namespace

DiffReport DiffMotions(const Motion& a, const Motion& b, const DiffOptions& options) {
  DiffReport report;
  report.extent = RestDiagonal(a.skeleton);
  report.shell_distance = options.shell_distance > 0 ? options.shell_distance : 0.02 * report.extent;
  const std::vector<std::pair<int32_t, int32_t>> pairs = MatchJoints(a.skeleton, b.skeleton, options, report);

  const Clip& ca = a.clip;
  const Clip& cb = b.clip;
  const bool same_timing = ca.frame_time_s == cb.frame_time_s && ca.start_time_s == cb.start_time_s;
  report.resampled = !same_timing;
  const int64_t frames = ComparableFrames(ca, cb, same_timing);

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
      if (!WithinClip(cb, t)) continue;
      SampleLocalPose(cb, t, sample, local_b);
    }
    for (int32_t j = 0; j < a.skeleton.joint_count(); ++j) local_a[static_cast<size_t>(j)] = ca.Local(k, j);
    ModelFromLocal(a.skeleton, local_a, model_a);
    ModelFromLocal(b.skeleton, local_b, model_b);
    for (size_t p = 0; p < pairs.size(); ++p) {
      const auto [ja, jb] = pairs[p];
      const PairErrors e = MeasurePair(model_a[static_cast<size_t>(ja)], model_b[static_cast<size_t>(jb)],
                                       local_a[static_cast<size_t>(ja)].rotation,
                                       local_b[static_cast<size_t>(jb)].rotation, report.shell_distance);
      JointDiff& d = report.joints[p];
      d.max_position = std::max(d.max_position, e.position);
      d.max_world_rotation_deg = std::max(d.max_world_rotation_deg, e.world_deg);
      d.max_local_rotation_deg = std::max(d.max_local_rotation_deg, e.local_deg);
      d.max_virtual_vertex = std::max(d.max_virtual_vertex, e.virtual_vertex);
      const double score = e.position + e.world_deg;
      if (score > worst_score[p]) {
        worst_score[p] = score;
        d.worst_frame = k;
      }
      sum[p] += e.position;
    }
    ++compared;
  }
  report.frames_compared = compared;
  Summarize(sum, compared, report);
  return report;
}

}  // namespace mocap
