// SPDX-License-Identifier: MIT
#include "mocap/skeleton/clip.h"

#include <cmath>

#include "mocap/base/huge_pages.h"

namespace mocap {

Clip Clip::Sized(const Skeleton& skeleton, int64_t frame_count, double frame_time_s) {
  Clip clip;
  clip.joint_count = skeleton.joint_count();
  clip.frame_count = frame_count;
  clip.frame_time_s = frame_time_s;
  clip.rate = DetectFrameRate(frame_time_s);
  const size_t n = static_cast<size_t>(frame_count) * static_cast<size_t>(clip.joint_count);
  // In huge pages: every value is written once, by the caller; a long clip in 4 KiB pages spent
  // most of its time in page faults (a 74 000-frame, 31-joint clip: 123 MiB, about 250 ms on a
  // 2-core VM).
  clip.rotations.reserve(n);
  AdviseHugePages(clip.rotations.data(), n * sizeof(Quat));
  clip.rotations.resize(n);  // Eigen's default construction leaves the values unset
  clip.translations.reserve(n);
  AdviseHugePages(clip.translations.data(), n * sizeof(Vec3));
  clip.translations.resize(n);
  clip.translation_animated.assign(static_cast<size_t>(clip.joint_count), 0);
  return clip;
}

Clip Clip::AtRest(const Skeleton& skeleton, int64_t frame_count, double frame_time_s) {
  Clip clip = Sized(skeleton, frame_count, frame_time_s);
  for (int64_t f = 0; f < frame_count; ++f) {
    for (int32_t j = 0; j < clip.joint_count; ++j) {
      clip.rotations[clip.index(f, j)] = skeleton.rest_local[static_cast<size_t>(j)].rotation;
      clip.translations[clip.index(f, j)] = skeleton.rest_local[static_cast<size_t>(j)].translation;
    }
  }
  return clip;
}

Transform Clip::Local(int64_t frame, int32_t joint) const {
  Transform t;
  const size_t i = index(frame, joint);
  t.rotation = rotations[i];
  t.translation = translations[i];
  if (has_scales()) t.scale = scales[i];
  return t;
}

void Clip::MakeHemisphereContinuous() {
  for (int64_t f = 1; f < frame_count; ++f) {
    for (int32_t j = 0; j < joint_count; ++j) {
      Quat& q = rotations[index(f, j)];
      q = SameHemisphere(q, rotations[index(f - 1, j)]);
    }
  }
}

void Clip::KeepFrames(int64_t first, int64_t last) {
  if (first < 0) first = 0;
  if (last > frame_count) last = frame_count;
  if (last < first) last = first;
  const size_t begin = index(first, 0), end = index(last, 0);
  auto keep = [&](auto& v) {
    if (v.empty()) return;
    v.erase(v.begin() + static_cast<std::ptrdiff_t>(end), v.end());
    v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(begin));
  };
  keep(rotations);
  keep(translations);
  keep(scales);
  start_time_s += static_cast<double>(first) * frame_time_s;
  frame_count = last - first;
}

std::string Clip::Validate(const Skeleton& skeleton) const {
  if (joint_count != skeleton.joint_count()) return "clip joint count differs from the skeleton's";
  const size_t n = static_cast<size_t>(frame_count) * static_cast<size_t>(joint_count);
  if (frame_count < 0 || rotations.size() != n || translations.size() != n) return "clip track sizes are inconsistent";
  if (!scales.empty() && scales.size() != n) return "clip scale track has the wrong size";
  if (translation_animated.size() != static_cast<size_t>(joint_count)) return "clip translation flags have the wrong size";
  if (frame_count > 0 && !(frame_time_s > 0.0 && std::isfinite(frame_time_s))) return "clip frame time is not positive";
  for (size_t i = 0; i < n; ++i) {
    if (!rotations[i].coeffs().allFinite() || !translations[i].allFinite()) return "clip has non-finite values";
    if (std::abs(rotations[i].squaredNorm() - 1.0) > 1e-6) return "clip has a non-unit rotation";
  }
  return {};
}

}  // namespace mocap
