// SPDX-License-Identifier: MIT
#include "mocap/skeleton/clip.h"

#include <cmath>

#include "mocap/base/huge_pages.h"

namespace mocap {

namespace {

// A vector of n values in huge pages, not written (Eigen's default construction leaves them
// unset): every value is written once, by the caller; a long clip in 4 KiB pages spent most of
// its time in page faults (a 74 000-frame, 31-joint clip: 123 MiB, about 250 ms on a 2-core VM).
template <typename T>
void SizeUnwritten(std::vector<T>& v, size_t n) {
  v.reserve(n);
  AdviseHugePages(v.data(), n * sizeof(T));
  v.resize(n);
}

}  // namespace

Clip Clip::Sized(const Skeleton& skeleton, int64_t frame_count, double frame_time_s, std::span<const uint8_t> animated) {
  Clip clip;
  clip.joint_count = skeleton.joint_count();
  clip.frame_count = frame_count;
  clip.frame_time_s = frame_time_s;
  clip.rate = DetectFrameRate(frame_time_s);
  const auto joints = static_cast<size_t>(clip.joint_count);
  clip.translation_animated.assign(joints, 0);
  clip.translation_track.assign(joints, -1);
  clip.static_translations.resize(joints);
  for (size_t j = 0; j < joints; ++j) {
    clip.static_translations[j] = skeleton.rest_local[j].translation;
    if (j < animated.size() && animated[j]) {
      clip.translation_animated[j] = 1;
      clip.translation_track[j] = clip.translation_track_count++;
    }
  }
  const auto frames = static_cast<size_t>(frame_count);
  SizeUnwritten(clip.rotations, frames * joints);
  SizeUnwritten(clip.translation_keys, frames * static_cast<size_t>(clip.translation_track_count));
  return clip;
}

Clip Clip::AtRest(const Skeleton& skeleton, int64_t frame_count, double frame_time_s) {
  Clip clip = Sized(skeleton, frame_count, frame_time_s, {});
  clip.TrackAllTranslations();  // the keys at the static (rest) translations
  for (int64_t f = 0; f < frame_count; ++f) {
    for (int32_t j = 0; j < clip.joint_count; ++j) clip.rotations[clip.index(f, j)] = skeleton.rest_local[static_cast<size_t>(j)].rotation;
  }
  return clip;
}

void Clip::TrackAllTranslations() {
  if (translation_track_count == joint_count) return;
  std::vector<Vec3> keys;
  SizeUnwritten(keys, static_cast<size_t>(frame_count) * static_cast<size_t>(joint_count));
  for (int64_t f = 0; f < frame_count; ++f) TranslationsAt(f, std::span(keys).subspan(index(f, 0), static_cast<size_t>(joint_count)));
  translation_keys = std::move(keys);
  for (int32_t j = 0; j < joint_count; ++j) translation_track[static_cast<size_t>(j)] = j;
  translation_track_count = joint_count;
}

void Clip::TranslationsAt(int64_t frame, std::span<Vec3> out) const {
  for (int32_t j = 0; j < joint_count; ++j) out[static_cast<size_t>(j)] = translation(frame, j);
}

Transform Clip::Local(int64_t frame, int32_t joint) const {
  Transform t;
  const size_t i = index(frame, joint);
  t.rotation = rotations[i];
  t.translation = translation(frame, joint);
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
  auto keep = [&](auto& v, size_t begin, size_t end) {
    if (v.empty()) return;
    v.erase(v.begin() + static_cast<std::ptrdiff_t>(end), v.end());
    v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(begin));
  };
  keep(rotations, index(first, 0), index(last, 0));
  keep(translation_keys, translation_index(first, 0), translation_index(last, 0));
  keep(scales, index(first, 0), index(last, 0));
  start_time_s += static_cast<double>(first) * frame_time_s;
  frame_count = last - first;
}

std::string Clip::Validate(const Skeleton& skeleton) const {
  if (joint_count != skeleton.joint_count()) return "clip joint count differs from the skeleton's";
  const auto joints = static_cast<size_t>(joint_count);
  const size_t n = static_cast<size_t>(frame_count) * joints;
  if (frame_count < 0 || rotations.size() != n) return "clip track sizes are inconsistent";
  if (!scales.empty() && scales.size() != n) return "clip scale track has the wrong size";
  if (translation_animated.size() != joints) return "clip translation flags have the wrong size";
  if (translation_track.size() != joints || static_translations.size() != joints) return "clip translation tracks have the wrong size";
  if (translation_track_count < 0 || static_cast<size_t>(translation_track_count) > joints ||
      translation_keys.size() != static_cast<size_t>(frame_count) * static_cast<size_t>(translation_track_count)) {
    return "clip track sizes are inconsistent";
  }
  std::vector<uint8_t> column_used(joints, 0);
  for (size_t j = 0; j < joints; ++j) {
    const int32_t c = translation_track[j];
    if (c >= translation_track_count || (c >= 0 && column_used[static_cast<size_t>(c)]++)) return "clip translation tracks are inconsistent";
    if (c < 0 && translation_animated[j]) return "clip has an animated translation without a track";
    if (!static_translations[j].allFinite()) return "clip has non-finite values";
  }
  if (frame_count > 0 && !(frame_time_s > 0.0 && std::isfinite(frame_time_s))) return "clip frame time is not positive";
  for (size_t i = 0; i < n; ++i) {
    if (!rotations[i].coeffs().allFinite()) return "clip has non-finite values";
    if (std::abs(rotations[i].squaredNorm() - 1.0) > 1e-6) return "clip has a non-unit rotation";
  }
  for (const Vec3& t : translation_keys) {
    if (!t.allFinite()) return "clip has non-finite values";
  }
  return {};
}

}  // namespace mocap
