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
  for (const Vec3& p : PosePoints(s, rest)) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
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

double FrameTime(const Clip& clip, int64_t k) { return clip.start_time_s + static_cast<double>(k) * clip.frame_time_s; }

// One compared time: the frame of each side there, or -1 where that side is interpolated.
struct CommonTime {
  double t = 0;
  int64_t frame_a = -1, frame_b = -1;
};

// The union of both clips' frame times inside the overlap of their ranges (each widened by
// `same`), in time order; times of A and B closer than `same` are one entry with both frames.
// Symmetric: swapping the clips swaps frame_a and frame_b and nothing else (`t` is A's time
// where A has a frame).
std::vector<CommonTime> UnionOfFrameTimes(const Clip& ca, const Clip& cb, double same) {
  std::vector<CommonTime> out;
  if (ca.frame_count <= 0 || cb.frame_count <= 0) return out;
  const double lo = std::max(ca.start_time_s, cb.start_time_s) - same;
  const double hi = std::min(ca.start_time_s + ca.duration_s(), cb.start_time_s + cb.duration_s()) + same;
  auto inside = [&](const Clip& c, int64_t k) { return k < c.frame_count && FrameTime(c, k) >= lo && FrameTime(c, k) <= hi; };
  int64_t i = 0, j = 0;
  while (i < ca.frame_count && FrameTime(ca, i) < lo) ++i;
  while (j < cb.frame_count && FrameTime(cb, j) < lo) ++j;
  while (inside(ca, i) || inside(cb, j)) {
    const bool has_a = inside(ca, i), has_b = inside(cb, j);
    const double ta = has_a ? FrameTime(ca, i) : INFINITY, tb = has_b ? FrameTime(cb, j) : INFINITY;
    if (has_a && has_b && std::abs(ta - tb) <= same) {
      out.push_back({ta, i++, j++});
    } else if (ta < tb) {
      out.push_back({ta, i++, -1});
    } else {
      out.push_back({tb, -1, j++});
    }
  }
  return out;
}

// Times closer than this are one time: kDiffSameTimeFraction of the smaller frame time (of a
// clip with more than one frame; a nanosecond when neither has two).
double SameTimeWindow(const Clip& ca, const Clip& cb) {
  double smallest = INFINITY;
  for (const Clip* c : {&ca, &cb}) {
    if (c->frame_count > 1 && c->frame_time_s > 0) smallest = std::min(smallest, c->frame_time_s);
  }
  return std::isfinite(smallest) ? kDiffSameTimeFraction * smallest : 1e-9;
}

// Local transforms of every joint of `clip` at a compared time: its own frame when it has one
// there, else interpolated (slerp, linear).
void PoseAt(const Clip& clip, int64_t frame, double t, std::vector<Transform>& local) {
  if (frame < 0) {
    SampleLocalPose(clip, t, ResampleOptions{}, local);
    return;
  }
  for (int32_t j = 0; j < clip.joint_count; ++j) local[static_cast<size_t>(j)] = clip.Local(frame, j);
}

// A's frame nearest to time t.
int64_t NearestFrame(const Clip& clip, double t) {
  if (clip.frame_count <= 1 || !(clip.frame_time_s > 0)) return 0;
  const double k = std::round((t - clip.start_time_s) / clip.frame_time_s);
  return static_cast<int64_t>(std::clamp(k, 0.0, static_cast<double>(clip.frame_count - 1)));
}

// The errors of one joint pair on one frame, folded into its JointDiff.
struct PairErrors {
  double position = 0, world_deg = 0, local_deg = 0, virtual_vertex = 0;  // units, degrees, degrees, units
};

// Position, world rotation and virtual-vertex errors of one pair; the local error is filled in
// by the caller (it needs the pair's matched ancestor).
PairErrors MeasurePair(const Mat4& ma, const Mat4& mb, const Quat& world_a, const Quat& world_b, double shell) {
  PairErrors e;
  e.position = (ma.topRightCorner<3, 1>() - mb.topRightCorner<3, 1>()).norm();
  e.world_deg = RotationAngle(world_a, world_b) * kRadToDeg;
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::Vector4d v = Eigen::Vector4d::Zero();
    v[axis] = shell;
    v[3] = 1;
    e.virtual_vertex = std::max(e.virtual_vertex, (ma * v - mb * v).head<3>().norm());
  }
  return e;
}

// For each pair, the pair of its nearest matched ancestor in A (-1: none). The local rotation
// compared is the rotation relative to that ancestor on both sides: the joint's own local
// rotation when the hierarchies agree, and still comparable when one side has extra joints in
// between (an ASF's "root" above the bone of a BVH's root joint).
std::vector<int32_t> MatchedAncestors(const Skeleton& a, const std::vector<std::pair<int32_t, int32_t>>& pairs) {
  std::vector<int32_t> pair_of_a(static_cast<size_t>(a.joint_count()), -1);
  for (size_t p = 0; p < pairs.size(); ++p) pair_of_a[static_cast<size_t>(pairs[p].first)] = static_cast<int32_t>(p);
  std::vector<int32_t> out(pairs.size(), -1);
  for (size_t p = 0; p < pairs.size(); ++p) {
    for (int32_t j = a.parents[static_cast<size_t>(pairs[p].first)]; j >= 0; j = a.parents[static_cast<size_t>(j)]) {
      if (pair_of_a[static_cast<size_t>(j)] >= 0) {
        out[p] = pair_of_a[static_cast<size_t>(j)];
        break;
      }
    }
  }
  return out;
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
  const std::vector<CommonTime> times = UnionOfFrameTimes(ca, cb, SameTimeWindow(ca, cb));
  if (!times.empty()) {
    report.overlap_start_s = times.front().t;
    report.overlap_end_s = times.back().t;
  }

  std::vector<Transform> local_a(static_cast<size_t>(a.skeleton.joint_count()));
  std::vector<Transform> local_b(static_cast<size_t>(b.skeleton.joint_count()));
  std::vector<Mat4> model_a, model_b;
  std::vector<double> sum(pairs.size(), 0.0);
  std::vector<double> worst_score(pairs.size(), -1.0);
  const std::vector<int32_t> ancestor = MatchedAncestors(a.skeleton, pairs);
  std::vector<Quat> world_a(pairs.size()), world_b(pairs.size());
  int64_t compared = 0;
  for (const CommonTime& c : times) {
    PoseAt(ca, c.frame_a, c.t, local_a);
    PoseAt(cb, c.frame_b, c.t, local_b);
    report.interpolated_a += c.frame_a < 0;
    report.interpolated_b += c.frame_b < 0;
    ModelFromLocal(a.skeleton, local_a, model_a);
    ModelFromLocal(b.skeleton, local_b, model_b);
    for (size_t p = 0; p < pairs.size(); ++p) {
      world_a[p] = RotationOf(model_a[static_cast<size_t>(pairs[p].first)]);
      world_b[p] = RotationOf(model_b[static_cast<size_t>(pairs[p].second)]);
    }
    for (size_t p = 0; p < pairs.size(); ++p) {
      const auto [ja, jb] = pairs[p];
      PairErrors e = MeasurePair(model_a[static_cast<size_t>(ja)], model_b[static_cast<size_t>(jb)], world_a[p], world_b[p],
                                 report.shell_distance);
      const int32_t up = ancestor[p];
      e.local_deg = up < 0 ? e.world_deg
                           : RotationAngle(world_a[static_cast<size_t>(up)].conjugate() * world_a[p],
                                           world_b[static_cast<size_t>(up)].conjugate() * world_b[p]) *
                                 kRadToDeg;
      JointDiff& d = report.joints[p];
      d.max_position = std::max(d.max_position, e.position);
      d.max_world_rotation_deg = std::max(d.max_world_rotation_deg, e.world_deg);
      d.max_local_rotation_deg = std::max(d.max_local_rotation_deg, e.local_deg);
      d.max_virtual_vertex = std::max(d.max_virtual_vertex, e.virtual_vertex);
      const double score = e.position + e.world_deg;
      if (score > worst_score[p]) {
        worst_score[p] = score;
        d.worst_time_s = c.t;
        d.worst_frame = c.frame_a >= 0 ? c.frame_a : NearestFrame(ca, c.t);
      }
      sum[p] += e.position;
    }
    ++compared;
  }
  report.resampled = report.interpolated_a + report.interpolated_b > 0;
  report.frames_compared = compared;
  Summarize(sum, compared, report);
  return report;
}

}  // namespace mocap
