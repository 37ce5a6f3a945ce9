// SPDX-License-Identifier: MIT
// Convenience driver over the skinning jobs for one SkinnedMesh: converts the weights to the
// kernel form once (reporting what changed), builds the per-frame palette and runs the job
// of the chosen method. Owns its scratch buffers; one Skinner per thread of callers.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/skeleton/conventions.h"
#include "mocap/skin/skin_weights.h"
#include "mocap/skin/skinned_mesh.h"
#include "mocap/skin/skinning_palette.h"

namespace mocap::skin {

enum class SkinningMethod : uint8_t { kRigid, kLinear, kDualQuat, kBlend };
const char* SkinningMethodName(SkinningMethod method);  // "rigid", "lbs", "dqs", "blend"
std::optional<SkinningMethod> ParseSkinningMethod(std::string_view name);

struct SkinnerOptions {
  SkinningMethod method = SkinningMethod::kLinear;
  int max_influences = 4;         // k of the kernel form, 1..8 (rigid: the largest weight's joint)
  float blend_dqs_amount = 0.5f;  // kBlend: 0 = LBS, 1 = DQS (uniform; per-vertex via dqs_amount)
  std::vector<float> dqs_amount;  // kBlend: optional per-vertex amounts (#V)
  int thread_count = 1;
  // kLinear/kRigid only: blend and transform in double (the scalar kernels instantiated for
  // double, single-threaded, not the float jobs; zero weights are skipped).
  // For reference-grade output on large coordinates (float32 keeps ~7 digits: a 100-unit
  // model rounds at ~1e-5 per operation).
  bool double_precision = false;
};

class Skinner {
 public:
  // False, with an error in `diagnostics` (no location: the caller knows the file), when the
  // mesh (kSkinBinding), its binding (kSkinBinding), its weights (kSkinWeights) or the options
  // (kInvalidArgument) cannot be skinned; `report` says what the weights conversion changed
  // (truncation, renormalization) and what it found.
  bool Init(const SkinnedMesh& mesh, const SkinnerOptions& options, WeightReport& report, Diagnostics& diagnostics);
  // The same, with the error's message in `error`.
  bool Init(const SkinnedMesh& mesh, const SkinnerOptions& options, WeightReport& report, std::string& error);
  // model_from_joint: one per skeleton joint. out_normals may be empty (or the mesh has none).
  bool Run(std::span<const Mat4> model_from_joint, std::span<float> out_positions, std::span<float> out_normals);

  size_t vertex_count() const { return positions_.size() / 3; }
  bool has_normals() const { return !normals_.empty(); }
  const FixedInfluences& weights() const { return weights_; }
  const SkinningPalette& palette() const { return palette_; }

 private:
  bool RunDouble(std::span<const Mat4> model_from_joint, std::span<float> out_positions, std::span<float> out_normals);
  const SkinnedMesh* mesh_ = nullptr;
  SkinnerOptions options_;
  FixedInfluences weights_;
  std::vector<uint16_t> rigid_joints_;
  std::vector<float> positions_;
  std::vector<float> normals_;
  SkinningPalette palette_;
  std::vector<Mat4> palette_d_;
};

}  // namespace mocap::skin
