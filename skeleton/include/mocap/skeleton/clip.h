// SPDX-License-Identifier: MIT
// Clip: a uniformly sampled motion for one Skeleton.
//
// Layout is frame-major: value (frame f, joint j) lives at [f * joint_count + j].
//  - rotations: always frame_count * joint_count unit quaternions (local, parent_from_joint).
//  - translations: a track (one key per frame) only for the joints that have one; a joint without
//    one is at static_translations[j] in every frame. translation_keys holds the tracks
//    frame-major: key (f, j) at [f * translation_track_count + translation_track[j]]. Joints
//    with translation_animated[j] always have a track; a joint whose translation is not animated
//    may have one too (every key then equals its rest translation). Read through translation(),
//    which covers both. A reader keeps tracks for animated joints only: the rest offsets of the
//    others were two fifths of a long BVH's clip.
//  - scales: empty (all 1) or frame_count * joint_count.
// Frame f is at time start_time_s + f * frame_time_s.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mocap/skeleton/conventions.h"
#include "mocap/skeleton/frame_rate.h"
#include "mocap/skeleton/skeleton.h"
#include "mocap/skeleton/transform.h"

namespace mocap {

struct Clip {
  std::string name;
  int32_t joint_count = 0;
  int64_t frame_count = 0;
  double frame_time_s = 0.0;  // exactly as given by the source
  FrameRate rate;             // detected from frame_time_s (and its text when known)
  double start_time_s = 0.0;

  std::vector<Quat> rotations;
  std::vector<Vec3> translation_keys;       // frame_count * translation_track_count
  std::vector<int32_t> translation_track;   // joint_count: the joint's column in translation_keys, or -1
  int32_t translation_track_count = 0;
  std::vector<Vec3> static_translations;    // joint_count: the translation of a joint without a track
  std::vector<Vec3> scales;
  std::vector<uint8_t> translation_animated;  // joint_count flags

  // Allocates all tracks at rest (rotations/translations from `skeleton.rest_local`), with a
  // translation track for every joint.
  static Clip AtRest(const Skeleton& skeleton, int64_t frame_count, double frame_time_s);
  // Tracks sized (in huge pages) and not written, for a reader that writes every key itself,
  // once: rotations for every joint, translations for the joints flagged in `animated` (which
  // become translation_animated; the others stay at the skeleton's rest translation).
  static Clip Sized(const Skeleton& skeleton, int64_t frame_count, double frame_time_s,
                    std::span<const uint8_t> animated);

  size_t index(int64_t frame, int32_t joint) const {
    return static_cast<size_t>(frame) * static_cast<size_t>(joint_count) + static_cast<size_t>(joint);
  }
  bool has_translation_track(int32_t joint) const { return translation_track[static_cast<size_t>(joint)] >= 0; }
  // Joint `joint`'s translation at `frame`, from its track or its static translation.
  Vec3 translation(int64_t frame, int32_t joint) const {
    const int32_t column = translation_track[static_cast<size_t>(joint)];
    return column < 0 ? static_translations[static_cast<size_t>(joint)] : translation_keys[translation_index(frame, column)];
  }
  // The key of a joint that has a track (has_translation_track).
  Vec3& translation_key(int64_t frame, int32_t joint) {
    return translation_keys[translation_index(frame, translation_track[static_cast<size_t>(joint)])];
  }
  size_t translation_index(int64_t frame, int32_t column) const {
    return static_cast<size_t>(frame) * static_cast<size_t>(translation_track_count) + static_cast<size_t>(column);
  }
  // Gives every joint a translation track (the joints without one keep their static
  // translation in each key): translation_keys is then frame_count * joint_count, at index().
  void TrackAllTranslations();
  double duration_s() const { return frame_count > 0 ? static_cast<double>(frame_count - 1) * frame_time_s : 0.0; }
  bool has_scales() const { return !scales.empty(); }
  Transform Local(int64_t frame, int32_t joint) const;

  // Flips quaternions so that consecutive frames of each joint have dot >= 0.
  void MakeHemisphereContinuous();
  // Keeps frames [first, last) only.
  void KeepFrames(int64_t first, int64_t last);

  // Frame `frame`'s translations of every joint, in `out` (joint_count).
  void TranslationsAt(int64_t frame, std::span<Vec3> out) const;

  // Empty string when consistent with `skeleton`, else a message.
  std::string Validate(const Skeleton& skeleton) const;
};

// A skeleton with one clip: what a motion file holds after canonical conversion.
struct Motion {
  Skeleton skeleton;
  Clip clip;
};

}  // namespace mocap
