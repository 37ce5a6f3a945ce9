// SPDX-License-Identifier: MIT
#include "mocap/skin/skinner.h"

#include "mocap/skin/skinning_jobs.h"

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

bool Skinner::Init(const SkinnedMesh& mesh, const SkinnerOptions& options, WeightReport& report, std::string& error) {
  mesh_ = &mesh;
  options_ = options;
  if (const std::string e = mesh.mesh.Validate(); !e.empty()) {
    error = "mesh: " + e;
    return false;
  }
  const SkinBinding& b = mesh.binding;
  if (b.inverse_bind.size() != b.joints.size()) {
    error = "binding: inverse bind matrix count differs from joint count";
    return false;
  }
  if (b.influences.vertex_count() != mesh.mesh.vertex_count()) {
    error = "binding: weights cover " + std::to_string(b.influences.vertex_count()) + " vertices, mesh has " +
            std::to_string(mesh.mesh.vertex_count());
    return false;
  }
  if (options.max_influences < 1 || options.max_influences > 8) {
    error = "max influences must be in 1..8";
    return false;
  }
  if (options.method == SkinningMethod::kBlend && !options.dqs_amount.empty() &&
      options.dqs_amount.size() != mesh.mesh.vertex_count()) {
    error = "per-vertex blend amounts do not cover the mesh";
    return false;
  }
  weights_ = ToFixed(b.influences, options.max_influences, b.joints.size(), report);
  if (report.size_mismatch) {
    error = "binding: inconsistent weight arrays";
    return false;
  }
  rigid_joints_.clear();
  if (options.method == SkinningMethod::kRigid) {
    const size_t k = static_cast<size_t>(weights_.influences_per_vertex);
    rigid_joints_.resize(weights_.vertex_count());
    for (size_t v = 0; v < rigid_joints_.size(); ++v) rigid_joints_[v] = weights_.joints[v * k];  // sorted: largest first
  }
  positions_ = mesh.mesh.positions;
  normals_ = mesh.mesh.normals;
  return true;
}

bool Skinner::Run(std::span<const Mat4> model_from_joint, std::span<float> out_positions, std::span<float> out_normals) {
  if (!mesh_) return false;
  PaletteOptions po;
  po.dual_quats = options_.method == SkinningMethod::kDualQuat || options_.method == SkinningMethod::kBlend;
  if (!BuildSkinningPalette(mesh_->binding, mesh_->bind_from_mesh, model_from_joint, po, palette_)) return false;
  const std::span<const float> in_n = out_normals.empty() ? std::span<const float>() : std::span<const float>(normals_);
  const int k = weights_.influences_per_vertex;
  const std::span<const uint16_t> joints = weights_.joints;
  const std::span<const float> weights = weights_.weights;
  switch (options_.method) {
    case SkinningMethod::kRigid: {
      RigidSkinningJob job;
      job.skinning_matrices = palette_.matrices;
      job.joint_indices = rigid_joints_;
      job.in_positions = positions_;
      job.out_positions = out_positions;
      job.in_normals = in_n;
      job.out_normals = out_normals;
      job.thread_count = options_.thread_count;
      return job.Run();
    }
    case SkinningMethod::kLinear: {
      LinearSkinningJob job;
      job.skinning_matrices = palette_.matrices;
      job.influences_per_vertex = k;
      job.joint_indices = joints;
      job.joint_weights = weights;
      job.in_positions = positions_;
      job.out_positions = out_positions;
      job.in_normals = in_n;
      job.out_normals = out_normals;
      job.thread_count = options_.thread_count;
      return job.Run();
    }
    case SkinningMethod::kDualQuat: {
      DualQuatSkinningJob job;
      job.dual_quats = palette_.dual_quats;
      job.scale_shear = palette_.scale_shear;
      job.influences_per_vertex = k;
      job.joint_indices = joints;
      job.joint_weights = weights;
      job.in_positions = positions_;
      job.out_positions = out_positions;
      job.in_normals = in_n;
      job.out_normals = out_normals;
      job.thread_count = options_.thread_count;
      return job.Run();
    }
    case SkinningMethod::kBlend: {
      BlendSkinningJob job;
      job.skinning_matrices = palette_.matrices;
      job.dual_quats = palette_.dual_quats;
      job.scale_shear = palette_.scale_shear;
      job.dqs_amount = options_.dqs_amount;
      job.uniform_dqs_amount = options_.blend_dqs_amount;
      job.influences_per_vertex = k;
      job.joint_indices = joints;
      job.joint_weights = weights;
      job.in_positions = positions_;
      job.out_positions = out_positions;
      job.in_normals = in_n;
      job.out_normals = out_normals;
      job.thread_count = options_.thread_count;
      return job.Run();
    }
  }
  return false;
}

}  // namespace mocap::skin
