// SPDX-License-Identifier: MIT
// ASF/AMC -> canonical Skeleton + Clip: the one place Acclaim conventions are interpreted
// (see asf_amc.h for the formulas).
#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "asf_amc_text.h"
#include "mocap/base/huge_pages.h"
#include "mocap/formats/asf_amc.h"
#include "mocap/skin/parallel_ranges.h"
#include "mocap/skin/vector_math.h"

namespace mocap::formats {

bool internal::HasBoneTranslation(const AsfDocument& asf) {
  return std::any_of(asf.bones.begin(), asf.bones.end(), [](const AsfBone& bone) {
    return std::any_of(bone.dofs.begin(), bone.dofs.end(), [](AsfDof d) { return IsTranslationDof(d) || d == AsfDof::kL; });
  });
}

namespace {

double AngleFactor(AngleUnit unit) { return unit == AngleUnit::kDegrees ? kDegToRad : 1.0; }

Vec3 ToVec(const std::array<double, 3>& a) { return Vec3(a[0], a[1], a[2]); }

bool IsZero(const std::array<double, 3>& a) { return a[0] == 0.0 && a[1] == 0.0 && a[2] == 0.0; }

}  // namespace

std::vector<std::vector<std::string>> BvhChannelsForCanonical(const AsfDocument& asf) {
  static constexpr const char* kRot[3] = {"Xrotation", "Yrotation", "Zrotation"};
  std::vector<std::vector<std::string>> out;
  out.reserve(asf.bones.size() + 1);
  auto add = [&](const std::vector<AsfDof>& dofs, bool zero_axis, bool translated) {
    std::vector<std::string> ch;
    bool has_t = translated;
    std::vector<int> rot;
    for (AsfDof d : dofs) {
      if (IsTranslationDof(d)) has_t = true;
      if (IsRotationDof(d)) rot.push_back(DofAxis(d));
    }
    if (has_t) {
      ch.emplace_back("Xposition");
      ch.emplace_back("Yposition");
      ch.emplace_back("Zposition");
    }
    if (!rot.empty()) {
      if (zero_axis) {
        for (size_t k = rot.size(); k-- > 0;) ch.emplace_back(kRot[rot[k]]);
      } else {
        ch.emplace_back("Zrotation");
        ch.emplace_back("Yrotation");
        ch.emplace_back("Xrotation");
      }
    }
    out.push_back(std::move(ch));
  };
  add(asf.root.order, IsZero(asf.root.orientation), false);
  for (int32_t b : asf.canonical_order) {
    const AsfBone& bone = asf.bones[static_cast<size_t>(b)];
    bool parent_has_l = false;
    if (bone.parent >= 0) {
      for (AsfDof d : asf.bones[static_cast<size_t>(bone.parent)].dofs) parent_has_l |= d == AsfDof::kL;
    }
    add(bone.dofs, IsZero(bone.axis), parent_has_l);
  }
  return out;
}

namespace {

// Per bone: its joint, its vector to the child (direction * length) and its axis rotation C.
struct BoneFrames {
  std::vector<int32_t> joint_of_bone;
  std::vector<Vec3> vec;
  std::vector<Quat> c, cinv;
};

// Joints (root first, then the bones in canonical order) and an end site per leaf bone.
BoneFrames BuildSkeleton(const AsfDocument& asf, double asf_k, Skeleton& skel, Diagnostics& diag) {
  const size_t nb = asf.bones.size();
  BoneFrames frames;
  frames.joint_of_bone.assign(nb, -1);
  frames.vec.resize(nb);
  frames.c.resize(nb);
  frames.cinv.resize(nb);
  skel.AddJoint("root", -1, Transform{ToVec(asf.root.position), QuatIdentity(), Vec3::Ones()});
  std::vector<int> child_count(nb, 0);
  for (size_t b = 0; b < nb; ++b) {
    const AsfBone& bone = asf.bones[b];
    frames.vec[b] = ToVec(bone.direction) * bone.length;
    frames.c[b] = QuatFromEuler(ToVec(bone.axis) * asf_k, bone.axis_order).normalized();
    frames.cinv[b] = frames.c[b].conjugate();
    if (bone.parent >= 0) ++child_count[static_cast<size_t>(bone.parent)];
  }
  for (int32_t b : asf.canonical_order) {
    const AsfBone& bone = asf.bones[static_cast<size_t>(b)];
    const int32_t parent_joint = bone.parent < 0 ? 0 : frames.joint_of_bone[static_cast<size_t>(bone.parent)];
    const Vec3 offset = bone.parent < 0 ? Vec3::Zero() : frames.vec[static_cast<size_t>(bone.parent)];
    frames.joint_of_bone[static_cast<size_t>(b)] =
        skel.AddJoint(bone.name, parent_joint, Transform{offset, QuatIdentity(), Vec3::Ones()});
  }
  for (int32_t b : asf.canonical_order) {
    if (child_count[static_cast<size_t>(b)] != 0) continue;
    const AsfBone& bone = asf.bones[static_cast<size_t>(b)];
    skel.end_sites.push_back({frames.joint_of_bone[static_cast<size_t>(b)], frames.vec[static_cast<size_t>(b)], bone.name});
    for (AsfDof d : bone.dofs) {
      if (d == AsfDof::kL) {
        diag.Warning(DiagCode::kLossy, bone.where, "leaf bone '" + bone.name + "' has an 'l' dof; its end site keeps the rest length");
      }
    }
  }
  return frames;
}

// Where the root's and each bone's values live in an AMC frame row (-1: not in the AMC).
struct ValueLayout {
  int64_t root_first = -1;
  std::vector<int64_t> first_value;
};

ValueLayout LocateValues(const AsfDocument& asf, const AmcDocument& amc) {
  ValueLayout layout;
  layout.first_value.assign(asf.bones.size(), -1);
  for (const AmcDocument::Track& t : amc.tracks) {
    if (t.name == "root") {
      if (t.value_count == asf.root.order.size()) layout.root_first = t.first_value;
      continue;
    }
    if (auto b = asf.FindBone(t.name); b && t.value_count == asf.bones[static_cast<size_t>(*b)].dofs.size()) {
      layout.first_value[static_cast<size_t>(*b)] = t.first_value;
    }
  }
  return layout;
}

// Joints with translation dofs, and the children of bones with an 'l' (length) dof.
std::vector<uint8_t> AnimatedTranslations(const AsfDocument& asf, const std::vector<int32_t>& joint_of_bone, int32_t joint_count) {
  const size_t nb = asf.bones.size();
  std::vector<uint8_t> animated(static_cast<size_t>(joint_count), 0);
  for (AsfDof d : asf.root.order) {
    if (IsTranslationDof(d)) animated[0] = 1;
  }
  for (size_t b = 0; b < nb; ++b) {
    const int32_t j = joint_of_bone[b];
    for (AsfDof d : asf.bones[b].dofs) {
      if (IsTranslationDof(d)) animated[static_cast<size_t>(j)] = 1;
      if (d == AsfDof::kL) {
        for (size_t k = 0; k < nb; ++k) {
          if (asf.bones[k].parent == static_cast<int32_t>(b)) animated[static_cast<size_t>(joint_of_bone[k])] = 1;
        }
      }
    }
  }
  return animated;
}

// The sines and cosines of the half angles of a batch of AMC rows' rotation dofs, in the order
// FillFrameRange composes them (the root's, then each bone's in canonical order, as listed),
// row after row: computed for the whole batch at once (skin::SinCos, vectorized; within 3 ulp
// of std::sin/std::cos, and the same for an angle wherever it is in the batch, so the frames do
// not depend on the split). The half angle is 0.5 * (v * amc_k) for a value v (amc_k: radians per
// unit of the ASF's angles).
class HalfAngles {
 public:
  HalfAngles(const AsfDocument& asf, const AmcDocument& amc, const ValueLayout& layout, double amc_k) : amc_k_(amc_k) {
    if (layout.root_first >= 0) {
      for (size_t k = 0; k < asf.root.order.size(); ++k) {
        if (IsRotationDof(asf.root.order[k])) columns_.push_back(static_cast<size_t>(layout.root_first) + k);
      }
    }
    for (int32_t bi : asf.canonical_order) {
      const size_t b = static_cast<size_t>(bi);
      if (layout.first_value[b] < 0) continue;
      const AsfBone& bone = asf.bones[b];
      for (size_t k = 0; k < bone.dofs.size(); ++k) {
        if (IsRotationDof(bone.dofs[k])) columns_.push_back(static_cast<size_t>(layout.first_value[b]) + k);
      }
    }
    stride_ = amc.values_per_frame;
  }
  // Rows [first, last) of `values`.
  void Compute(const double* values, int64_t first, int64_t last) {
    const size_t n = static_cast<size_t>(last - first) * columns_.size();
    half_.resize(n);
    sin_.resize(n);
    cos_.resize(n);
    size_t i = 0;
    for (int64_t f = first; f < last; ++f) {
      const double* row = values + static_cast<size_t>(f) * stride_;
      for (size_t c : columns_) half_[i++] = 0.5 * (row[c] * amc_k_);
    }
    skin::SinCos(std::span<const double>(half_.data(), n), sin_.data(), cos_.data());
  }
  // The rotation about `axis` by the i-th rotation dof of the batch: (sin, 0, 0; cos) and so on.
  Quat Rotation(size_t i, int axis) const {
    Vec3 v = Vec3::Zero();
    v[axis] = sin_[i];
    return QuatFromXYZW(v.x(), v.y(), v.z(), cos_[i]);
  }

 private:
  double amc_k_;
  size_t stride_ = 0;
  std::vector<size_t> columns_;
  std::vector<double> half_, sin_, cos_;
};

// The root's key of one AMC row; its rotation dofs' half angles from `angles`, from `next` on.
void RootKey(const AsfDocument& asf, const double* row, int64_t root_first, const HalfAngles& angles, size_t& next,
             const Quat& root_c, Transform& key) {
  Vec3 t = ToVec(asf.root.position);
  Quat m = QuatIdentity();
  if (root_first >= 0) {
    for (size_t k = 0; k < asf.root.order.size(); ++k) {
      const double v = row[static_cast<size_t>(root_first) + k];
      const AsfDof d = asf.root.order[k];
      if (IsTranslationDof(d)) t[DofAxis(d)] = v;
      if (IsRotationDof(d)) m = angles.Rotation(next++, DofAxis(d)) * m;
    }
  }
  key.translation = t;
  key.rotation = (root_c * m * root_c.conjugate()).normalized();
}

// Frames [first, last) of FillFrames, every key written once: the joints are the root and one per
// bone (BuildSkeleton), each given its rotation; a joint whose translation is not animated has no
// track (its rest offset is the clip's static translation; the root's is the ASF's position, as
// RootKey gives without translation dofs).
void FillFrameRange(const AsfDocument& asf, const AmcDocument& amc, double amc_k, const BoneFrames& bones,
                    const ValueLayout& layout, const Quat& root_c, size_t nb, int64_t first, int64_t last,
                    Clip& clip) {
  std::vector<double> extra_length(nb, 0.0);
  HalfAngles angles(asf, amc, layout, amc_k);
  constexpr int64_t kBatch = 32;  // frames whose sines and cosines are computed at once
  size_t next = 0;
  for (int64_t f = first; f < last; ++f) {
    if ((f - first) % kBatch == 0) {
      angles.Compute(amc.values.data(), f, std::min(last, f + kBatch));
      next = 0;
    }
    const double* row = amc.values.data() + static_cast<size_t>(f) * amc.values_per_frame;
    Transform root;
    RootKey(asf, row, layout.root_first, angles, next, root_c, root);
    if (clip.has_translation_track(0)) clip.translation_key(f, 0) = root.translation;
    clip.rotations[clip.index(f, 0)] = root.rotation;
    for (int32_t bi : asf.canonical_order) {
      const size_t b = static_cast<size_t>(bi);
      const AsfBone& bone = asf.bones[b];
      const int32_t j = bones.joint_of_bone[b];
      Quat m = QuatIdentity();
      Vec3 t = Vec3::Zero();
      bool has_t = false;
      extra_length[b] = 0.0;
      if (layout.first_value[b] >= 0) {
        for (size_t k = 0; k < bone.dofs.size(); ++k) {
          const double v = row[static_cast<size_t>(layout.first_value[b]) + k];
          const AsfDof d = bone.dofs[k];
          if (IsRotationDof(d)) m = angles.Rotation(next++, DofAxis(d)) * m;
          if (IsTranslationDof(d)) {
            t[DofAxis(d)] = v;
            has_t = true;
          }
          if (d == AsfDof::kL) extra_length[b] = v;
        }
      }
      clip.rotations[clip.index(f, j)] = (bones.c[b] * m * bones.cinv[b]).normalized();
      if (!clip.translation_animated[static_cast<size_t>(j)]) continue;
      Vec3 base = Vec3::Zero();
      if (bone.parent >= 0) {
        const size_t p = static_cast<size_t>(bone.parent);
        base = ToVec(asf.bones[p].direction) * (asf.bones[p].length + extra_length[p]);
      }
      if (has_t) base += bones.c[b] * t;
      clip.translation_key(f, j) = base;
    }
  }
}

// Every AMC row as clip keys: R = C * M * C^-1 per bone, translations from the parent's
// (length-extended) bone vector plus C * t. Frames are independent: converted in ranges on every
// core, each frame as on one thread.
// Consuming (`release`), each range's rows are given back once converted (ReleasePages keeps a
// page shared with a neighbouring range).
void FillFrames(const AsfDocument& asf, const AmcDocument& amc, double amc_k, const BoneFrames& bones,
                const ValueLayout& layout, bool release, Clip& clip) {
  const size_t nb = asf.bones.size();
  const Quat root_c = QuatFromEuler(ToVec(asf.root.orientation) * AngleFactor(asf.units.angle_unit()), asf.root.axis).normalized();
  constexpr size_t kFramesPerRange = 512;
  skin::ParallelRanges(static_cast<size_t>(clip.frame_count), 0, kFramesPerRange, [&](size_t first, size_t last) {
    FillFrameRange(asf, amc, amc_k, bones, layout, root_c, nb, static_cast<int64_t>(first), static_cast<int64_t>(last), clip);
    if (release) ReleasePages(amc.values.data() + first * amc.values_per_frame, (last - first) * amc.values_per_frame * sizeof(double));
  });
}

// The number of AMC rows to convert. kFirst keeps row 0 alone when no later row can fail the
// checks on the clip (Clip::Validate: finite values, unit rotations) unless row 0 fails them too:
// from finite values every rotation is finite and, normalized, unit; the root's translation is
// its values as they are (the ASF position where it has no dof) and a joint without animated
// translation keeps its rest offset. Only a bone's translation, from a 't' or 'l' dof (parent's
// length plus l, plus C * t), can overflow in one row and not in another: such a skeleton, or a
// value that is not finite (ParseAmc rejects them; documents built in code may hold them), has
// every row converted. A first_frame_only document has its stored row alone (ParseAmc stores
// every row against a skeleton with bone translations, and parsed values are finite).
int64_t FramesToConvert(const AsfDocument& asf, const AmcDocument& amc, ClipFrames frames) {
  if (amc.first_frame_only) return amc.stored_frames();
  if (frames == ClipFrames::kAll) return amc.frame_count();
  const bool bone_translation = internal::HasBoneTranslation(asf);
  const bool finite = std::all_of(amc.values.begin(), amc.values.end(), [](double v) { return std::isfinite(v); });
  return bone_translation || !finite ? amc.frame_count() : std::min<int64_t>(amc.frame_count(), 1);
}

ParseResult<Motion> Canonical(const AsfDocument& asf, const AmcDocument* amc, const FrameRate& rate,
                              std::string_view file_name, ClipFrames frame_choice, bool consume) {
  ParseResult<Motion> result;
  Diagnostics& diag = result.diagnostics;
  const SourceLocation file_where = SourceLocation::File(file_name);
  if (asf.canonical_order.size() != asf.bones.size()) {
    diag.Error(DiagCode::kInvalidArgument, file_where, "ASF document has no canonical bone order (not from ParseAsf?)");
    return result;
  }
  if (!(rate.fps() > 0.0) || !std::isfinite(rate.fps())) {
    diag.Error(DiagCode::kInvalidArgument, file_where, "frame rate must be positive");
    return result;
  }
  const double asf_k = AngleFactor(asf.units.angle_unit());
  const double amc_k = amc ? AngleFactor(amc->angle_unit.value_or(asf.units.angle_unit())) : asf_k;

  Motion motion;
  Skeleton& skel = motion.skeleton;
  const BoneFrames bones = BuildSkeleton(asf, asf_k, skel, diag);
  // `:units length L`: lengths in units of 1/L inch (the CMU convention; see coordinate_system.h).
  // ASF declares no axes.
  if (asf.units.length && *asf.units.length > 0 && std::isfinite(*asf.units.length)) {
    skel.coords.meters_per_unit = AsfLengthToMetersPerUnit(*asf.units.length);
    skel.coords.unit_origin = Origin::kDeclared;
  }
  ValueLayout layout;
  if (amc) {
    layout = LocateValues(asf, *amc);
    if (amc->values.size() != static_cast<size_t>(amc->stored_frames()) * amc->values_per_frame) {
      diag.Error(DiagCode::kInvalidArgument, file_where, "AMC document values do not match its frame count");
      return result;
    }
  }
  const int64_t frames = amc ? FramesToConvert(asf, *amc, frame_choice) : 1;
  // With a motion, FillFrames writes every key, range by range as the values are given back: the
  // tracks are sized here, not written at rest first (a second pass over 105 MB of a 51 MB AMC's
  // clip, all of it in memory beside all of the values).
  // Translation tracks only for the joints whose translation is animated.
  const std::vector<uint8_t> animated = AnimatedTranslations(asf, bones.joint_of_bone, skel.joint_count());
  Clip clip = amc ? Clip::Sized(skel, frames, rate.frame_time_s(), animated) : Clip::AtRest(skel, frames, rate.frame_time_s());
  if (!amc) clip.translation_animated = animated;
  clip.rate = rate;
  clip.frame_time_s = rate.frame_time_s();
  if (amc) FillFrames(asf, *amc, amc_k, bones, layout, consume, clip);
  const std::string skel_error = skel.Validate();
  const std::string clip_error = skel_error.empty() ? clip.Validate(skel) : std::string();
  if (!skel_error.empty() || !clip_error.empty()) {
    diag.Error(DiagCode::kAsfBadNumber, file_where, "canonical motion is invalid: " + skel_error + clip_error);
    return result;
  }
  motion.clip = std::move(clip);
  result.value = std::move(motion);
  return result;
}

}  // namespace

ParseResult<Motion> ToCanonical(const AsfDocument& asf, const AmcDocument* amc, const FrameRate& rate,
                                std::string_view file_name, ClipFrames frame_choice) {
  return Canonical(asf, amc, rate, file_name, frame_choice, false);
}

ParseResult<Motion> ToCanonical(const AsfDocument& asf, AmcDocument&& amc, const FrameRate& rate, std::string_view file_name,
                                ClipFrames frame_choice) {
  ParseResult<Motion> result = Canonical(asf, &amc, rate, file_name, frame_choice, true);
  std::vector<double>().swap(amc.values);
  return result;
}

}  // namespace mocap::formats
