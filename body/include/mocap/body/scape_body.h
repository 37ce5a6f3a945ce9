// SPDX-License-Identifier: MIT
// Evaluation of a SCAPE model (scape_conventions.h, scape_solver.h): a pose of the model's
// skeleton and shape coefficients beta -> vertex positions.
//
// A frame: world rotations and positions of the joints by forward kinematics of the pose (local
// rotations and translations; scales are not part of a SCAPE pose and are not read), R_part and
// [twist(j1); twist(j2); 1] per part, the predicted edges v_kj = R S Q vhat_kj of every triangle,
// the prefactored solve, then placement: each connected component's anchor-part vertex mean goes
// where the anchor joint's rigid pose transform carries it from the template (scape_solver.h).
//
// ScapeBody binds one shape: S_k(beta) and Q_k's coefficients are folded with the template edges
// once (Q is linear in the twists, so S_k Q_k vhat_kj = S_k C_kj [t1; t2; 1] with C_kj the 3 x 7
// map of the pose coefficients onto edge j), leaving a 6 x 7 matrix per triangle for the frames.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mocap/body/scape_conventions.h"
#include "mocap/body/scape_model.h"
#include "mocap/body/scape_solver.h"
#include "mocap/skeleton/clip.h"

namespace mocap::body {

// A pose of the model's skeleton; the spans point into the caller's memory.
struct ScapePose {
  std::span<const Quat> local_rotations;     // joint_count, parent_from_joint rotations (unit)
  std::span<const Vec3> local_translations;  // joint_count, or empty: the skeleton's rest translations

  // Frame `frame` of `clip` (which must lie in it): its rotations, and its translations gathered
  // into `translations` (which the pose refers to).
  static ScapePose FromClip(const Clip& clip, int64_t frame, std::vector<Vec3>& translations);
};

class ScapeBody {
 public:
  // The body of shape `beta` (coefficients past its end are 0). Nullopt with the reason in
  // `error` when the solver was factored for other triangles, `model` is invalid or beta has more
  // coefficients than the model's shape basis. The body refers to `solver` (which must outlive
  // it and stay where it is) and copies what it needs of `model`.
  static std::optional<ScapeBody> Bind(const ScapeModel& model, const ScapeSolver& solver, std::span<const double> beta,
                                       std::string* error = nullptr);

  // The predicted edges v_k2, v_k3 of every triangle (2P, triangle-major). False when the pose's
  // sizes do not match the skeleton (nothing written).
  bool PredictEdges(const ScapePose& pose, std::span<Vec3> edges) const;
  // Vertex positions (#V x 3, row-major) of the body in `pose`. False as PredictEdges.
  bool Evaluate(const ScapePose& pose, std::span<double> positions, ScapeSolver::Scratch& scratch) const;
  // Frames in parallel on up to `threads` threads (0 = every core; TBB when built with it):
  // frame f into positions[3V f .. 3V (f + 1)). False (nothing written) when a pose or the
  // output's size does not match.
  bool EvaluateFrames(std::span<const ScapePose> poses, std::span<double> positions, int threads) const;

  size_t vertex_count() const { return solver_->vertex_count(); }
  int32_t joint_count() const { return static_cast<int32_t>(parents_.size()); }

 private:
  struct PartJoints {
    int32_t driving = 0;
    std::array<int32_t, 2> regression{-1, -1};
  };
  struct PartFrame {   // of one pose
    Mat3 rotation;     // R_part
    TwistInput input;  // [twist(j1); twist(j2); 1]
  };

  ScapeBody() = default;
  bool PoseFits(const ScapePose& pose) const;
  void PoseParts(const ScapePose& pose, std::vector<PartFrame>& parts, std::vector<Vec3>& anchor_targets) const;
  // Calls sink(k, v_k2, v_k3) for every triangle k.
  template <class Sink>
  void ForEachEdgePair(const std::vector<PartFrame>& parts, const Sink& sink) const;

  const ScapeSolver* solver_ = nullptr;
  std::vector<int32_t> parents_;
  std::vector<Vec3> rest_local_translations_;
  std::vector<Mat3> rest_world_rotations_;
  std::vector<Vec3> rest_world_positions_;
  std::vector<PartJoints> parts_;
  std::vector<int32_t> twist_references_;  // per joint (scape_conventions.h)
  std::vector<uint32_t> triangle_parts_;
  std::vector<int32_t> anchor_joints_;  // per solver component
  std::vector<double> edge_maps_;       // per triangle a 6 x 7 column-major matrix: [S C_k2; S C_k3]
};

// One frame of `model` in shape `beta` (missing coefficients 0) into `positions` (#V x 3):
// binds the shape on every call, so bind a ScapeBody for many frames. False with `error` on a
// model/solver/beta mismatch (as ScapeBody::Bind) or rotations that do not cover the skeleton.
bool EvaluateScape(const ScapeModel& model, const ScapeSolver& solver, std::span<const Quat> local_rotations,
                   std::span<const double> beta, std::vector<double>& positions, std::string* error = nullptr);
// The same for frame `frame` of `clip` (its rotations and translations); false when the clip does
// not have the skeleton's joint count or the frame is outside it.
bool EvaluateScape(const ScapeModel& model, const ScapeSolver& solver, const Clip& clip, int64_t frame,
                   std::span<const double> beta, std::vector<double>& positions, std::string* error = nullptr);

}  // namespace mocap::body
