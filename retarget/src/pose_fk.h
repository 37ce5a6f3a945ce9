// SPDX-License-Identifier: MIT
// Quaternion forward kinematics for one frame (private). Scales are treated as uniform (the
// mean of the three factors), which is what humanoid rigs use.
#pragma once

#include <cstdint>
#include <vector>

#include "mocap/skeleton/clip.h"

namespace mocap::retarget::internal {

struct WorldPose {
  std::vector<Quat> rotation;   // model_from_joint rotation
  std::vector<Vec3> position;   // joint origin, model space
  std::vector<double> scale;    // accumulated uniform scale (applies to the joint's children)
  void Resize(size_t n) {
    rotation.resize(n);
    position.resize(n);
    scale.resize(n);
  }
};

inline double UniformScale(const Vec3& s) { return (s.x() + s.y() + s.z()) / 3.0; }

// FK of frame `frame` of `clip` (frame < 0: the skeleton's rest pose).
inline void ComputeWorldPose(const Skeleton& skeleton, const Clip* clip, int64_t frame, WorldPose& out) {
  const int32_t n = skeleton.joint_count();
  out.Resize(static_cast<size_t>(n));
  for (int32_t j = 0; j < n; ++j) {
    const size_t k = static_cast<size_t>(j);
    Quat r;
    Vec3 t;
    double s;
    if (clip && frame >= 0) {
      const size_t i = clip->index(frame, j);
      r = clip->rotations[i];
      t = clip->translation(frame, j);
      s = clip->has_scales() ? UniformScale(clip->scales[i]) : UniformScale(skeleton.rest_local[k].scale);
    } else {
      r = skeleton.rest_local[k].rotation;
      t = skeleton.rest_local[k].translation;
      s = UniformScale(skeleton.rest_local[k].scale);
    }
    const int32_t p = skeleton.parents[k];
    if (p < 0) {
      out.rotation[k] = r;
      out.position[k] = t;
      out.scale[k] = s;
    } else {
      const size_t q = static_cast<size_t>(p);
      out.rotation[k] = out.rotation[q] * r;
      out.position[k] = out.position[q] + out.rotation[q] * (out.scale[q] * t);
      out.scale[k] = out.scale[q] * s;
    }
  }
}

}  // namespace mocap::retarget::internal
