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
enum class SkinPrecision : uint8_t { kAuto, kFloat, kDouble };
const char* SkinningMethodName(SkinningMethod method);  // "rigid", "lbs", "dqs", "blend"
std::optional<SkinningMethod> ParseSkinningMethod(std::string_view name);
const char* SkinPrecisionName(SkinPrecision precision);  // "auto", "float", "double"
std::optional<SkinPrecision> ParseSkinPrecision(std::string_view name);

struct SkinnerOptions {
  SkinningMethod method = SkinningMethod::kLinear;
  int max_influences = 4;         // k of the kernel form, 1..8 (rigid: the largest weight's joint)
  float blend_dqs_amount = 0.5f;  // kBlend: 0 = LBS, 1 = DQS (uniform; per-vertex via dqs_amount)
  std::vector<float> dqs_amount;  // kBlend: optional per-vertex amounts (#V)
  int thread_count = 1;
  // kLinear/kRigid: kDouble blends and transforms in double (the scalar kernels instantiated for
  // double, single-threaded, not the float jobs; zero weights are skipped); kFloat runs the SIMD
  // float jobs on thread_count threads; kAuto (the default) runs the float jobs on every frame
  // whose float error bound (FloatSkinningErrorBound) is at most auto_tolerance times the rest
  // mesh's extent (its bounding-box diagonal), and double on the others. kDualQuat/kBlend
  // always run the float jobs; under kAuto the frames over the bound are counted.
  SkinPrecision precision = SkinPrecision::kAuto;
  double auto_tolerance = 1e-5;
};

// Which kernels ran, per frame, over a Skinner's life (Skinner::precision_stats).
struct SkinPrecisionStats {
  int64_t float_frames = 0;
  int64_t double_frames = 0;
  int64_t over_bound_frames = 0;  // kAuto, dqs/blend: float frames whose bound exceeded the tolerance
  double max_float_bound = 0;     // the largest bound of a frame that ran in float (model units)
  double rest_extent = 0;         // the rest mesh's bounding-box diagonal
};

// An upper bound on |float - double| of any output coordinate of the float kernels for a
// palette (mesh space -> model space, the top 3 rows used) applied to vertices whose
// coordinates are at most `max_abs_vertex` in magnitude: kFloatErrorUlps * 2^-24 * the largest
// magnitude an output coordinate can reach, max over joints and rows of
// sum_c |A[r][c]| * max_abs_vertex + |t[r]| (the weights sum to 1). kFloatErrorUlps covers the
// palette's rounding to float, up to 8 fused multiply-adds per influence and the final rounding
// to float of the double path; tests/skin measure the ratio actually reached (below 5).
inline constexpr double kFloatErrorUlps = 16;
double FloatSkinningErrorBound(std::span<const Eigen::Matrix4f> palette, double max_abs_vertex);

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
  const SkinPrecisionStats& precision_stats() const { return stats_; }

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
  double max_abs_vertex_ = 0;
  SkinPrecisionStats stats_;
};

}  // namespace mocap::skin
