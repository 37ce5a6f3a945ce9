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

AsfAmcDocuments FromLayout(const Motion& motion, const AsfDocument& layout, const AsfFromCanonicalOptions& options,
                           Diagnostics& diag) {
  AsfAmcDocuments out;
  out.asf = layout;
  const AsfDocument& asf = out.asf;
  const Skeleton& skel = motion.skeleton;
  const Clip& clip = motion.clip;
  const AngleUnit unit = options.amc_angle_unit.value_or(asf.units.angle_unit());
  const double asf_k = asf.units.angle_unit() == AngleUnit::kDegrees ? kDegToRad : 1.0;
  out.amc = EmptyAmc(asf, clip.frame_count, unit);
  AmcDocument& amc = out.amc;
  const size_t nb = asf.bones.size();
  std::vector<int32_t> joint_of_bone(nb, -1);
  for (size_t k = 0; k < nb; ++k) joint_of_bone[static_cast<size_t>(asf.canonical_order[k])] = static_cast<int32_t>(k) + 1;
  std::vector<int64_t> first_value(nb, -1);
  for (const auto& t : amc.tracks) {
    if (t.name != "root") first_value[static_cast<size_t>(*asf.FindBone(t.name))] = t.first_value;
  }
  std::vector<Mat3> c(nb), cinv(nb);
  std::vector<std::vector<int>> axes(nb);
  std::vector<int32_t> length_child(nb, -1);  // a child without translation dofs, to read `l` from
  for (size_t b = 0; b < nb; ++b) {
    c[b] = MatrixFromEuler(ToVec(asf.bones[b].axis) * asf_k, asf.bones[b].axis_order);
    cinv[b] = c[b].transpose();
    axes[b] = RotationAxes(asf.bones[b].dofs);
  }
  for (size_t b = 0; b < nb; ++b) {
    const int32_t p = asf.bones[b].parent;
    bool has_t = false;
    for (AsfDof d : asf.bones[b].dofs) has_t |= IsTranslationDof(d);
    if (p >= 0 && !has_t && length_child[static_cast<size_t>(p)] < 0) length_child[static_cast<size_t>(p)] = static_cast<int32_t>(b);
  }
  const Mat3 root_c = MatrixFromEuler(ToVec(asf.root.orientation) * asf_k, asf.root.axis);
  const std::vector<int> root_axes = RotationAxes(asf.root.order);
  LossTracker loss;
  loss.max_residual.assign(static_cast<size_t>(skel.joint_count()), 0.0);
  Vec3 root_angles = Vec3::Zero();
  std::vector<Vec3> angles(nb, Vec3::Zero());
  std::vector<double> extra_length(nb, 0.0);
  for (int64_t f = 0; f < clip.frame_count; ++f) {
    double* row = amc.values.data() + static_cast<size_t>(f) * amc.values_per_frame;
    {
      const Mat3 m = root_c.transpose() * clip.rotations[clip.index(f, 0)].toRotationMatrix() * root_c;
      loss.max_residual[0] = std::max(loss.max_residual[0], Decompose(m, root_axes, f > 0 && !options.principal_angles, root_angles));
      const Vec3 t = clip.translations[clip.index(f, 0)];
      for (size_t k = 0; k < asf.root.order.size(); ++k) {
        const AsfDof d = asf.root.order[k];
        row[k] = IsTranslationDof(d) ? Written(t[DofAxis(d)]) : WrittenAngle(root_angles[DofAxis(d)], unit);
      }
    }
    for (size_t b = 0; b < nb; ++b) extra_length[b] = 0.0;
    for (int32_t bi : asf.canonical_order) {
      const size_t b = static_cast<size_t>(bi);
      const AsfBone& bone = asf.bones[b];
      const int32_t j = joint_of_bone[b];
      if (length_child[b] >= 0) {
        const Vec3 d = ToVec(bone.direction);
        const double dd = d.squaredNorm();
        if (dd > 0) {
          const Vec3 ct = clip.translations[clip.index(f, joint_of_bone[static_cast<size_t>(length_child[b])])];
          extra_length[b] = ct.dot(d) / dd - bone.length;
        }
      }
      if (first_value[b] < 0) continue;
      const Mat3 m = cinv[b] * clip.rotations[clip.index(f, j)].toRotationMatrix() * c[b];
      const double residual = Decompose(m, axes[b], f > 0 && !options.principal_angles, angles[b]);
      loss.max_residual[static_cast<size_t>(j)] = std::max(loss.max_residual[static_cast<size_t>(j)], residual);
      Vec3 base = Vec3::Zero();
      if (bone.parent >= 0) {
        const AsfBone& pb = asf.bones[static_cast<size_t>(bone.parent)];
        base = ToVec(pb.direction) * (pb.length + extra_length[static_cast<size_t>(bone.parent)]);
      }
      const Vec3 t = cinv[b] * (clip.translations[clip.index(f, j)] - base);
      double* v = row + first_value[b];
      for (size_t k = 0; k < bone.dofs.size(); ++k) {
        const AsfDof d = bone.dofs[k];
        if (IsRotationDof(d)) v[k] = WrittenAngle(angles[b][DofAxis(d)], unit);
        else if (IsTranslationDof(d)) v[k] = Written(t[DofAxis(d)]);
        else v[k] = Written(extra_length[b]);
      }
    }
  }
  loss.Report(skel.names, diag);
  return out;
}

AsfAmcDocuments Generic(const Motion& motion, const AsfFromCanonicalOptions& options, Diagnostics& diag) {
  AsfAmcDocuments out;
  const Skeleton& skel = motion.skeleton;
  const Clip& clip = motion.clip;
  const int32_t nj = skel.joint_count();
  SourceLocation nowhere;
  if (nj == 0) {
    diag.Error(DiagCode::kInvalidArgument, nowhere, "the motion has no joints");
    return out;
  }
  for (int32_t j = 1; j < nj; ++j) {
    if (skel.parents[static_cast<size_t>(j)] < 0) {
      diag.Error(DiagCode::kUnsupported, nowhere,
                 "ASF needs a single root; joint '" + skel.names[static_cast<size_t>(j)] + "' is a second root");
      return out;
    }
  }
  if (clip.has_scales()) {
    for (const Vec3& s : clip.scales) {
      if ((s - Vec3::Ones()).cwiseAbs().maxCoeff() > 1e-9) {
        diag.Warning(DiagCode::kLossy, nowhere, "ASF/AMC has no scale; joint scales are dropped");
        break;
      }
    }
  }
  const int64_t frames = clip.frame_count;
  // Per joint: does it rotate, is its translation animated, its constant offset.
  std::vector<uint8_t> rotates(static_cast<size_t>(nj), 0), moves(static_cast<size_t>(nj), 0);
  std::vector<Vec3> offset(static_cast<size_t>(nj));
  for (int32_t j = 0; j < nj; ++j) {
    const size_t js = static_cast<size_t>(j);
    offset[js] = frames > 0 ? clip.translations[clip.index(0, j)] : skel.rest_local[js].translation;
    for (int64_t f = 0; f < frames; ++f) {
      if (clip.rotations[clip.index(f, j)].vec().norm() > 1e-15) rotates[js] = 1;
      if ((clip.translations[clip.index(f, j)] - offset[js]).norm() > 1e-12 * (1.0 + offset[js].norm())) moves[js] = 1;
    }
    if (frames == 0 && !skel.rest_local[js].rotation.vec().isZero()) rotates[js] = 1;
  }
  const bool channels_ok = options.channels && options.channels->size() == static_cast<size_t>(nj);
  auto axes_for = [&](int32_t j, bool need_three) {
    std::vector<int> axes;
    if (channels_ok) axes = AxesFromChannels((*options.channels)[static_cast<size_t>(j)]);
    if (axes.empty() || (need_three && axes.size() != 3)) axes = {0, 1, 2};
    return axes;
  };

  AsfDocument& asf = out.asf;
  asf.version = "1.10";
  asf.name = clip.name.empty() ? "mocapkit" : clip.name;
  std::string safe_name;
  for (char ch : asf.name) safe_name += (static_cast<unsigned char>(ch) <= ' ') ? '_' : ch;
  asf.name = safe_name;
  asf.has_units = true;
  asf.units.mass = 1.0;
  asf.units.length = 1.0;
  asf.units.angle = AngleUnit::kDegrees;
  asf.documentation.push_back(std::string("  written by mocapkit from a canonical motion; lengths in source units (") +
                              LengthUnitName(skel.unit) + ")");
  std::unordered_set<std::string> used;
  used.insert("root");
  const bool root_is_asf_root = internal::EqualsNoCase(skel.names[0], "root");
  const std::vector<int> root_axes = axes_for(0, true);
  asf.root.order = {AsfDof::kTx, AsfDof::kTy, AsfDof::kTz};
  for (int a : root_axes) asf.root.order.push_back(static_cast<AsfDof>(static_cast<int>(AsfDof::kRx) + a));

  std::vector<int32_t> bone_of_joint(static_cast<size_t>(nj), -1);  // -1: the ASF root
  std::vector<Vec3> vec(static_cast<size_t>(nj), Vec3::Zero());    // bone vector of each joint's bone
  std::vector<std::vector<int32_t>> children(static_cast<size_t>(nj));
  std::vector<std::vector<size_t>> sites(static_cast<size_t>(nj));
  for (int32_t j = 1; j < nj; ++j) children[static_cast<size_t>(skel.parents[static_cast<size_t>(j)])].push_back(j);
  for (size_t e = 0; e < skel.end_sites.size(); ++e) {
    const int32_t p = skel.end_sites[e].parent;
    if (p >= 0 && p < nj) sites[static_cast<size_t>(p)].push_back(e);
  }
  auto add_bone = [&](const std::string& name, int32_t parent_bone, const Vec3& v) {
    AsfBone b;
    b.id = static_cast<int64_t>(asf.bones.size()) + 1;
    b.name = name;
    b.parent = parent_bone;
    SetVector(b, v);
    asf.bones.push_back(std::move(b));
    return static_cast<int32_t>(asf.bones.size()) - 1;
  };
  struct Channel {
    int32_t joint;
    std::vector<int> axes;
    bool translate;
    Vec3 base;  // the bone's start at rest relative to its parent joint
  };
  std::vector<Channel> animated_bones;  // parallel to bones with dofs, filled below
  std::vector<int32_t> channel_of_bone;
  for (int32_t j = 0; j < nj; ++j) {
    const size_t js = static_cast<size_t>(j);
    const std::string name = Sanitize(skel.names[js], j, j == 0, used);
    if (name != skel.names[js] && !(j == 0 && root_is_asf_root)) {
      diag.Warning(DiagCode::kLossy, nowhere, "joint '" + skel.names[js] + "' written as ASF bone '" + name + "'");
    }
    Vec3 base = Vec3::Zero();  // where this joint starts relative to its attach bone's end
    int32_t attach = -1;
    if (j > 0) {
      const int32_t p = skel.parents[js];
      attach = bone_of_joint[static_cast<size_t>(p)];
      const Vec3 diff = offset[js] - vec[static_cast<size_t>(p)];
      if (moves[js]) {
        base = vec[static_cast<size_t>(p)];
      } else if (diff.norm() > 1e-12 * (1.0 + offset[js].norm())) {
        attach = add_bone(Sanitize(skel.names[js] + "_offset", j, false, used), attach, diff);
      }
    }
    // This joint's own bone vector: to its first child, else its first end site.
    Vec3 v = Vec3::Zero();
    if (!children[js].empty()) {
      v = offset[static_cast<size_t>(children[js][0])];
    } else if (!sites[js].empty()) {
      v = skel.end_sites[sites[js][0]].offset;
    }
    if (j == 0 && root_is_asf_root) {
      v = Vec3::Zero();
      bone_of_joint[js] = -1;
    } else {
      bone_of_joint[js] = add_bone(name, attach, v);
    }
    vec[js] = v;
    const int32_t own = bone_of_joint[js];
    // End sites that are not this bone's tip become dofless leaf bones.
    for (size_t k = 0; k < sites[js].size(); ++k) {
      const Vec3 site = skel.end_sites[sites[js][k]].offset;
      if (k == 0 && children[js].empty() && own >= 0) continue;
      std::string site_name = skel.end_sites[sites[js][k]].name;
      if (site_name.empty()) site_name = skel.names[js] + (k == 0 ? "_end" : "_end" + std::to_string(k + 1));
      add_bone(Sanitize(site_name, j, false, used), own, site - v);
    }
    if (j > 0 && (rotates[js] || moves[js])) {
      AsfBone& bone = asf.bones[static_cast<size_t>(own)];
      Channel ch{j, rotates[js] ? axes_for(j, false) : std::vector<int>{}, moves[js] != 0, base};
      if (ch.translate) bone.dofs = {AsfDof::kTx, AsfDof::kTy, AsfDof::kTz};
      for (int a : ch.axes) bone.dofs.push_back(static_cast<AsfDof>(static_cast<int>(AsfDof::kRx) + a));
      if (channel_of_bone.size() < asf.bones.size()) channel_of_bone.resize(asf.bones.size(), -1);
      channel_of_bone[static_cast<size_t>(own)] = static_cast<int32_t>(animated_bones.size());
      animated_bones.push_back(std::move(ch));
    }
  }
  channel_of_bone.resize(asf.bones.size(), -1);
  // Hierarchy lines and canonical order (bones were created parents first).
  for (size_t b = 0; b < asf.bones.size(); ++b) asf.canonical_order.push_back(static_cast<int32_t>(b));
  {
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
  out.amc = EmptyAmc(asf, frames, AngleUnit::kDegrees);
  AmcDocument& amc = out.amc;
  LossTracker loss;
  loss.max_residual.assign(static_cast<size_t>(nj), 0.0);
  Vec3 root_angles = Vec3::Zero();
  std::vector<Vec3> angles(animated_bones.size(), Vec3::Zero());
  std::vector<int64_t> first_value(asf.bones.size(), -1);
  for (const auto& t : amc.tracks) {
    if (t.name != "root") first_value[static_cast<size_t>(*asf.FindBone(t.name))] = t.first_value;
  }
  for (int64_t f = 0; f < frames; ++f) {
    double* row = amc.values.data() + static_cast<size_t>(f) * amc.values_per_frame;
    const Vec3 t0 = clip.translations[clip.index(f, 0)];
    loss.max_residual[0] = std::max(
        loss.max_residual[0], Decompose(clip.rotations[clip.index(f, 0)].toRotationMatrix(), root_axes, f > 0, root_angles));
    for (size_t k = 0; k < asf.root.order.size(); ++k) {
      const AsfDof d = asf.root.order[k];
      row[k] = IsTranslationDof(d) ? Written(t0[DofAxis(d)]) : WrittenAngle(root_angles[DofAxis(d)], AngleUnit::kDegrees);
    }
    for (size_t b = 0; b < asf.bones.size(); ++b) {
      const int32_t ci = channel_of_bone[b];
      if (ci < 0) continue;
      const Channel& ch = animated_bones[static_cast<size_t>(ci)];
      Vec3& a = angles[static_cast<size_t>(ci)];
      const double residual = Decompose(clip.rotations[clip.index(f, ch.joint)].toRotationMatrix(), ch.axes, f > 0, a);
      loss.max_residual[static_cast<size_t>(ch.joint)] = std::max(loss.max_residual[static_cast<size_t>(ch.joint)], residual);
      const Vec3 t = clip.translations[clip.index(f, ch.joint)] - ch.base;
      double* v = row + first_value[b];
      const AsfBone& bone = asf.bones[b];
      for (size_t k = 0; k < bone.dofs.size(); ++k) {
        const AsfDof d = bone.dofs[k];
        v[k] = IsTranslationDof(d) ? Written(t[DofAxis(d)]) : WrittenAngle(a[DofAxis(d)], AngleUnit::kDegrees);
      }
    }
  }
  loss.Report(skel.names, diag);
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
    for (int64_t f = 0; f < amc.frame_count(); ++f) {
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
