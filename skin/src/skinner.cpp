// SPDX-License-Identifier: MIT
#include "mocap/skin/skinner.h"

#include <algorithm>
#include <cmath>

#include "mocap/skin/skinning_jobs.h"
#include "skinning_double.h"

namespace mocap::skin {

const char* SkinningMethodName(SkinningMethod method) {
  switch (method) {
    case SkinningMethod::kRigid: return "rigid";
    case SkinningMethod::kLinear: return "lbs";
    case SkinningMethod::kDualQuat: return "dqs";
    case SkinningMethod::kBlend: return "blend";
  }
  return "?";
}

std::optional<SkinningMethod> ParseSkinningMethod(std::string_view name) {
  if (name == "rigid") return SkinningMethod::kRigid;
  if (name == "lbs" || name == "linear") return SkinningMethod::kLinear;
  if (name == "dqs" || name == "dualquat") return SkinningMethod::kDualQuat;
  if (name == "blend") return SkinningMethod::kBlend;
  return std::nullopt;
}

const char* SkinPrecisionName(SkinPrecision precision) {
  switch (precision) {
    case SkinPrecision::kAuto: return "auto";
    case SkinPrecision::kFloat: return "float";
    case SkinPrecision::kDouble: return "double";
  }
  return "?";
}

std::optional<SkinPrecision> ParseSkinPrecision(std::string_view name) {
  if (name == "auto") return SkinPrecision::kAuto;
  if (name == "float") return SkinPrecision::kFloat;
  if (name == "double") return SkinPrecision::kDouble;
  return std::nullopt;
}

double FloatSkinningErrorBound(std::span<const Eigen::Matrix4f> palette, double max_abs_vertex) {
  double reach = 0;
  for (const Eigen::Matrix4f& m : palette) {
    for (int r = 0; r < 3; ++r) {
      const double linear = std::abs(double{m(r, 0)}) + std::abs(double{m(r, 1)}) + std::abs(double{m(r, 2)});
      reach = std::max(reach, linear * max_abs_vertex + std::abs(double{m(r, 3)}));
    }
  }
  return kFloatErrorUlps * 0x1p-24 * reach;
}

bool Skinner::Init(const SkinnedMesh& mesh, const SkinnerOptions& options, WeightReport& report,
                   Diagnostics& diagnostics) {
  mesh_ = &mesh;
  options_ = options;
  const auto fail = [&](DiagCode code, std::string message) {
    diagnostics.Error(code, {}, std::move(message));
    return false;
  };
  if (const std::string e = mesh.mesh.Validate(); !e.empty()) return fail(DiagCode::kSkinBinding, "mesh: " + e);
  const SkinBinding& b = mesh.binding;
  if (b.inverse_bind.size() != b.joints.size()) {
    return fail(DiagCode::kSkinBinding, "binding: inverse bind matrix count differs from joint count");
  }
  if (b.influences.vertex_count() != mesh.mesh.vertex_count()) {
    return fail(DiagCode::kSkinBinding, "binding: weights cover " + std::to_string(b.influences.vertex_count()) +
                                            " vertices, mesh has " + std::to_string(mesh.mesh.vertex_count()));
  }
  if (options.max_influences < 1 || options.max_influences > 8) {
    return fail(DiagCode::kInvalidArgument, "max influences must be in 1..8");
  }
  if (options.method == SkinningMethod::kBlend && !options.dqs_amount.empty() &&
      options.dqs_amount.size() != mesh.mesh.vertex_count()) {
    return fail(DiagCode::kSkinWeights, "per-vertex blend amounts do not cover the mesh");
  }
  weights_ = ToFixed(b.influences, options.max_influences, b.joints.size(), report);
  if (report.size_mismatch) return fail(DiagCode::kSkinWeights, "binding: inconsistent weight arrays");
  rigid_joints_.clear();
  if (options.method == SkinningMethod::kRigid) {
    const size_t k = static_cast<size_t>(weights_.influences_per_vertex);
    rigid_joints_.resize(weights_.vertex_count());
    for (size_t v = 0; v < rigid_joints_.size(); ++v) rigid_joints_[v] = weights_.joints[v * k];  // sorted: largest first
  }
  positions_ = mesh.mesh.positions;
  normals_ = mesh.mesh.normals;
  stats_ = {};
  max_abs_vertex_ = 0;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  for (size_t v = 0; v * 3 < positions_.size(); ++v) {
    const Eigen::Vector3d p(positions_[3 * v], positions_[3 * v + 1], positions_[3 * v + 2]);
    lo = v == 0 ? p : lo.cwiseMin(p);
    hi = v == 0 ? p : hi.cwiseMax(p);
    max_abs_vertex_ = std::max(max_abs_vertex_, p.cwiseAbs().maxCoeff());
  }
  stats_.rest_extent = (hi - lo).norm();
  return true;
}

bool Skinner::Init(const SkinnedMesh& mesh, const SkinnerOptions& options, WeightReport& report, std::string& error) {
  Diagnostics diagnostics;
  if (Init(mesh, options, report, diagnostics)) return true;
  error = diagnostics.items().front().message;
  return false;
}

bool Skinner::RunDouble(std::span<const Mat4> model_from_joint, std::span<float> out_positions,
                        std::span<float> out_normals) {
  const SkinBinding& b = mesh_->binding;
  const size_t nv = positions_.size() / 3;
  if (out_positions.size() != nv * 3 || (!out_normals.empty() && out_normals.size() != nv * 3)) return false;
  palette_d_.resize(b.joints.size());
  for (size_t k = 0; k < b.joints.size(); ++k) {
    const int32_t j = b.joints[k];
    if (j < 0 || static_cast<size_t>(j) >= model_from_joint.size()) return false;
    palette_d_[k] = model_from_joint[static_cast<size_t>(j)] * b.inverse_bind[k] * mesh_->bind_from_mesh;
  }
  const bool normals = !out_normals.empty() && !normals_.empty();
  SkinningStreams streams;
  streams.in_positions = positions_;
  streams.out_positions = out_positions;
  if (normals) {
    streams.in_normals = normals_;
    streams.out_normals = out_normals;
  }
  const SkinningInfluences influences{weights_.influences_per_vertex, weights_.joints, weights_.weights};
  return internal::SkinLinearDouble(palette_d_, influences, rigid_joints_, streams);
}

bool Skinner::Run(std::span<const Mat4> model_from_joint, std::span<float> out_positions, std::span<float> out_normals) {
  if (!mesh_) return false;
  const bool linear = options_.method == SkinningMethod::kLinear || options_.method == SkinningMethod::kRigid;
  const auto run_double = [&] {
    if (!RunDouble(model_from_joint, out_positions, out_normals)) return false;
    ++stats_.double_frames;
    return true;
  };
  if (options_.precision == SkinPrecision::kDouble && linear) return run_double();
  PaletteOptions po;
  po.dual_quats = options_.method == SkinningMethod::kDualQuat || options_.method == SkinningMethod::kBlend;
  if (!BuildSkinningPalette(mesh_->binding, mesh_->bind_from_mesh, model_from_joint, po, palette_)) return false;
  const double bound = FloatSkinningErrorBound(palette_.matrices, max_abs_vertex_);
  if (options_.precision == SkinPrecision::kAuto && !(bound <= options_.auto_tolerance * stats_.rest_extent)) {
    if (linear) return run_double();
    ++stats_.over_bound_frames;
  }
  ++stats_.float_frames;
  stats_.max_float_bound = std::max(stats_.max_float_bound, bound);
  SkinningStreams streams;
  streams.in_positions = positions_;
  streams.out_positions = out_positions;
  if (!out_normals.empty()) streams.in_normals = normals_;
  streams.out_normals = out_normals;
  streams.thread_count = options_.thread_count;
  const SkinningInfluences influences{weights_.influences_per_vertex, weights_.joints, weights_.weights};
  switch (options_.method) {
    case SkinningMethod::kRigid: return RigidSkinningJob{streams, palette_.matrices, rigid_joints_}.Run();
    case SkinningMethod::kLinear: return LinearSkinningJob{streams, influences, palette_.matrices}.Run();
    case SkinningMethod::kDualQuat:
      return DualQuatSkinningJob{streams, influences, palette_.dual_quats, palette_.scale_shear}.Run();
    case SkinningMethod::kBlend:
      return BlendSkinningJob{streams, influences, palette_.matrices, palette_.dual_quats, palette_.scale_shear,
                              options_.dqs_amount, options_.blend_dqs_amount}.Run();
  }
  return false;
}

}  // namespace mocap::skin
