// SPDX-License-Identifier: MIT
#include "mocap/skeleton/local_to_model_job.h"

#include <algorithm>
#include <cmath>

namespace mocap {

bool LocalToModelJob::Validate() const {
  if (local.size() != parents.size() || model.size() != parents.size()) return false;
  for (size_t j = 0; j < parents.size(); ++j) {
    if (parents[j] < -1 || parents[j] >= static_cast<int32_t>(j)) return false;
  }
  return true;
}

bool LocalToModelJob::Run() const {
  if (!Validate()) return false;
  for (size_t j = 0; j < parents.size(); ++j) {
    const Mat4 parent_from_joint = local[j].ToMatrix();
    const int32_t p = parents[j];
    model[j] = p < 0 ? parent_from_joint : Mat4(model[static_cast<size_t>(p)] * parent_from_joint);
  }
  return true;
}

std::vector<Mat4> RestModelTransforms(const Skeleton& skeleton) {
  std::vector<Mat4> model(static_cast<size_t>(skeleton.joint_count()));
  LocalToModelJob job{skeleton.parents, skeleton.rest_local, model};
  job.Run();
  return model;
}

std::vector<Vec3> PosePoints(const Skeleton& skeleton, std::span<const Mat4> model, std::span<const uint8_t> joints) {
  std::vector<Vec3> points;
  points.reserve(model.size() + skeleton.end_sites.size());
  const auto flagged = [&](size_t j) { return j < model.size() && (joints.empty() || (j < joints.size() && joints[j])); };
  for (size_t j = 0; j < model.size(); ++j) {
    if (flagged(j)) points.push_back(model[j].topRightCorner<3, 1>());
  }
  for (const EndSite& e : skeleton.end_sites) {
    const size_t j = static_cast<size_t>(e.parent);
    if (flagged(j)) points.push_back(model[j].topLeftCorner<3, 3>() * e.offset + model[j].topRightCorner<3, 1>());
  }
  return points;
}

std::vector<Mat4> AnimatedModelTransforms(const Skeleton& skeleton, const Clip& clip, int64_t first, int64_t last) {
  const size_t joints = static_cast<size_t>(skeleton.joint_count());
  first = std::clamp<int64_t>(first, 0, clip.frame_count);
  last = std::clamp<int64_t>(last, first, clip.frame_count);
  std::vector<Mat4> out(static_cast<size_t>(last - first) * joints);
  std::vector<Transform> local(joints);
  for (int64_t f = first; f < last; ++f) {
    for (size_t j = 0; j < joints; ++j) local[j] = clip.Local(f, static_cast<int32_t>(j));
    LocalToModelJob job{skeleton.parents, local,
                        std::span<Mat4>(out.data() + static_cast<size_t>(f - first) * joints, joints)};
    job.Run();
  }
  return out;
}

void FramePositions(const Skeleton& skeleton, const Clip& clip, int64_t frame, std::vector<Vec3>& joints,
                    std::vector<Vec3>& end_sites) {
  const std::vector<Mat4> model = AnimatedModelTransforms(skeleton, clip, frame, frame + 1);
  joints.resize(model.size());
  for (size_t j = 0; j < model.size(); ++j) joints[j] = model[j].topRightCorner<3, 1>();
  end_sites.resize(skeleton.end_sites.size());
  for (size_t e = 0; e < skeleton.end_sites.size(); ++e) {
    const EndSite& site = skeleton.end_sites[e];
    const Mat4& m = model[static_cast<size_t>(site.parent)];
    end_sites[e] = m.topLeftCorner<3, 3>() * site.offset + m.topRightCorner<3, 1>();
  }
}

Extent MotionExtent(const Skeleton& skeleton, const Clip& clip, std::span<const int64_t> frames) {
  Extent extent;
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  std::vector<Vec3> joints, sites;
  auto visit = [&](int64_t f) {
    FramePositions(skeleton, clip, f, joints, sites);
    for (const auto* list : {&joints, &sites}) {
      for (const Vec3& p : *list) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
        extent.largest_abs_coordinate = std::max(extent.largest_abs_coordinate, p.cwiseAbs().maxCoeff());
      }
    }
  };
  if (frames.empty()) {
    for (int64_t f = 0; f < clip.frame_count; ++f) visit(f);
  } else {
    for (int64_t f : frames) visit(f);
  }
  if (lo.allFinite() && hi.allFinite()) extent.diagonal = (hi - lo).norm();
  return extent;
}

}  // namespace mocap
