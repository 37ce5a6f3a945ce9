// SPDX-License-Identifier: MIT
// Canonical motion -> ASF + AMC documents (see FromCanonical in asf_amc.h).
#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_set>
#include <vector>

#include "asf_amc_text.h"
#include "mocap/formats/asf_amc.h"

namespace mocap::formats {
namespace {

constexpr double kLossyResidualRad = 1e-9;  // rotation a dof subset cannot express

Vec3 ToVec(const std::array<double, 3>& a) { return Vec3(a[0], a[1], a[2]); }

Mat3 Compose(const std::vector<int>& axes, const Vec3& angles) {
  Mat3 m = Mat3::Identity();
  for (int a : axes) m = AxisRotation(a, angles[a]) * m;
  return m;
}

// Angles (radians, indexed by axis) for the rotation dofs `axes` (application order) that best
// express `m`. The principal solution (middle angle in [-pi/2, pi/2], the others in (-pi, pi])
// is what Acclaim exporters write; with `near_previous` (and a previous frame) a 3-dof triple is
// the equivalent one nearest to `angles` on entry, and 1- or 2-dof angles are unwrapped towards
// it (their other branch would need the missing axis at pi). Returns the residual rotation angle.
double Decompose(const Mat3& m, const std::vector<int>& axes, bool near_previous, Vec3& angles) {
  if (axes.empty()) {
    angles.setZero();
    return RotationAngle(Quat(m).normalized(), QuatIdentity());
  }
  int order_axes[3];
  bool used[3] = {false, false, false};
  for (int a : axes) used[a] = true;
  if (axes.size() == 3) {
    order_axes[0] = axes[0], order_axes[1] = axes[1], order_axes[2] = axes[2];
  } else if (axes.size() == 2) {
    const int missing = 3 - axes[0] - axes[1];
    order_axes[0] = axes[0], order_axes[1] = missing, order_axes[2] = axes[1];
  } else {
    order_axes[0] = axes[0];
    order_axes[1] = (axes[0] + 1) % 3;
    order_axes[2] = (axes[0] + 2) % 3;
  }
  const EulerOrder order = *EulerOrderFromAxes(order_axes[0], order_axes[1], order_axes[2]);
  const Vec3 previous = angles;
  Vec3 result;
  if (axes.size() == 3) {
    result = near_previous ? EulerFromMatrixNear(m, order, previous) : EulerFromMatrix(m, order);
  } else {
    result = EulerFromMatrix(m, order);
    for (int a = 0; a < 3; ++a) {
      if (!used[a]) {
        result[a] = 0.0;
      } else if (near_previous) {
        result[a] += 2.0 * kPi * std::round((previous[a] - result[a]) / (2.0 * kPi));
      }
    }
  }
  angles = result;
  if (axes.size() == 3) return 0.0;
  return RotationAngle(Quat(Compose(axes, result)).normalized(), Quat(m).normalized());
}

// Values as written: angles in degrees and lengths to 1e-10, radians to 1e-12 (removes the
// float64 noise of the quaternion round trip, ~1e-14, so written values re-read exactly).
double Written(double value, int decimals = 10) { return internal::RoundDecimals(value, decimals); }
double WrittenAngle(double rad, AngleUnit unit) {
  return unit == AngleUnit::kDegrees ? Written(rad * kRadToDeg, 10) : Written(rad, 12);
}

bool LooksNumeric(std::string_view s) { return internal::ParseDouble(s).has_value(); }

std::string Sanitize(const std::string& name, int32_t joint, bool is_root, std::unordered_set<std::string>& used) {
  std::string s;
  for (char ch : name) {
    const unsigned char u = static_cast<unsigned char>(ch);
    s += (u <= ' ' || u == 0x7f || ch == '(' || ch == ')') ? '_' : ch;
  }
  if (s.empty()) s = "joint" + std::to_string(joint);
  if (s[0] == '#' || s[0] == ':' || LooksNumeric(s)) s = "j_" + s;
  if (!is_root && internal::EqualsNoCase(s, "root")) s += "_joint";
  std::string unique = s;
  for (int k = 2; used.count(unique); ++k) unique = s + "_" + std::to_string(k);
  used.insert(unique);
  return unique;
}

void SetVector(AsfBone& bone, const Vec3& v) {
  const double len = v.norm();
  bone.length = len;
  if (len > 0.0) {
    const Vec3 d = v / len;
    bone.direction = {d.x(), d.y(), d.z()};
  } else {
    bone.direction = {0.0, 0.0, 1.0};
  }
}

// Rotation axes (application order) from BVH channel names of one joint; empty if none/invalid.
std::vector<int> AxesFromChannels(const std::vector<std::string>& channels) {
  std::vector<int> listing;
  for (const std::string& c : channels) {
    if (internal::EqualsNoCase(c, "Xrotation")) listing.push_back(0);
    if (internal::EqualsNoCase(c, "Yrotation")) listing.push_back(1);
    if (internal::EqualsNoCase(c, "Zrotation")) listing.push_back(2);
  }
  std::vector<int> axes(listing.rbegin(), listing.rend());
  bool seen[3] = {false, false, false};
  for (int a : axes) {
    if (seen[a]) return {};
    seen[a] = true;
  }
  return axes;
}

std::vector<int> RotationAxes(const std::vector<AsfDof>& dofs) {
  std::vector<int> axes;
  for (AsfDof d : dofs) {
    if (IsRotationDof(d)) axes.push_back(DofAxis(d));
  }
  return axes;
}

AmcDocument EmptyAmc(const AsfDocument& asf, int64_t frames, AngleUnit unit) {
  AmcDocument amc;
  amc.fully_specified = true;
  amc.angle_unit = unit;
  amc.tracks.push_back({"root", static_cast<uint32_t>(asf.root.order.size()), 0});
  for (const AsfBone& b : asf.bones) {
    if (!b.dofs.empty()) amc.tracks.push_back({b.name, static_cast<uint32_t>(b.dofs.size()), 0});
  }
  uint32_t offset = 0;
  for (auto& t : amc.tracks) {
    t.first_value = offset;
    offset += t.value_count;
  }
  amc.values_per_frame = offset;
  for (uint32_t t = 0; t < amc.tracks.size(); ++t) amc.line_order.push_back(t);
  amc.frame_labels.resize(static_cast<size_t>(frames));
  for (int64_t f = 0; f < frames; ++f) amc.frame_labels[static_cast<size_t>(f)] = f + 1;
  amc.values.assign(static_cast<size_t>(frames) * offset, 0.0);
  return amc;
}

bool LayoutMatches(const AsfDocument& layout, const Skeleton& skel) {
  if (layout.canonical_order.size() != layout.bones.size()) return false;
  if (skel.joint_count() != static_cast<int32_t>(layout.bones.size()) + 1) return false;
  if (skel.names[0] != "root" || skel.parents[0] != -1) return false;
  std::vector<int32_t> joint_of_bone(layout.bones.size(), -1);
  for (size_t k = 0; k < layout.canonical_order.size(); ++k) {
    const size_t b = static_cast<size_t>(layout.canonical_order[k]);
    const int32_t j = static_cast<int32_t>(k) + 1;
    joint_of_bone[b] = j;
    const int32_t parent = layout.bones[b].parent < 0 ? 0 : joint_of_bone[static_cast<size_t>(layout.bones[b].parent)];
    if (skel.names[static_cast<size_t>(j)] != layout.bones[b].name || skel.parents[static_cast<size_t>(j)] != parent) return false;
  }
  return true;
}

struct LossTracker {
  std::vector<double> max_residual;
  void Report(const std::vector<std::string>& names, Diagnostics& diag) const {
    for (size_t i = 0; i < max_residual.size(); ++i) {
      if (max_residual[i] > kLossyResidualRad) {
        SourceLocation w;
        diag.Warning(DiagCode::kLossy, w,
                     "joint '" + names[i] + "': its dofs cannot express the rotation exactly (up to " +
                         internal::FormatDouble(internal::RoundSignificant(max_residual[i] * kRadToDeg, 3)) + " degrees off)");
      }
    }
  }
};

// First value of each bone's track in an AMC row (-1: the bone has no track).
std::vector<int64_t> TrackStarts(const AsfDocument& asf, const AmcDocument& amc) {
  std::vector<int64_t> first_value(asf.bones.size(), -1);
  for (const auto& t : amc.tracks) {
    if (t.name != "root") first_value[static_cast<size_t>(*asf.FindBone(t.name))] = t.first_value;
  }
  return first_value;
}

// What FromLayout needs per bone of the layout: its joint, axis rotation C, rotation dof
// axes and a child without translation dofs, to read the `l` dof from.
struct LayoutBones {
  std::vector<int32_t> joint_of_bone;
  std::vector<Mat3> c, cinv;
  std::vector<std::vector<int>> axes;
  std::vector<int32_t> length_child;
};

LayoutBones PrepareLayout(const AsfDocument& asf, double asf_k) {
  const size_t nb = asf.bones.size();
  LayoutBones out;
  out.joint_of_bone.assign(nb, -1);
  for (size_t k = 0; k < nb; ++k) out.joint_of_bone[static_cast<size_t>(asf.canonical_order[k])] = static_cast<int32_t>(k) + 1;
  out.c.resize(nb);
  out.cinv.resize(nb);
  out.axes.resize(nb);
  out.length_child.assign(nb, -1);
  for (size_t b = 0; b < nb; ++b) {
    out.c[b] = MatrixFromEuler(ToVec(asf.bones[b].axis) * asf_k, asf.bones[b].axis_order);
    out.cinv[b] = out.c[b].transpose();
    out.axes[b] = RotationAxes(asf.bones[b].dofs);
  }
  for (size_t b = 0; b < nb; ++b) {
    const int32_t p = asf.bones[b].parent;
    bool has_t = false;
    for (AsfDof d : asf.bones[b].dofs) has_t |= IsTranslationDof(d);
    if (p >= 0 && !has_t && out.length_child[static_cast<size_t>(p)] < 0) {
      out.length_child[static_cast<size_t>(p)] = static_cast<int32_t>(b);
    }
  }
  return out;
}

AsfAmcDocuments FromLayout(const Motion& motion, const AsfDocument& layout, const AsfFromCanonicalOptions& options,
                           Diagnostics& diag) {
  AsfAmcDocuments out;
  out.asf = layout;
  const AsfDocument& asf = out.asf;
  const Clip& clip = motion.clip;
  const AngleUnit unit = options.amc_angle_unit.value_or(asf.units.angle_unit());
  const double asf_k = asf.units.angle_unit() == AngleUnit::kDegrees ? kDegToRad : 1.0;
  out.amc = EmptyAmc(asf, clip.frame_count, unit);
  AmcDocument& amc = out.amc;
  const size_t nb = asf.bones.size();
  const std::vector<int64_t> first_value = TrackStarts(asf, amc);
  const LayoutBones bones = PrepareLayout(asf, asf_k);
  const Mat3 root_c = MatrixFromEuler(ToVec(asf.root.orientation) * asf_k, asf.root.axis);
  const std::vector<int> root_axes = RotationAxes(asf.root.order);
  LossTracker loss;
  loss.max_residual.assign(static_cast<size_t>(motion.skeleton.joint_count()), 0.0);
  Vec3 root_angles = Vec3::Zero();
  std::vector<Vec3> angles(nb, Vec3::Zero());
  std::vector<double> extra_length(nb, 0.0);
  for (int64_t f = 0; f < clip.frame_count; ++f) {
    const bool near_previous = f > 0 && !options.principal_angles;
    double* row = amc.values.data() + static_cast<size_t>(f) * amc.values_per_frame;
    const Mat3 root_m = root_c.transpose() * clip.rotations[clip.index(f, 0)].toRotationMatrix() * root_c;
    loss.max_residual[0] = std::max(loss.max_residual[0], Decompose(root_m, root_axes, near_previous, root_angles));
    const Vec3 root_t = clip.translation(f, 0);
    for (size_t k = 0; k < asf.root.order.size(); ++k) {
      const AsfDof d = asf.root.order[k];
      row[k] = IsTranslationDof(d) ? Written(root_t[DofAxis(d)]) : WrittenAngle(root_angles[DofAxis(d)], unit);
    }
    for (size_t b = 0; b < nb; ++b) extra_length[b] = 0.0;
    for (int32_t bi : asf.canonical_order) {
      const size_t b = static_cast<size_t>(bi);
      const AsfBone& bone = asf.bones[b];
      const int32_t j = bones.joint_of_bone[b];
      if (bones.length_child[b] >= 0) {
        const Vec3 d = ToVec(bone.direction);
        const double dd = d.squaredNorm();
        if (dd > 0) {
          const Vec3 ct = clip.translation(f, bones.joint_of_bone[static_cast<size_t>(bones.length_child[b])]);
          extra_length[b] = ct.dot(d) / dd - bone.length;
        }
      }
      if (first_value[b] < 0) continue;
      const Mat3 m = bones.cinv[b] * clip.rotations[clip.index(f, j)].toRotationMatrix() * bones.c[b];
      const double residual = Decompose(m, bones.axes[b], near_previous, angles[b]);
      loss.max_residual[static_cast<size_t>(j)] = std::max(loss.max_residual[static_cast<size_t>(j)], residual);
      Vec3 base = Vec3::Zero();
      if (bone.parent >= 0) {
        const AsfBone& pb = asf.bones[static_cast<size_t>(bone.parent)];
        base = ToVec(pb.direction) * (pb.length + extra_length[static_cast<size_t>(bone.parent)]);
      }
      const Vec3 t = bones.cinv[b] * (clip.translation(f, j) - base);
      double* v = row + first_value[b];
      for (size_t k = 0; k < bone.dofs.size(); ++k) {
        const AsfDof d = bone.dofs[k];
        if (IsRotationDof(d)) v[k] = WrittenAngle(angles[b][DofAxis(d)], unit);
        else if (IsTranslationDof(d)) v[k] = Written(t[DofAxis(d)]);
        else v[k] = Written(extra_length[b]);
      }
    }
  }
  loss.Report(motion.skeleton.names, diag);
  return out;
}

// False (with an error) for a motion the generic layout cannot write; warns about scales.
bool CheckGenericMotion(const Motion& motion, Diagnostics& diag) {
  const Skeleton& skel = motion.skeleton;
  const int32_t nj = skel.joint_count();
  const SourceLocation nowhere;
  if (nj == 0) {
    diag.Error(DiagCode::kInvalidArgument, nowhere, "the motion has no joints");
    return false;
  }
  for (int32_t j = 1; j < nj; ++j) {
    if (skel.parents[static_cast<size_t>(j)] < 0) {
      diag.Error(DiagCode::kUnsupported, nowhere,
                 "ASF needs a single root; joint '" + skel.names[static_cast<size_t>(j)] + "' is a second root");
      return false;
    }
  }
  if (motion.clip.has_scales()) {
    for (const Vec3& s : motion.clip.scales) {
      if ((s - Vec3::Ones()).cwiseAbs().maxCoeff() > 1e-9) {
        diag.Warning(DiagCode::kLossy, nowhere, "ASF/AMC has no scale; joint scales are dropped");
        break;
      }
    }
  }
  return true;
}

// Per joint: does it rotate, is its translation animated, its constant offset.
struct JointActivity {
  std::vector<uint8_t> rotates, moves;
  std::vector<Vec3> offset;
};

JointActivity AnalyzeJoints(const Skeleton& skel, const Clip& clip) {
  const int32_t nj = skel.joint_count();
  const int64_t frames = clip.frame_count;
  JointActivity out;
  out.rotates.assign(static_cast<size_t>(nj), 0);
  out.moves.assign(static_cast<size_t>(nj), 0);
  out.offset.resize(static_cast<size_t>(nj));
  for (int32_t j = 0; j < nj; ++j) {
    const size_t js = static_cast<size_t>(j);
    out.offset[js] = frames > 0 ? clip.translation(0, j) : skel.rest_local[js].translation;
    for (int64_t f = 0; f < frames; ++f) {
      if (clip.rotations[clip.index(f, j)].vec().norm() > 1e-15) out.rotates[js] = 1;
      if ((clip.translation(f, j) - out.offset[js]).norm() > 1e-12 * (1.0 + out.offset[js].norm())) out.moves[js] = 1;
    }
    if (frames == 0 && !skel.rest_local[js].rotation.vec().isZero()) out.rotates[js] = 1;
  }
  return out;
}

// Version, name, units and documentation of a generic ASF.
void SetGenericHeader(const Motion& motion, AsfDocument& asf) {
  asf.version = "1.10";
  asf.name = motion.clip.name.empty() ? "mocapkit" : motion.clip.name;
  std::string safe_name;
  for (char ch : asf.name) safe_name += (static_cast<unsigned char>(ch) <= ' ') ? '_' : ch;
  asf.name = safe_name;
  asf.has_units = true;
  asf.units.mass = 1.0;
  asf.units.angle = AngleUnit::kDegrees;
  // `length L` declares 1/L inch per unit (the CMU convention); an unknown unit is not declared.
  const CoordinateSystem& coords = motion.skeleton.coords;
  if (coords.unit_known()) asf.units.length = MetersPerUnitToAsfLength(coords.meters_per_unit);
  asf.documentation.push_back("  written by mocapkit from a canonical motion; lengths in " +
                              (coords.unit_known() ? UnitName(coords.meters_per_unit) : std::string("an unknown unit")) +
                              ", " + AxisSystemName(coords.axes));
}

// Hierarchy lines and canonical order (bones were created parents first).
void SetHierarchy(AsfDocument& asf) {
  for (size_t b = 0; b < asf.bones.size(); ++b) asf.canonical_order.push_back(static_cast<int32_t>(b));
  AsfHierarchyLine root_line;
  root_line.parent = "root";
  std::vector<AsfHierarchyLine> lines(asf.bones.size());
  for (size_t b = 0; b < asf.bones.size(); ++b) {
    const int32_t p = asf.bones[b].parent;
    (p < 0 ? root_line : lines[static_cast<size_t>(p)]).children.push_back(asf.bones[b].name);
  }
  if (!root_line.children.empty()) asf.hierarchy.push_back(std::move(root_line));
  for (size_t b = 0; b < asf.bones.size(); ++b) {
    if (lines[b].children.empty()) continue;
    lines[b].parent = asf.bones[b].name;
    asf.hierarchy.push_back(std::move(lines[b]));
  }
}

// The animated dofs of one generic bone.
struct GenericChannel {
  int32_t joint;
  std::vector<int> axes;
  bool translate;
  Vec3 base;  // the bone's start at rest relative to its parent joint
};

// The bones of a generic ASF: one per joint (the root joint may be the ASF root), plus
// dofless bones for fixed offsets that are not the parent's bone vector and for end sites
// that are not a bone's tip.
class GenericBones {
 public:
  GenericBones(const Motion& motion, const AsfFromCanonicalOptions& options, AsfDocument& asf, Diagnostics& diag);

  std::vector<int> root_axes;
  std::vector<GenericChannel> channels;  // the bones with dofs
  std::vector<int32_t> channel_of_bone;  // index into channels, or -1

 private:
  std::vector<int> AxesFor(int32_t j, bool need_three) const;
  int32_t AddBone(const std::string& name, int32_t parent_bone, const Vec3& v);
  void AddJoint(int32_t j);

  const Motion& motion_;
  const AsfFromCanonicalOptions& options_;
  AsfDocument& asf_;
  Diagnostics& diag_;
  const JointActivity activity_;
  const bool channels_ok_;
  const bool root_is_asf_root_;
  std::unordered_set<std::string> used_;
  std::vector<int32_t> bone_of_joint_;  // -1: the ASF root
  std::vector<Vec3> vec_;               // bone vector of each joint's bone
  std::vector<std::vector<int32_t>> children_;
  std::vector<std::vector<size_t>> sites_;
};

GenericBones::GenericBones(const Motion& motion, const AsfFromCanonicalOptions& options, AsfDocument& asf, Diagnostics& diag)
    : motion_(motion),
      options_(options),
      asf_(asf),
      diag_(diag),
      activity_(AnalyzeJoints(motion.skeleton, motion.clip)),
      channels_ok_(options.channels && options.channels->size() == static_cast<size_t>(motion.skeleton.joint_count())),
      root_is_asf_root_(internal::EqualsNoCase(motion.skeleton.names[0], "root")) {
  const Skeleton& skel = motion.skeleton;
  const int32_t nj = skel.joint_count();
  used_.insert("root");
  root_axes = AxesFor(0, true);
  asf_.root.order = {AsfDof::kTx, AsfDof::kTy, AsfDof::kTz};
  for (int a : root_axes) asf_.root.order.push_back(static_cast<AsfDof>(static_cast<int>(AsfDof::kRx) + a));
  bone_of_joint_.assign(static_cast<size_t>(nj), -1);
  vec_.assign(static_cast<size_t>(nj), Vec3::Zero());
  children_.resize(static_cast<size_t>(nj));
  sites_.resize(static_cast<size_t>(nj));
  for (int32_t j = 1; j < nj; ++j) children_[static_cast<size_t>(skel.parents[static_cast<size_t>(j)])].push_back(j);
  for (size_t e = 0; e < skel.end_sites.size(); ++e) {
    const int32_t p = skel.end_sites[e].parent;
    if (p >= 0 && p < nj) sites_[static_cast<size_t>(p)].push_back(e);
  }
  for (int32_t j = 0; j < nj; ++j) AddJoint(j);
  channel_of_bone.resize(asf_.bones.size(), -1);
}

std::vector<int> GenericBones::AxesFor(int32_t j, bool need_three) const {
  std::vector<int> axes;
  if (channels_ok_) axes = AxesFromChannels((*options_.channels)[static_cast<size_t>(j)]);
  if (axes.empty() || (need_three && axes.size() != 3)) axes = {0, 1, 2};
  return axes;
}

int32_t GenericBones::AddBone(const std::string& name, int32_t parent_bone, const Vec3& v) {
  AsfBone b;
  b.id = static_cast<int64_t>(asf_.bones.size()) + 1;
  b.name = name;
  b.parent = parent_bone;
  SetVector(b, v);
  asf_.bones.push_back(std::move(b));
  return static_cast<int32_t>(asf_.bones.size()) - 1;
}

void GenericBones::AddJoint(int32_t j) {
  const Skeleton& skel = motion_.skeleton;
  const size_t js = static_cast<size_t>(j);
  const std::string name = Sanitize(skel.names[js], j, j == 0, used_);
  if (name != skel.names[js] && !(j == 0 && root_is_asf_root_)) {
    diag_.Warning(DiagCode::kLossy, SourceLocation(), "joint '" + skel.names[js] + "' written as ASF bone '" + name + "'");
  }
  Vec3 base = Vec3::Zero();  // where this joint starts relative to its attach bone's end
  int32_t attach = -1;
  if (j > 0) {
    const int32_t p = skel.parents[js];
    attach = bone_of_joint_[static_cast<size_t>(p)];
    const Vec3 diff = activity_.offset[js] - vec_[static_cast<size_t>(p)];
    if (activity_.moves[js]) {
      base = vec_[static_cast<size_t>(p)];
    } else if (diff.norm() > 1e-12 * (1.0 + activity_.offset[js].norm())) {
      attach = AddBone(Sanitize(skel.names[js] + "_offset", j, false, used_), attach, diff);
    }
  }
  // This joint's own bone vector: to its first child, else its first end site.
  Vec3 v = Vec3::Zero();
  if (!children_[js].empty()) {
    v = activity_.offset[static_cast<size_t>(children_[js][0])];
  } else if (!sites_[js].empty()) {
    v = skel.end_sites[sites_[js][0]].offset;
  }
  if (j == 0 && root_is_asf_root_) {
    v = Vec3::Zero();
    bone_of_joint_[js] = -1;
  } else {
    bone_of_joint_[js] = AddBone(name, attach, v);
  }
  vec_[js] = v;
  const int32_t own = bone_of_joint_[js];
  // End sites that are not this bone's tip become dofless leaf bones.
  for (size_t k = 0; k < sites_[js].size(); ++k) {
    const Vec3 site = skel.end_sites[sites_[js][k]].offset;
    if (k == 0 && children_[js].empty() && own >= 0) continue;
    std::string site_name = skel.end_sites[sites_[js][k]].name;
    if (site_name.empty()) site_name = skel.names[js] + (k == 0 ? "_end" : "_end" + std::to_string(k + 1));
    AddBone(Sanitize(site_name, j, false, used_), own, site - v);
  }
  if (j > 0 && (activity_.rotates[js] || activity_.moves[js])) {
    AsfBone& bone = asf_.bones[static_cast<size_t>(own)];
    GenericChannel ch{j, activity_.rotates[js] ? AxesFor(j, false) : std::vector<int>{}, activity_.moves[js] != 0, base};
    if (ch.translate) bone.dofs = {AsfDof::kTx, AsfDof::kTy, AsfDof::kTz};
    for (int a : ch.axes) bone.dofs.push_back(static_cast<AsfDof>(static_cast<int>(AsfDof::kRx) + a));
    if (channel_of_bone.size() < asf_.bones.size()) channel_of_bone.resize(asf_.bones.size(), -1);
    channel_of_bone[static_cast<size_t>(own)] = static_cast<int32_t>(channels.size());
    channels.push_back(std::move(ch));
  }
}

// The AMC rows of a generic ASF (degrees); reports the rotations its dofs cannot express.
void WriteGenericFrames(const Motion& motion, const AsfDocument& asf, const GenericBones& bones, AmcDocument& amc,
                        Diagnostics& diag) {
  const Clip& clip = motion.clip;
  LossTracker loss;
  loss.max_residual.assign(static_cast<size_t>(motion.skeleton.joint_count()), 0.0);
  Vec3 root_angles = Vec3::Zero();
  std::vector<Vec3> angles(bones.channels.size(), Vec3::Zero());
  const std::vector<int64_t> first_value = TrackStarts(asf, amc);
  for (int64_t f = 0; f < clip.frame_count; ++f) {
    double* row = amc.values.data() + static_cast<size_t>(f) * amc.values_per_frame;
    const Vec3 t0 = clip.translation(f, 0);
    loss.max_residual[0] = std::max(
        loss.max_residual[0], Decompose(clip.rotations[clip.index(f, 0)].toRotationMatrix(), bones.root_axes, f > 0, root_angles));
    for (size_t k = 0; k < asf.root.order.size(); ++k) {
      const AsfDof d = asf.root.order[k];
      row[k] = IsTranslationDof(d) ? Written(t0[DofAxis(d)]) : WrittenAngle(root_angles[DofAxis(d)], AngleUnit::kDegrees);
    }
    for (size_t b = 0; b < asf.bones.size(); ++b) {
      const int32_t ci = bones.channel_of_bone[b];
      if (ci < 0) continue;
      const GenericChannel& ch = bones.channels[static_cast<size_t>(ci)];
      Vec3& a = angles[static_cast<size_t>(ci)];
      const double residual = Decompose(clip.rotations[clip.index(f, ch.joint)].toRotationMatrix(), ch.axes, f > 0, a);
      loss.max_residual[static_cast<size_t>(ch.joint)] = std::max(loss.max_residual[static_cast<size_t>(ch.joint)], residual);
      const Vec3 t = clip.translation(f, ch.joint) - ch.base;
      double* v = row + first_value[b];
      const AsfBone& bone = asf.bones[b];
      for (size_t k = 0; k < bone.dofs.size(); ++k) {
        const AsfDof d = bone.dofs[k];
        v[k] = IsTranslationDof(d) ? Written(t[DofAxis(d)]) : WrittenAngle(a[DofAxis(d)], AngleUnit::kDegrees);
      }
    }
  }
  loss.Report(motion.skeleton.names, diag);
}

AsfAmcDocuments Generic(const Motion& motion, const AsfFromCanonicalOptions& options, Diagnostics& diag) {
  AsfAmcDocuments out;
  if (!CheckGenericMotion(motion, diag)) return out;
  SetGenericHeader(motion, out.asf);
  const GenericBones bones(motion, options, out.asf, diag);
  SetHierarchy(out.asf);
  out.amc = EmptyAmc(out.asf, motion.clip.frame_count, AngleUnit::kDegrees);
  WriteGenericFrames(motion, out.asf, bones, out.amc, diag);
  return out;
}

}  // namespace

bool AmcAnglesArePrincipal(const AsfDocument& asf, const AmcDocument& amc) {
  const double half_turn = amc.angle_unit.value_or(asf.units.angle_unit()) == AngleUnit::kDegrees ? 180.0 : kPi;
  for (const AmcDocument::Track& t : amc.tracks) {
    const std::vector<AsfDof>* dofs = &asf.root.order;
    if (t.name != "root") {
      const auto b = asf.FindBone(t.name);
      if (!b) continue;
      dofs = &asf.bones[static_cast<size_t>(*b)].dofs;
    }
    if (dofs->size() != t.value_count) continue;
    std::vector<size_t> rot;
    for (size_t k = 0; k < dofs->size(); ++k) {
      if (IsRotationDof((*dofs)[k])) rot.push_back(k);
    }
    for (int64_t f = 0; f < amc.stored_frames(); ++f) {
      const double* v = amc.values.data() + static_cast<size_t>(f) * amc.values_per_frame + t.first_value;
      for (size_t r = 0; r < rot.size(); ++r) {
        const double limit = (rot.size() == 3 && r == 1) ? 0.5 * half_turn : half_turn;
        if (std::abs(v[rot[r]]) > limit) return false;
      }
    }
  }
  return true;
}

AsfAmcDocuments FromCanonical(const Motion& motion, const AsfFromCanonicalOptions& options, Diagnostics& diagnostics) {
  if (options.layout && LayoutMatches(*options.layout, motion.skeleton)) {
    return FromLayout(motion, *options.layout, options, diagnostics);
  }
  return Generic(motion, options, diagnostics);
}

}  // namespace mocap::formats
