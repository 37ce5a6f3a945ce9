// SPDX-License-Identifier: MIT
#include "mocap/retarget/retarget_job.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <nlohmann/json.hpp>

#include "mocap/base/progress.h"

#include "pose_fk.h"

namespace mocap::retarget {
namespace {

using internal::ComputeWorldPose;
using internal::WorldPose;

bool IsAncestor(const Skeleton& s, int32_t ancestor, int32_t joint) {
  for (int32_t j = joint; j >= 0; j = s.parents[static_cast<size_t>(j)]) {
    if (j == ancestor) return true;
  }
  return false;
}

// Pair that carries `role` (both sides characterized with it and paired with each other).
const JointPair* RolePair(const JointMap& map, Role role) {
  const int32_t tj = map.target[role];
  if (tj < 0) return nullptr;
  const JointPair* p = map.ForTarget(tj);
  if (!p || p->source != map.source[role]) return nullptr;
  return p;
}

// Characteristic size of a rest pose, to scale "zero length" tests.
double PoseSize(const WorldPose& pose) {
  if (pose.position.empty()) return 1;
  Eigen::AlignedBox3d box;
  for (const Vec3& p : pose.position) box.extend(p);
  const double d = box.diagonal().norm();
  return d > 0 ? d : 1;
}

// True when a joint strictly between `from` and its descendant `to` is mapped.
bool MappedBetween(const Skeleton& s, int32_t from, int32_t to, const std::vector<uint8_t>& mapped) {
  for (int32_t j = s.parents[static_cast<size_t>(to)]; j >= 0 && j != from; j = s.parents[static_cast<size_t>(j)]) {
    if (mapped[static_cast<size_t>(j)]) return true;
  }
  return false;
}

// The joint that ends the bone starting at `pair` (by role), on both sides; false if none.
// With `direct`, the bone must be free of mapped joints in between on both sides (its
// direction then depends on the start joint's rotation alone) and the first paired candidate
// is the only one considered.
bool NextOf(const JointMap& map, const JointPair& pair, const Skeleton& src, const Skeleton& tgt,
            const WorldPose& rs, const WorldPose& rt, double eps_s, double eps_t, int32_t& sn, int32_t& tn,
            bool direct = false) {
  if (!pair.role) return false;
  std::vector<uint8_t> ms, mt;
  if (direct) {
    ms.assign(static_cast<size_t>(src.joint_count()), 0);
    mt.assign(static_cast<size_t>(tgt.joint_count()), 0);
    for (const JointPair& p : map.pairs) ms[static_cast<size_t>(p.source)] = mt[static_cast<size_t>(p.target)] = 1;
  }
  for (Role next : RoleNextCandidates(*pair.role)) {
    const JointPair* p = RolePair(map, next);
    if (!p) continue;
    if (!IsAncestor(src, pair.source, p->source) || !IsAncestor(tgt, pair.target, p->target)) continue;
    if (direct) {
      if (MappedBetween(src, pair.source, p->source, ms) || MappedBetween(tgt, pair.target, p->target, mt)) return false;
      const bool ok = (rs.position[static_cast<size_t>(p->source)] - rs.position[static_cast<size_t>(pair.source)]).norm() > eps_s &&
                      (rt.position[static_cast<size_t>(p->target)] - rt.position[static_cast<size_t>(pair.target)]).norm() > eps_t;
      if (!ok) return false;
      sn = p->source;
      tn = p->target;
      return true;
    }
    if ((rs.position[static_cast<size_t>(p->source)] - rs.position[static_cast<size_t>(pair.source)]).norm() <= eps_s) continue;
    if ((rt.position[static_cast<size_t>(p->target)] - rt.position[static_cast<size_t>(pair.target)]).norm() <= eps_t) continue;
    sn = p->source;
    tn = p->target;
    return true;
  }
  return false;
}

// Orthonormal frame with columns (left, up, forward), from an up and a lateral (to the left)
// vector; missing vectors default to +Y / +X.
Mat3 CharacterFrame(Vec3 up, Vec3 lateral) {
  if (up.norm() < 1e-12) up = Vec3::UnitY();
  up.normalize();
  lateral -= lateral.dot(up) * up;
  if (lateral.norm() < 1e-9 * std::max(1.0, lateral.norm())) {
    lateral = Vec3::UnitX() - Vec3::UnitX().dot(up) * up;
    if (lateral.norm() < 1e-6) lateral = Vec3::UnitZ() - Vec3::UnitZ().dot(up) * up;
  }
  lateral.normalize();
  Mat3 f;
  f.col(0) = lateral;
  f.col(1) = up;
  f.col(2) = lateral.cross(up);
  return f;
}

Vec3 BodyUp(const Characterization& c, const WorldPose& rest) {
  if (!c.Has(Role::kHips)) return Vec3::Zero();
  const Vec3 hips = rest.position[static_cast<size_t>(c[Role::kHips])];
  for (Role r : {Role::kNeck, Role::kHead, Role::kUpperChest, Role::kChest, Role::kSpine}) {
    if (c.Has(r)) {
      const Vec3 d = rest.position[static_cast<size_t>(c[r])] - hips;
      if (d.norm() > 0) return d;
    }
  }
  return Vec3::Zero();
}

Vec3 BodyLateral(const Characterization& c, const WorldPose& rest, bool legs_only) {
  Vec3 lat = Vec3::Zero();
  auto add = [&](Role l, Role r) {
    if (c.Has(l) && c.Has(r)) {
      const Vec3 d = rest.position[static_cast<size_t>(c[l])] - rest.position[static_cast<size_t>(c[r])];
      if (d.norm() > 0) lat += d.normalized();
    }
  };
  add(Role::kLeftUpperLeg, Role::kRightUpperLeg);
  if (!legs_only || lat.norm() == 0) {
    add(Role::kLeftUpperArm, Role::kRightUpperArm);
    add(Role::kLeftShoulder, Role::kRightShoulder);
  }
  return lat;
}

double LegLength(const Characterization& c, const WorldPose& rest) {
  double sum = 0;
  int sides = 0;
  for (int o : {0, 4}) {
    const Role up = RoleAt(static_cast<int>(Role::kLeftUpperLeg) + o);
    const Role lo = RoleAt(static_cast<int>(Role::kLeftLowerLeg) + o);
    const Role ft = RoleAt(static_cast<int>(Role::kLeftFoot) + o);
    if (!c.Has(up) || !c.Has(lo) || !c.Has(ft)) continue;
    const Vec3& a = rest.position[static_cast<size_t>(c[up])];
    const Vec3& b = rest.position[static_cast<size_t>(c[lo])];
    const Vec3& f = rest.position[static_cast<size_t>(c[ft])];
    sum += (b - a).norm() + (f - b).norm();
    ++sides;
  }
  return sides ? sum / sides : 0;
}

Quat QuatFromFrame(const Mat3& m) { return Quat(m).normalized(); }

}  // namespace

namespace {

double StandingAngle(const Characterization& c, const WorldPose& pose) {
  const Vec3 up = BodyUp(c, pose);
  Vec3 thigh[2];
  for (int side = 0; side < 2; ++side) {
    const Role hip = side ? Role::kRightUpperLeg : Role::kLeftUpperLeg;
    const Role knee = side ? Role::kRightLowerLeg : Role::kLeftLowerLeg;
    if (!c.Has(hip) || !c.Has(knee)) return 0;
    thigh[side] = pose.position[static_cast<size_t>(c[knee])] - pose.position[static_cast<size_t>(c[hip])];
  }
  if (up.norm() == 0 || thigh[0].norm() == 0 || thigh[1].norm() == 0) return 0;
  const auto angle = [](const Vec3& a, const Vec3& b) {
    return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / kPi;
  };
  return std::max({angle(thigh[0], thigh[1]), angle(thigh[0], -up), angle(thigh[1], -up)});
}

}  // namespace

double StandingPoseAngle(const Characterization& roles, const Skeleton& skeleton, const Clip* clip, int64_t frame) {
  WorldPose pose;
  ComputeWorldPose(skeleton, clip, frame, pose);
  return StandingAngle(roles, pose);
}

Retargeter::Retargeter(const Skeleton& source, const Skeleton& target, const JointMap& map)
    : Retargeter(source, target, map, Clip{}) {}

Retargeter::Retargeter(const Skeleton& source, const Skeleton& target, const JointMap& map, const Clip& reference)
    : source_(source), target_(target), map_(map) {
  const size_t nt = static_cast<size_t>(target.joint_count());
  alignment_.assign(nt, QuatIdentity());
  rest_offset_.assign(nt, QuatIdentity());
  bones_.assign(nt, Bone{});
  WorldPose rs, rt;
  ComputeWorldPose(source, nullptr, -1, rs);
  ComputeWorldPose(target, nullptr, -1, rt);
  if (const double rest_angle = StandingAngle(map_.source, rs);
      rest_angle > kMaxStandingAngleDeg && reference.frame_count > 0 && reference.joint_count == source.joint_count()) {
    int64_t best = 0;
    double best_angle = std::numeric_limits<double>::infinity();
    WorldPose pose;
    for (int64_t f = 0; f < reference.frame_count && best_angle > kMaxStandingAngleDeg; ++f) {
      ComputeWorldPose(source, &reference, f, pose);
      if (const double a = StandingAngle(map_.source, pose); a < best_angle) best_angle = a, best = f;
    }
    ComputeWorldPose(source, &reference, best, rs);
    char text[200];
    std::snprintf(text, sizeof text,
                  "the source's rest pose is not a standing body (upper legs %.0f degrees from standing): frame %lld "
                  "(%.0f degrees) is its reference pose",
                  rest_angle, static_cast<long long>(best), best_angle);
    setup_diagnostics_.Note(DiagCode::kRetargetMapping, {}, text);
  }
  const double eps_s = 1e-6 * PoseSize(rs), eps_t = 1e-6 * PoseSize(rt);

  const Characterization& cs = map_.source;
  const Characterization& ct = map_.target;
  const Mat3 bs = CharacterFrame(BodyUp(cs, rs), BodyLateral(cs, rs, false));
  const Mat3 bt = CharacterFrame(BodyUp(ct, rt), BodyLateral(ct, rt, false));
  const Quat g = QuatFromFrame(bs * bt.transpose());
  target_rest_rotation_ = rt.rotation;
  target_forward_ = bt.col(2);

  if (const JointPair* hp = RolePair(map_, Role::kHips)) {
    source_root_ = hp->source;
    target_root_ = hp->target;
  } else {
    setup_diagnostics_.Warning(DiagCode::kRetargetMapping, {}, "hips not mapped on both skeletons: no root motion");
  }
  source_leg_ = LegLength(cs, rs);
  target_leg_ = LegLength(ct, rt);

  for (size_t t = 0; t < nt; ++t) {
    const JointPair* pair = map_.ForTarget(static_cast<int32_t>(t));
    if (!pair) continue;
    const size_t s = static_cast<size_t>(pair->source);
    int32_t sn = -1, tn = -1;
    Quat c = g;
    if (NextOf(map_, *pair, source, target, rs, rt, eps_s, eps_t, sn, tn)) {
      const Vec3 ds = (rs.position[static_cast<size_t>(sn)] - rs.position[s]).normalized();
      const Vec3 dt = (rt.position[static_cast<size_t>(tn)] - rt.position[t]).normalized();
      if (pair->role == Role::kHips) {
        // Full frame: up along the bone, lateral from the legs.
        const Mat3 fs = CharacterFrame(ds, BodyLateral(cs, rs, true));
        const Mat3 ft = CharacterFrame(dt, BodyLateral(ct, rt, true));
        c = QuatFromFrame(fs * ft.transpose());
      } else {
        const Vec3 gdt = g * dt;
        Quat swing = Quat::FromTwoVectors(gdt, ds);
        if (gdt.dot(ds) < -1 + 1e-12) swing = Quat(Eigen::AngleAxisd(kPi, (g * target_forward_).cross(ds).normalized()));
        c = (swing * g).normalized();
      }
      int32_t bsn = -1, btn = -1;
      if (NextOf(map_, *pair, source, target, rs, rt, eps_s, eps_t, bsn, btn, /*direct=*/true)) {
        bones_[t].source_next = bsn;
        bones_[t].target_next = btn;
        bones_[t].target_local_dir =
            rt.rotation[t].conjugate() * (rt.position[static_cast<size_t>(btn)] - rt.position[t]).normalized();
      }
    } else {
      // Inherit the alignment of the nearest mapped target ancestor.
      for (int32_t a = target.parents[t]; a >= 0; a = target.parents[static_cast<size_t>(a)]) {
        if (map_.ForTarget(a)) {
          c = alignment_[static_cast<size_t>(a)];
          break;
        }
      }
    }
    alignment_[t] = c;
    rest_offset_[t] = (rs.rotation[s].conjugate() * c * rt.rotation[t]).normalized();
  }
}

struct Retargeter::ClipFeet {
  // A mapped thigh-shin-foot chain of the target and the foot's trajectories over the clip.
  struct Leg {
    int32_t thigh = -1, shin = -1, foot = -1, source_foot = -1;
    std::vector<Vec3> source_traj, target_traj;
  };
  std::vector<std::pair<int32_t, int32_t>> ground_pairs;  // foot/toe joints (source, target)
  std::array<Leg, 2> legs;                                // left, right (thigh < 0: not mapped)
  double min_s = std::numeric_limits<double>::infinity(), min_t = min_s;  // lowest ground joint heights
  std::vector<Quat> root_parent_inv;       // per frame: the target root's parent world rotation^-1
  std::vector<double> root_parent_scale;   // and its scale (identity and 1 for a root without parent)
  std::array<std::vector<uint8_t>, 2> contacts;  // per side, per frame (source detection)
};

namespace {

// Lock goals and blend weights for one side: the foot is pulled with weight 1 during each
// contact, fading over `blend` frames before and after, to its mean position over the contact.
void LockGoals(const std::vector<uint8_t>& c, const std::vector<Vec3>& target_traj, int64_t frames, int blend,
               std::vector<double>& weight, std::vector<Vec3>& lock) {
  weight.assign(static_cast<size_t>(frames), 0.0);
  lock.assign(static_cast<size_t>(frames), Vec3::Zero());
  size_t f = 0;
  const size_t n = c.size();
  while (f < n) {
    if (!c[f]) {
      ++f;
      continue;
    }
    size_t e = f;
    while (e < n && c[e]) ++e;
    // Lock where the foot is on average during the contact: the IK displacement is then at
    // most half the foot's drift. Only the horizontal position is locked (see LockFeet()).
    Vec3 at = Vec3::Zero();
    for (size_t g = f; g < e; ++g) at += target_traj[g];
    at /= static_cast<double>(e - f);
    auto put = [&](int64_t g, double w) {
      if (g < 0 || g >= frames || w <= weight[static_cast<size_t>(g)]) return;
      weight[static_cast<size_t>(g)] = w;
      lock[static_cast<size_t>(g)] = at;
    };
    for (size_t g = f; g < e; ++g) put(static_cast<int64_t>(g), 1.0);
    for (int i = 1; i <= blend; ++i) {
      const double w = 1.0 - static_cast<double>(i) / (blend + 1);
      put(static_cast<int64_t>(f) - i, w);
      put(static_cast<int64_t>(e) - 1 + i, w);
    }
    f = e;
  }
}

}  // namespace

double Retargeter::RootScaleFactor(const RootScale& root_scale, RetargetResult& res) const {
  switch (root_scale.mode) {
    case RootScale::Mode::kAuto:
      if (source_leg_ > 0 && target_leg_ > 0) return target_leg_ / source_leg_;
      res.diagnostics.Warning(DiagCode::kRetargetMapping, {}, "legs not mapped on both skeletons: root scale 1");
      return 1;
    case RootScale::Mode::kNone: {
      const double ms = source_.coords.meters_per_unit, mt = target_.coords.meters_per_unit;
      return ms > 0 && mt > 0 ? ms / mt : 1;
    }
    case RootScale::Mode::kFactor: return root_scale.factor;
  }
  return 1;
}

// Foot/toe joints used for the ground and the contacts.
void Retargeter::FindFeet(int64_t frames, ClipFeet& feet) const {
  for (Role r : {Role::kLeftFoot, Role::kRightFoot, Role::kLeftToes, Role::kRightToes}) {
    if (const JointPair* p = RolePair(map_, r)) feet.ground_pairs.emplace_back(p->source, p->target);
  }
  for (int side = 0; side < 2; ++side) {
    const int o = side * 4;
    const JointPair* up = RolePair(map_, RoleAt(static_cast<int>(Role::kLeftUpperLeg) + o));
    const JointPair* lo = RolePair(map_, RoleAt(static_cast<int>(Role::kLeftLowerLeg) + o));
    const JointPair* ft = RolePair(map_, RoleAt(static_cast<int>(Role::kLeftFoot) + o));
    if (!up || !lo || !ft) continue;
    if (!IsAncestor(target_, up->target, lo->target) || !IsAncestor(target_, lo->target, ft->target)) continue;
    ClipFeet::Leg& leg = feet.legs[static_cast<size_t>(side)];
    leg = ClipFeet::Leg{up->target, lo->target, ft->target, ft->source, {}, {}};
    leg.source_traj.resize(static_cast<size_t>(frames));
    leg.target_traj.resize(static_cast<size_t>(frames));
  }
  feet.root_parent_inv.assign(static_cast<size_t>(frames), QuatIdentity());
  feet.root_parent_scale.assign(static_cast<size_t>(frames), 1.0);
}

// The rotations and root translation of every frame (see the header), recording the ground
// heights and foot trajectories.
void Retargeter::RetargetFrames(const Clip& clip, double k, Clip& out, ClipFeet& feet) const {
  const int32_t nt = target_.joint_count();
  WorldPose ps;
  WorldPose pt;
  pt.Resize(static_cast<size_t>(nt));
  ProgressStage progress("retargeting", clip.frame_count);
  for (int64_t f = 0; f < clip.frame_count; ++f) {
    progress.Update(f);
    ComputeWorldPose(source_, &clip, f, ps);
    for (int32_t j = 0; j < nt; ++j) {
      const size_t t = static_cast<size_t>(j);
      const int32_t p = target_.parents[t];
      const size_t q = static_cast<size_t>(std::max(p, 0));
      const Transform& rest = target_.rest_local[t];
      Quat w;
      if (const JointPair* pair = map_.ForTarget(j)) {
        const size_t s = static_cast<size_t>(pair->source);
        w = ps.rotation[s] * rest_offset_[t];
        const Bone& b = bones_[t];
        if (b.source_next >= 0) {
          const Vec3 d = ps.position[static_cast<size_t>(b.source_next)] - ps.position[s];
          if (d.norm() > 0) w = Quat::FromTwoVectors(w * b.target_local_dir, d) * w;
        }
        w.normalize();
      } else {
        w = p < 0 ? rest.rotation : pt.rotation[q] * rest.rotation;
      }
      const size_t i = out.index(f, j);
      Quat local = p < 0 ? w : (pt.rotation[q].conjugate() * w).normalized();
      if (f > 0) local = SameHemisphere(local, out.rotations[out.index(f - 1, j)]);
      out.rotations[i] = local;
      Vec3 tr = rest.translation;
      if (j == target_root_) {
        const Vec3 want = k * ps.position[static_cast<size_t>(source_root_)];
        tr = p < 0 ? want : Vec3(pt.rotation[q].conjugate() * (want - pt.position[q]) / pt.scale[q]);
        if (p >= 0) {
          feet.root_parent_inv[static_cast<size_t>(f)] = pt.rotation[q].conjugate();
          feet.root_parent_scale[static_cast<size_t>(f)] = pt.scale[q];
        }
      }
      out.translation_key(f, j) = tr;
      const double sc = internal::UniformScale(rest.scale);
      if (p < 0) {
        pt.rotation[t] = w;
        pt.position[t] = tr;
        pt.scale[t] = sc;
      } else {
        pt.rotation[t] = w;
        pt.position[t] = pt.position[q] + pt.rotation[q] * (pt.scale[q] * tr);
        pt.scale[t] = pt.scale[q] * sc;
      }
    }
    for (const auto& [s, t] : feet.ground_pairs) {
      feet.min_s = std::min(feet.min_s, ps.position[static_cast<size_t>(s)].y());
      feet.min_t = std::min(feet.min_t, pt.position[static_cast<size_t>(t)].y());
    }
    for (ClipFeet::Leg& leg : feet.legs) {
      if (leg.thigh < 0) continue;
      leg.source_traj[static_cast<size_t>(f)] = ps.position[static_cast<size_t>(leg.source_foot)];
      leg.target_traj[static_cast<size_t>(f)] = pt.position[static_cast<size_t>(leg.foot)];
    }
  }
}

// Ground: the lowest target foot joint ends at k times the source's lowest.
void Retargeter::KeepGround(double k, Clip& out, ClipFeet& feet, RetargetResult& res) const {
  res.ground_offset = k * feet.min_s - feet.min_t;
  const Vec3 up_offset(0, res.ground_offset, 0);
  for (int64_t f = 0; f < out.frame_count; ++f) {
    out.translation_key(f, target_root_) +=
        feet.root_parent_inv[static_cast<size_t>(f)] * up_offset / feet.root_parent_scale[static_cast<size_t>(f)];
  }
  for (ClipFeet::Leg& leg : feet.legs) {
    for (Vec3& p : leg.target_traj) p += up_offset;
  }
}

// Foot contacts (source detection) and the skating figures before IK; the number of legs used.
int Retargeter::MeasureSkating(const ContactOptions& options, double dt, ClipFeet& feet, RetargetResult& res) const {
  double skate_s = 0, skate_before = 0;
  int legs_used = 0;
  for (size_t side = 0; side < 2; ++side) {
    const ClipFeet::Leg& leg = feet.legs[side];
    if (leg.thigh < 0 || !(source_leg_ > 0) || !(target_leg_ > 0)) continue;
    std::vector<uint8_t>& contacts = feet.contacts[side];
    contacts = DetectContacts(leg.source_traj, dt, source_leg_, options);
    for (size_t f = 0; f < contacts.size(); ++f) {
      res.feet.contact_frames[side] += contacts[f];
      if (contacts[f] && (f == 0 || !contacts[f - 1])) ++res.feet.contact_intervals[side];
    }
    skate_s += FootSkating(leg.source_traj, contacts, dt, source_leg_);
    skate_before += FootSkating(leg.target_traj, contacts, dt, target_leg_);
    ++legs_used;
  }
  if (legs_used) {
    res.feet.source_skating = skate_s / legs_used;
    res.feet.target_skating_before = skate_before / legs_used;
  }
  res.feet.target_skating_after = res.feet.target_skating_before;
  return legs_used;
}

// Pins the feet during contacts with two-bone IK (see the header).
void Retargeter::LockFeet(const RetargetOptions& options, double dt, const ClipFeet& feet, Clip& out,
                          RetargetResult& res) const {
  const int64_t frames = out.frame_count;
  const int blend = std::max(1, static_cast<int>(std::lround(options.blend_time_s / dt)));
  std::array<std::vector<double>, 2> weight;
  std::array<std::vector<Vec3>, 2> lock;
  for (size_t side = 0; side < 2; ++side) {
    if (!feet.contacts[side].empty()) {
      LockGoals(feet.contacts[side], feet.legs[side].target_traj, frames, blend, weight[side], lock[side]);
    }
  }
  WorldPose pt;
  std::vector<Quat> new_world(static_cast<size_t>(target_.joint_count()));
  for (int64_t f = 0; f < frames; ++f) {
    bool any = false;
    for (size_t side = 0; side < 2; ++side) any = any || (!weight[side].empty() && weight[side][static_cast<size_t>(f)] > 0);
    if (!any) continue;
    ComputeWorldPose(target_, &out, f, pt);
    for (size_t side = 0; side < 2; ++side) {
      if (weight[side].empty()) continue;
      const double w = weight[side][static_cast<size_t>(f)];
      if (w <= 0) continue;
      const ClipFeet::Leg& leg = feet.legs[side];
      const size_t a = static_cast<size_t>(leg.thigh), b = static_cast<size_t>(leg.shin), c = static_cast<size_t>(leg.foot);
      Vec3 goal = (1 - w) * pt.position[c] + w * lock[side][static_cast<size_t>(f)];
      goal.y() = pt.position[c].y();  // heights stay as retargeted; skating is horizontal
      const Vec3 pole = pt.rotation[a] * (target_rest_rotation_[a].conjugate() * target_forward_);
      const TwoBoneIkResult ik = SolveTwoBoneIk(pt.position[a], pt.position[b], pt.position[c], goal, pole);
      if (!ik.reached) ++res.feet.ik_unreachable_frames;
      // New world rotations from the thigh down to the foot; the foot keeps its rotation.
      for (int32_t j = leg.thigh; j <= leg.foot; ++j) {
        const size_t u = static_cast<size_t>(j);
        if (!IsAncestor(target_, leg.thigh, j)) continue;
        const size_t q = static_cast<size_t>(target_.parents[u]);
        if (u == a) new_world[u] = ik.root_delta * pt.rotation[u];
        else if (u == b) new_world[u] = ik.mid_delta * pt.rotation[u];
        else if (u == c) new_world[u] = pt.rotation[u];
        else new_world[u] = new_world[q] * out.rotations[out.index(f, j)];
        if (u == a || u == b || u == c) {
          const Quat parent_world = u == a ? (target_.parents[u] < 0 ? QuatIdentity() : pt.rotation[q]) : new_world[q];
          const size_t i = out.index(f, j);
          Quat local = (parent_world.conjugate() * new_world[u]).normalized();
          out.rotations[i] = SameHemisphere(local, out.rotations[i]);
        }
      }
    }
  }
  out.MakeHemisphereContinuous();
}

RetargetResult Retargeter::Run(const Clip& clip, const RetargetOptions& options) const {
  RetargetResult res;
  res.diagnostics = setup_diagnostics_;
  const int64_t frames = clip.frame_count;
  const double dt = clip.frame_time_s > 0 ? clip.frame_time_s : 1.0 / 30.0;
  res.source_leg_length = source_leg_;
  res.target_leg_length = target_leg_;
  const double k = RootScaleFactor(options.root_scale, res);
  res.root_scale = k;

  Clip& out = res.clip;
  out = Clip::AtRest(target_, frames, clip.frame_time_s);
  out.name = clip.name;
  out.rate = clip.rate;
  out.start_time_s = clip.start_time_s;
  out.scales.clear();
  if (target_root_ >= 0) out.translation_animated[static_cast<size_t>(target_root_)] = 1;

  ClipFeet feet;
  FindFeet(frames, feet);
  RetargetFrames(clip, k, out, feet);
  if (options.keep_ground && target_root_ >= 0 && !feet.ground_pairs.empty() && frames > 0) KeepGround(k, out, feet, res);
  const int legs_used = MeasureSkating(options.contacts, dt, feet, res);
  if (options.feet != FeetMode::kLock || legs_used == 0) return res;
  LockFeet(options, dt, feet, out, res);
  double skate_after = 0;
  for (size_t side = 0; side < 2; ++side) {
    if (feet.contacts[side].empty()) continue;
    const std::vector<Vec3> traj = JointTrajectory(target_, out, feet.legs[side].foot);
    skate_after += FootSkating(traj, feet.contacts[side], dt, target_leg_);
  }
  res.feet.target_skating_after = skate_after / legs_used;
  return res;
}

DirectionStats BoneDirectionAgreement(const Skeleton& source, const Clip& source_clip, const Skeleton& target,
                                      const Clip& target_clip, const JointMap& map) {
  DirectionStats st;
  WorldPose rs, rt;
  ComputeWorldPose(source, nullptr, -1, rs);
  ComputeWorldPose(target, nullptr, -1, rt);
  const double eps_s = 1e-6 * PoseSize(rs), eps_t = 1e-6 * PoseSize(rt);
  struct B {
    int32_t s, sn, t, tn;
    std::string name;
  };
  std::vector<B> bones;
  for (const JointPair& p : map.pairs) {
    int32_t sn = -1, tn = -1;
    if (NextOf(map, p, source, target, rs, rt, eps_s, eps_t, sn, tn, /*direct=*/true)) {
      bones.push_back({p.source, sn, p.target, tn, std::string(RoleName(*p.role))});
    }
  }
  st.bones = static_cast<int64_t>(bones.size());
  const int64_t frames = std::min(source_clip.frame_count, target_clip.frame_count);
  WorldPose ps, pt;
  double sum = 0;
  for (int64_t f = 0; f < frames; ++f) {
    ComputeWorldPose(source, &source_clip, f, ps);
    ComputeWorldPose(target, &target_clip, f, pt);
    for (const B& b : bones) {
      const Vec3 ds = ps.position[static_cast<size_t>(b.sn)] - ps.position[static_cast<size_t>(b.s)];
      const Vec3 dt = pt.position[static_cast<size_t>(b.tn)] - pt.position[static_cast<size_t>(b.t)];
      const double deg = std::atan2(ds.cross(dt).norm(), ds.dot(dt)) * kRadToDeg;
      sum += deg;
      ++st.samples;
      if (deg > st.max_deg) st.max_deg = deg, st.worst_bone = b.name;
    }
  }
  st.mean_deg = st.samples ? sum / static_cast<double>(st.samples) : 0;
  return st;
}

RetargetOutcome RetargetMotion(Motion source, const Skeleton& target, const JointMapOptions& map_options,
                               const RetargetOptions& options) {
  RetargetOutcome out;
  // Bone directions are compared in one world: the source turned into the target's axes.
  CoordinateSystem source_in_target_axes = source.skeleton.coords;
  source_in_target_axes.axes = target.coords.axes;
  source_in_target_axes.axes_origin = target.coords.axes_origin;
  ChangeCoordinates(source, source_in_target_axes);
  out.source = std::move(source.skeleton);
  out.map = BuildJointMap(out.source, target, map_options);
  out.diagnostics.Append(MapDiagnostics(out.map));
  out.motion.skeleton = target;
  if (!out.ok()) return out;
  const Retargeter retargeter(out.source, out.motion.skeleton, out.map, source.clip);
  out.result = retargeter.Run(source.clip, options);
  out.diagnostics.Append(out.result.diagnostics);
  out.motion.clip = std::move(out.result.clip);
  out.result.clip = Clip();
  // Measured in the target's own units and axes.
  out.directions = BoneDirectionAgreement(out.source, source.clip, out.motion.skeleton, out.motion.clip, out.map);
  return out;
}

std::string RetargetReportJson(const RetargetOutcome& outcome, const std::string& feet_mode) {
  const RetargetResult& result = outcome.result;
  const DirectionStats& directions = outcome.directions;
  nlohmann::json report =
      nlohmann::json::parse(MappingReportJson(outcome.map, outcome.source, outcome.motion.skeleton), nullptr, false);
  report["root_scale"] = result.root_scale;
  report["ground_offset"] = result.ground_offset;
  report["source_leg_length"] = result.source_leg_length;
  report["target_leg_length"] = result.target_leg_length;
  report["bone_directions"] = {{"bones", directions.bones}, {"mean_deg", directions.mean_deg},
                               {"max_deg", directions.max_deg}, {"worst_bone", directions.worst_bone}};
  report["feet"] = {{"mode", feet_mode},
                    {"contact_frames", result.feet.contact_frames},
                    {"contact_intervals", result.feet.contact_intervals},
                    {"source_skating", result.feet.source_skating},
                    {"target_skating_before", result.feet.target_skating_before},
                    {"target_skating_after", result.feet.target_skating_after},
                    {"ik_unreachable_frames", result.feet.ik_unreachable_frames}};
  std::vector<std::string> warnings;
  for (const Diagnostic& d : result.diagnostics.items()) warnings.push_back(d.message);
  report["warnings"] = warnings;
  return report.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace mocap::retarget
