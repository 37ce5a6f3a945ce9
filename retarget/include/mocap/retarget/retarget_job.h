// SPDX-License-Identifier: MIT
// Retargeting a motion from a source skeleton onto a target skeleton.
//
// Rotations. For each mapped pair (s, t) with reference model rotations A_s, A_t (the rest poses;
// for the source, a standing frame of the clip when its rest pose is not a standing body: the
// alignment below fixes the swing between the two rest bones and takes their twist about the
// bone as equal, which holds between two standing bodies but not from a rest pose that lays
// every chain along one axis), an alignment
// rotation C_t (model space) is computed once from the two rest poses:
//   C_t = Rmin(G d_t -> d_s) * G,
// where G removes the difference in facing/up between the two characters (from hips, legs,
// arms), d_s/d_t are the rest bone directions (joint to the joint of the next mapped role) and
// Rmin is the shortest-arc rotation. The hips use a full frame alignment (up = hips to spine,
// lateral = right to left upper leg). Leaf roles and name-matched joints inherit C of their
// nearest mapped ancestor. Each frame:
//   W_t(f) = W_s(f) * A_s^-1 * C_t * A_t,   (the source's model-space delta from rest, which
//                                            carries twist about the bone)
// then swung by the shortest arc that makes the target bone point exactly along the source
// bone's direction at that frame (covers unmapped in-between source joints). Local rotations
// follow from the target's parent world rotations; unmapped target joints keep their rest
// rotation, all non-root translations stay at the target's rest offsets.
//
// Root motion. The target hips are placed at k * (source hips position) in model space, where
// k is the root scale (auto: ratio of target to source leg length, thigh + shin, mean of both
// sides); then a vertical offset keeps the ground: the lowest foot/toe joint over the clip ends
// at k times the source's lowest foot/toe joint height.
//
// Feet. Contacts are detected on the source (foot joint low and slow, see foot_contacts.h); on
// the target the foot joint's horizontal position is locked, for the whole contact, at its mean
// over the contact (locking at the contact start would double the worst IK displacement when
// the foot drifts; its height stays as retargeted), and reached with analytic two-bone IK (thigh-shin-foot), blended in and out over `blend_time_s`; the foot
// keeps its retargeted model-space rotation.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/retarget/foot_contacts.h"
#include "mocap/retarget/joint_map.h"
#include "mocap/skeleton/clip.h"

namespace mocap::retarget {

struct RootScale {
  enum class Mode : uint8_t { kAuto, kNone, kFactor } mode = Mode::kAuto;
  double factor = 1.0;  // kFactor only
};

enum class FeetMode : uint8_t { kNone, kLock };

struct RetargetOptions {
  RootScale root_scale;
  bool keep_ground = true;
  FeetMode feet = FeetMode::kNone;  // kNone keeps retargeting onto the own skeleton an identity
  ContactOptions contacts;
  double blend_time_s = 0.1;   // IK blend in before / out after each contact
};

// Per-side foot figures (index 0 = left, 1 = right).
struct FootReport {
  std::array<int64_t, 2> contact_frames{};     // frames in contact (source detection)
  std::array<int64_t, 2> contact_intervals{};
  double source_skating = 0;    // mean horizontal foot speed in contact, leg lengths per second
  double target_skating_before = 0;  // target without IK
  double target_skating_after = 0;   // target as returned (after IK when feet == kLock)
  int64_t ik_unreachable_frames = 0; // frames where the goal was out of reach (clamped)
};

struct RetargetResult {
  Clip clip;                        // for the target skeleton
  double root_scale = 1;            // k actually used
  double ground_offset = 0;         // vertical offset added to the hips (target units)
  double source_leg_length = 0, target_leg_length = 0;
  FootReport feet;
  Diagnostics diagnostics;  // warnings (kRetargetMapping, no location), e.g. "legs not mapped on both skeletons: root scale 1"
};

// Precomputed retargeting setup for one source/target skeleton pair (owns copies of nothing
// but its derived data; the skeletons must outlive it).
// How far a pose is from standing, in degrees: the largest of the angle between the two upper
// legs (hip to knee) and the angles of each from straight down (the hips-to-spine direction
// reversed); 0 when the roles needed are not mapped.
double StandingPoseAngle(const Characterization& roles, const Skeleton& skeleton, const Clip* clip, int64_t frame);
inline constexpr double kMaxStandingAngleDeg = 60;

class Retargeter {
 public:
  Retargeter(const Skeleton& source, const Skeleton& target, const JointMap& map);
  // The same, and when the source's rest pose is not a standing body (StandingPoseAngle above
  // kMaxStandingAngleDeg: a skeleton whose zero rotations lay every chain along one axis, as
  // Bandai-Namco's files do), the source's reference pose is the first frame of `reference` (a
  // clip of the source) that is standing, else its most nearly standing frame; a note says which.
  Retargeter(const Skeleton& source, const Skeleton& target, const JointMap& map, const Clip& reference);

  // Retargets `clip` (for the source skeleton). `clip` must be valid for the source.
  RetargetResult Run(const Clip& clip, const RetargetOptions& options) const;

  const JointMap& map() const { return map_; }
  // Alignment rotation C of a target joint (identity for unmapped joints).
  const Quat& Alignment(int32_t target_joint) const { return alignment_[static_cast<size_t>(target_joint)]; }

 private:
  struct Bone { int32_t source_next = -1, target_next = -1; Vec3 target_local_dir = Vec3::Zero(); };
  struct ClipFeet;  // the ground and foot data Run() gathers (retarget_job.cpp)
  double RootScaleFactor(const RootScale& root_scale, RetargetResult& res) const;
  void FindFeet(int64_t frames, ClipFeet& feet) const;
  void RetargetFrames(const Clip& clip, double k, Clip& out, ClipFeet& feet) const;
  void KeepGround(double k, Clip& out, ClipFeet& feet, RetargetResult& res) const;
  int MeasureSkating(const ContactOptions& options, double dt, ClipFeet& feet, RetargetResult& res) const;
  void LockFeet(const RetargetOptions& options, double dt, const ClipFeet& feet, Clip& out, RetargetResult& res) const;
  const Skeleton& source_;
  const Skeleton& target_;
  JointMap map_;
  std::vector<Quat> alignment_;      // per target joint
  std::vector<Quat> rest_offset_;    // per target joint: A_s^-1 * C * A_t (mapped joints)
  std::vector<Bone> bones_;          // per target joint
  std::vector<Quat> target_rest_rotation_;  // A_t rotation per target joint
  int32_t target_root_ = -1, source_root_ = -1;  // hips joints
  double source_leg_ = 0, target_leg_ = 0;
  Vec3 target_forward_ = Vec3::UnitZ();
  Diagnostics setup_diagnostics_;
};

// Model-space bone direction agreement between a source motion and its retargeted target
// motion: per pair with a next mapped role on both sides, the angle between the source bone
// (joint to next joint) and the target bone, over all frames.
struct DirectionStats {
  int64_t bones = 0, samples = 0;
  double mean_deg = 0, max_deg = 0;
  std::string worst_bone;
};
DirectionStats BoneDirectionAgreement(const Skeleton& source, const Clip& source_clip, const Skeleton& target,
                                      const Clip& target_clip, const JointMap& map);

// One whole retargeting, as `mocap retarget` and mocapkit.retarget run it: the source is
// turned into the target's axes (units stay: the root scale takes care of them), the joints
// are mapped, the clip is retargeted and the bone directions of the result are measured.
struct RetargetOutcome {
  Skeleton source;                 // the source skeleton in the target's axes
  Motion motion;                   // the target skeleton with the retargeted clip
  JointMap map;
  RetargetResult result;           // its clip moved into `motion`
  DirectionStats directions;
  Diagnostics diagnostics;         // the map's and the run's (kRetargetMapping, no location)
  bool ok() const { return !map.pairs.empty(); }  // false: nothing could be mapped (an error says so)
};
RetargetOutcome RetargetMotion(Motion source, const Skeleton& target, const JointMapOptions& map_options,
                               const RetargetOptions& options);
// The report of a retargeting (pretty-printed JSON): MappingReportJson's members, the root
// scale, ground offset and leg lengths, the bone directions, the feet (`feet_mode` as given:
// "lock" or "none") and the warnings.
std::string RetargetReportJson(const RetargetOutcome& outcome, const std::string& feet_mode);

}  // namespace mocap::retarget
