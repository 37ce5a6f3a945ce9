// SPDX-License-Identifier: MIT
// BVH document <-> canonical Skeleton + Clip. The one place where BVH's conventions (degrees,
// listed channel order, position channels replacing the OFFSET) are interpreted.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>
#include <string>

#include "mocap/formats/bvh.h"
#include "mocap/skeleton/transform.h"

namespace mocap::formats {
namespace {

// q * (rotation about `axis` by angle_rad), with the zero terms of the Hamilton product dropped.
void MultiplyByAxisRotation(double q[4], int axis, double angle_rad) {
  const double s = std::sin(0.5 * angle_rad);
  const double c = std::cos(0.5 * angle_rad);
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  switch (axis) {
    case 0: q[0] = c * x + s * w; q[1] = c * y + s * z; q[2] = c * z - s * y; q[3] = c * w - s * x; break;
    case 1: q[0] = c * x - s * z; q[1] = c * y + s * w; q[2] = c * z + s * x; q[3] = c * w - s * y; break;
    default: q[0] = c * x + s * y; q[1] = c * y - s * x; q[2] = c * z + s * w; q[3] = c * w - s * z; break;
  }
}

std::string Shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

SourceLocation WithFile(SourceLocation where, std::string_view file) {
  if (where.file.empty()) where.file = std::string(file);
  return where;
}

// Listed channel order for a rotation applied in `order` (kXYZ = Rz*Ry*Rx -> Z Y X).
std::vector<BvhChannel> RotationChannels(EulerOrder order) {
  const auto axes = EulerAxes(order);
  return {static_cast<BvhChannel>(3 + axes[2]), static_cast<BvhChannel>(3 + axes[1]), static_cast<BvhChannel>(3 + axes[0])};
}

// Rotation axes of a channel list in listed order.
std::vector<int> ListedRotationAxes(const std::vector<BvhChannel>& channels) {
  std::vector<int> axes;
  for (BvhChannel c : channels) {
    if (!IsPositionChannel(c)) axes.push_back(ChannelAxis(c));
  }
  return axes;
}

// The full order whose listed sequence starts with `listed` (missing axes appended, x, y, z).
EulerOrder CompletedOrder(std::vector<int> listed) {
  for (int a = 0; a < 3; ++a) {
    if (std::find(listed.begin(), listed.end(), a) == listed.end()) listed.push_back(a);
  }
  return *EulerOrderFromAxes(listed[2], listed[1], listed[0]);
}

std::string SanitizeName(const std::string& name) {
  std::string out = name;
  for (char& c : out) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u == 0x7f || c == '{' || c == '}') c = '_';
  }
  if (!out.empty() && (out[0] == '#' || (out[0] == '/' && out.size() > 1 && out[1] == '/'))) out[0] = '_';
  return out;
}

}  // namespace

ParseResult<Motion> ToCanonical(const BvhDocument& doc, std::string_view file_name) {
  ParseResult<Motion> result;
  Diagnostics& diag = result.diagnostics;
  SourceLocation file_only;
  file_only.file = std::string(file_name);

  const size_t joint_count = doc.joints.size();
  const size_t cc = doc.channel_count;
  if (doc.frame_count < 0 || doc.motion.size() != static_cast<size_t>(doc.frame_count) * cc) {
    diag.Error(DiagCode::kInvalidArgument, file_only, "document motion size does not match frame_count x channel_count");
    return result;
  }
  Motion motion;
  Skeleton& skeleton = motion.skeleton;
  struct Plan {
    std::vector<std::pair<int, uint32_t>> rotations;  // (axis, value index) in listed order
    int position_index[3] = {-1, -1, -1};
    bool has_position = false;
  };
  std::vector<Plan> plans(joint_count);
  for (size_t j = 0; j < joint_count; ++j) {
    const BvhDocument::Joint& joint = doc.joints[j];
    if (joint.parent >= static_cast<int32_t>(j) || joint.parent < -1 || joint.first_channel + joint.channels.size() > cc) {
      diag.Error(DiagCode::kInvalidArgument, WithFile(joint.where, file_name),
                 "document joint '" + joint.name + "' has an invalid parent or channel range");
      return result;
    }
    Transform rest;
    rest.translation = Vec3(joint.offset[0], joint.offset[1], joint.offset[2]);
    skeleton.AddJoint(joint.name, joint.parent, rest);
    for (const BvhDocument::EndSite& site : joint.end_sites) {
      EndSite e;
      e.parent = static_cast<int32_t>(j);
      e.offset = Vec3(site.offset[0], site.offset[1], site.offset[2]);
      skeleton.end_sites.push_back(e);
    }
    Plan& plan = plans[j];
    for (size_t k = 0; k < joint.channels.size(); ++k) {
      const uint32_t index = joint.first_channel + static_cast<uint32_t>(k);
      const BvhChannel c = joint.channels[k];
      if (IsPositionChannel(c)) {
        plan.position_index[ChannelAxis(c)] = static_cast<int>(index);
        plan.has_position = true;
      } else {
        plan.rotations.emplace_back(ChannelAxis(c), index);
      }
    }
  }
  if (std::string problem = skeleton.Validate(); !problem.empty()) {
    diag.Error(DiagCode::kBvhDuplicateName, file_only, "invalid skeleton: " + problem);
    return result;
  }

  Clip& clip = motion.clip;
  clip.joint_count = static_cast<int32_t>(joint_count);
  clip.frame_count = doc.frame_count;
  clip.frame_time_s = doc.frame_time_s;
  clip.rate = DetectFrameRate(doc.frame_time_s, doc.frame_time_text);
  const size_t n = static_cast<size_t>(doc.frame_count) * joint_count;
  clip.rotations.resize(n);
  clip.translations.resize(n);
  clip.translation_animated.assign(joint_count, 0);
  for (size_t j = 0; j < joint_count; ++j) clip.translation_animated[j] = plans[j].has_position ? 1 : 0;

  constexpr double kExtremeDeg = 1e6;  // beyond this, sin/cos of the angle lose all precision
  std::vector<uint8_t> extreme_reported(joint_count, 0);
  for (int64_t f = 0; f < doc.frame_count; ++f) {
    const double* row = doc.motion.data() + static_cast<size_t>(f) * cc;
    for (size_t j = 0; j < joint_count; ++j) {
      const Plan& plan = plans[j];
      const size_t out = clip.index(f, static_cast<int32_t>(j));
      double q[4] = {0.0, 0.0, 0.0, 1.0};
      for (const auto& [axis, index] : plan.rotations) {
        const double deg = row[index];
        if (std::abs(deg) > kExtremeDeg && !extreme_reported[j]) {
          extreme_reported[j] = 1;
          diag.Warning(DiagCode::kBvhExtremeValue, WithFile(doc.joints[j].where, file_name),
                       "joint '" + doc.joints[j].name + "' frame " + std::to_string(f) + ": rotation of " + Shortest(deg) +
                           " degrees is beyond 1e6 and loses precision");
        }
        MultiplyByAxisRotation(q, axis, deg * kDegToRad);
      }
      const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      Quat rotation = QuatFromXYZW(q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm);
      // Hemisphere continuity along each joint's track.
      if (f > 0) rotation = SameHemisphere(rotation, clip.rotations[out - joint_count]);
      clip.rotations[out] = rotation;
      if (plan.has_position) {
        Vec3 t = Vec3::Zero();
        for (int a = 0; a < 3; ++a) {
          if (plan.position_index[a] >= 0) t[a] = row[plan.position_index[a]];
        }
        clip.translations[out] = t;
      } else {
        clip.translations[out] = skeleton.rest_local[j].translation;
      }
    }
  }
  result.value = std::move(motion);
  return result;
}

BvhDocument FromCanonical(const Motion& motion, const BvhFromCanonicalOptions& options, Diagnostics& diagnostics) {
  const Skeleton& skeleton = motion.skeleton;
  const Clip& clip = motion.clip;
  const int32_t joint_count = skeleton.joint_count();
  const int64_t frames = clip.frame_count;
  SourceLocation nowhere;

  const BvhDocument* layout = options.layout;
  if (layout && layout->joints.size() != static_cast<size_t>(joint_count)) {
    diagnostics.Note(DiagCode::kLossy, nowhere, "channel layout ignored: it has a different joint count");
    layout = nullptr;
  }

  // DFS pre-order: the order a nested hierarchy is written (and re-read) in.
  std::vector<std::vector<int32_t>> children(static_cast<size_t>(joint_count));
  std::vector<int32_t> preorder;
  preorder.reserve(static_cast<size_t>(joint_count));
  {
    std::vector<int32_t> roots;
    for (int32_t j = 0; j < joint_count; ++j) {
      const int32_t p = skeleton.parents[static_cast<size_t>(j)];
      (p >= 0 ? children[static_cast<size_t>(p)] : roots).push_back(j);
    }
    std::vector<int32_t> stack(roots.rbegin(), roots.rend());
    while (!stack.empty()) {
      const int32_t j = stack.back();
      stack.pop_back();
      preorder.push_back(j);
      const auto& c = children[static_cast<size_t>(j)];
      for (auto it = c.rbegin(); it != c.rend(); ++it) stack.push_back(*it);
    }
  }
  std::vector<int32_t> new_index(static_cast<size_t>(joint_count), -1);
  for (size_t k = 0; k < preorder.size(); ++k) new_index[static_cast<size_t>(preorder[k])] = static_cast<int32_t>(k);

  // Local rotation matrices, frame-major.
  auto rotation_matrix = [&](int64_t f, int32_t j) { return clip.rotations[clip.index(f, j)].normalized().toRotationMatrix(); };

  BvhDocument doc;
  doc.joints.resize(preorder.size());
  std::set<std::string> used_names;
  bool renamed = false;
  double max_rotation_error_rad = 0.0;
  double max_translation_error = 0.0;

  struct JointValues {
    std::vector<BvhChannel> channels;
    std::vector<double> values;  // frames x channels
  };
  std::vector<JointValues> per_joint(preorder.size());

  for (size_t k = 0; k < preorder.size(); ++k) {
    const int32_t j = preorder[k];
    const size_t ju = static_cast<size_t>(j);
    BvhDocument::Joint& out = doc.joints[k];
    std::string name = SanitizeName(skeleton.names[ju]);
    if (name.empty()) name = "joint_" + std::to_string(j);
    if (used_names.count(name)) {
      int suffix = 1;
      while (used_names.count(name + "_" + std::to_string(suffix))) ++suffix;
      name += "_" + std::to_string(suffix);
    }
    if (name != skeleton.names[ju]) renamed = true;
    used_names.insert(name);
    out.name = name;
    const int32_t parent = skeleton.parents[ju];
    out.parent = parent >= 0 ? new_index[static_cast<size_t>(parent)] : -1;
    out.is_root_keyword = parent < 0;
    const Vec3& offset = skeleton.rest_local[ju].translation;
    out.offset = {offset.x(), offset.y(), offset.z()};
    for (const EndSite& site : skeleton.end_sites) {
      if (site.parent == j) {
        BvhDocument::EndSite e;
        e.offset = {site.offset.x(), site.offset.y(), site.offset.z()};
        out.end_sites.push_back(e);
      }
    }

    const bool translation_animated = ju < clip.translation_animated.size() && clip.translation_animated[ju] != 0;
    const BvhDocument::Joint* layout_joint = layout ? &layout->joints[ju] : nullptr;
    bool layout_has_position = false;
    if (layout_joint) {
      for (BvhChannel c : layout_joint->channels) layout_has_position |= IsPositionChannel(c);
    }
    const bool needs_position = parent < 0 || translation_animated || layout_has_position;

    // Rotation order: forced, auto, from the layout, or the common ZXY listing (kYXZ).
    EulerOrder order = EulerOrder::kYXZ;
    if (layout_joint && !ListedRotationAxes(layout_joint->channels).empty()) {
      order = CompletedOrder(ListedRotationAxes(layout_joint->channels));
    }
    if (options.rotation_order) {
      order = *options.rotation_order;
    } else if (options.rotation_order_auto) {
      order = GimbalSafestOrder(frames, [&](int64_t f) { return rotation_matrix(f, j); }, order);
    }

    // Candidate channel lists: the layout's own list first (when not re-expressing), then the
    // full list. A candidate is accepted when it reproduces the clip exactly.
    std::vector<std::vector<BvhChannel>> candidates;
    if (layout_joint && !options.rotation_order && !options.rotation_order_auto) candidates.push_back(layout_joint->channels);
    std::vector<BvhChannel> full;
    if (needs_position) full = {BvhChannel::kXposition, BvhChannel::kYposition, BvhChannel::kZposition};
    for (BvhChannel c : RotationChannels(order)) full.push_back(c);
    candidates.push_back(full);

    for (size_t ci = 0; ci < candidates.size(); ++ci) {
      const std::vector<BvhChannel>& channels = candidates[ci];
      const bool last_candidate = ci + 1 == candidates.size();
      const std::vector<int> listed = ListedRotationAxes(channels);
      const EulerOrder decomposition = listed.empty() ? order : CompletedOrder(listed);
      bool has_axis[3] = {false, false, false};
      bool has_pos_axis[3] = {false, false, false};
      bool has_pos = false;
      for (BvhChannel c : channels) {
        (IsPositionChannel(c) ? has_pos_axis : has_axis)[ChannelAxis(c)] = true;
        has_pos |= IsPositionChannel(c);
      }
      std::vector<double> values(static_cast<size_t>(frames) * channels.size());
      double rot_error = 0.0, pos_error = 0.0;
      Vec3 previous = Vec3::Zero();
      for (int64_t f = 0; f < frames; ++f) {
        const Mat3 m = rotation_matrix(f, j);
        Vec3 angles = EulerFromMatrixNear(m, decomposition, previous);
        previous = angles;
        Vec3 written_rad = Vec3::Zero();
        Vec3 deg = Vec3::Zero();
        for (int a = 0; a < 3; ++a) {
          if (has_axis[a]) {
            deg[a] = angles[a] * kRadToDeg;
            written_rad[a] = deg[a] * kDegToRad;
          }
        }
        const Quat reconstructed(MatrixFromEuler(written_rad, decomposition));
        rot_error = std::max(rot_error, RotationAngle(reconstructed, clip.rotations[clip.index(f, j)]));
        const Vec3& t = clip.translations[clip.index(f, j)];
        Vec3 written_t = has_pos ? Vec3::Zero() : offset;
        for (int a = 0; a < 3; ++a) {
          if (has_pos_axis[a]) written_t[a] = t[a];
        }
        pos_error = std::max(pos_error, (written_t - t).cwiseAbs().maxCoeff());
        double* row = values.data() + static_cast<size_t>(f) * channels.size();
        for (size_t c = 0; c < channels.size(); ++c) {
          const int axis = ChannelAxis(channels[c]);
          row[c] = IsPositionChannel(channels[c]) ? t[axis] : deg[axis];
        }
      }
      if (!last_candidate && (rot_error > 1e-9 || pos_error != 0.0)) continue;
      max_rotation_error_rad = std::max(max_rotation_error_rad, rot_error);
      max_translation_error = std::max(max_translation_error, pos_error);
      per_joint[k].channels = channels;
      per_joint[k].values = std::move(values);
      break;
    }
    out.channels = per_joint[k].channels;
    out.first_channel = doc.channel_count;
    doc.channel_count += static_cast<uint32_t>(out.channels.size());
  }

  doc.frame_count = frames;
  doc.declared_frames = frames;
  doc.motion.resize(static_cast<size_t>(frames) * doc.channel_count);
  for (size_t k = 0; k < per_joint.size(); ++k) {
    const size_t width = per_joint[k].channels.size();
    for (int64_t f = 0; f < frames; ++f) {
      std::copy_n(per_joint[k].values.data() + static_cast<size_t>(f) * width, width,
                  doc.motion.data() + static_cast<size_t>(f) * doc.channel_count + doc.joints[k].first_channel);
    }
  }

  double frame_time = clip.frame_time_s;
  if (!(frame_time >= 1e-6) || !std::isfinite(frame_time)) {
    const double fallback = clip.rate.fps() > 0 ? clip.rate.frame_time_s() : 1.0 / 30.0;
    diagnostics.Warning(DiagCode::kLossy, nowhere,
                        "frame time " + Shortest(frame_time) + " s cannot be written to BVH; wrote " + Shortest(fallback));
    frame_time = fallback;
  }
  doc.frame_time_s = frame_time;
  doc.frame_time_text = (layout && layout->frame_time_s == frame_time && !layout->frame_time_text.empty())
                            ? layout->frame_time_text
                            : Shortest(frame_time);

  if (clip.has_scales()) {
    bool non_unit = false;
    for (const Vec3& s : clip.scales) non_unit |= (s - Vec3::Ones()).cwiseAbs().maxCoeff() > 1e-12;
    if (non_unit) diagnostics.Warning(DiagCode::kLossy, nowhere, "scale tracks dropped: BVH has no scale channels");
  }
  if (renamed) diagnostics.Warning(DiagCode::kLossy, nowhere, "joint names changed to be valid, unique BVH names");
  diagnostics.Note(DiagCode::kLossy, nowhere,
                   "BVH reconstruction error: rotation " + Shortest(max_rotation_error_rad * kRadToDeg) +
                       " degrees, translation " + Shortest(max_translation_error) + " units (max over the clip)");
  return doc;
}

}  // namespace mocap::formats
