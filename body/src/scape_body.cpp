// SPDX-License-Identifier: MIT
#include "mocap/body/scape_body.h"

#include <algorithm>
#include <cmath>

#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skin/parallel_ranges.h"

namespace mocap::body {
namespace {

using EdgeMap = Eigen::Matrix<double, 6, kScapeTwistInputs>;  // [S C_k2; S C_k3]
constexpr size_t kEdgeMapValues = 6 * kScapeTwistInputs;

// World transforms of the joints for local rotations and translations, without scales (a SCAPE
// pose has none): the rotation blocks are the joints' world rotations.
std::vector<Mat4> RigidWorld(std::span<const int32_t> parents, std::span<const Quat> rotations,
                             std::span<const Vec3> translations) {
  std::vector<Transform> local(parents.size());
  for (size_t j = 0; j < local.size(); ++j) {
    local[j].rotation = rotations[j];
    local[j].translation = translations[j];
  }
  std::vector<Mat4> world(parents.size());
  LocalToModelJob job{parents, local, world};
  job.Run();
  return world;
}

// Per triangle, S_k(beta) times the map of the pose coefficients onto both template edges:
// column c is S_k Q_k(e_c) vhat_kj for the c-th unit regression input e_c.
std::vector<double> FoldEdgeMaps(const ScapeModel& model, std::span<const double> beta) {
  const size_t triangles = model.triangle_count();
  std::vector<double> maps(kEdgeMapValues * triangles);
  for (size_t k = 0; k < triangles; ++k) {
    const Mat3 s = ShapeDeformation(model.shape.mean, model.shape.components, triangles, k, beta);
    const std::array<Vec3, 2> edges = TemplateEdges(model.template_positions, model.triangles, k);
    const auto coefficients =
        std::span(model.pose_regression).subspan(kScapeCoefficientsPerTriangle * k, kScapeCoefficientsPerTriangle);
    Eigen::Map<EdgeMap> map(maps.data() + kEdgeMapValues * k);
    for (int c = 0; c < kScapeTwistInputs; ++c) {
      const Mat3 sq = s * PoseDeformation(coefficients, TwistInput::Unit(c));
      map.col(c) << sq * edges[0], sq * edges[1];
    }
  }
  return maps;
}

}  // namespace

ScapePose ScapePose::FromClip(const Clip& clip, int64_t frame, std::vector<Vec3>& translations) {
  const size_t first = clip.index(frame, 0);
  const auto joints = static_cast<size_t>(clip.joint_count);
  translations.resize(joints);
  clip.TranslationsAt(frame, translations);
  return {std::span(clip.rotations).subspan(first, joints), translations};
}

std::optional<ScapeBody> ScapeBody::Bind(const ScapeModel& model, const ScapeSolver& solver,
                                         std::span<const double> beta, std::string* error) {
  auto fail = [&](std::string message) -> std::optional<ScapeBody> {
    if (error) *error = std::move(message);
    return std::nullopt;
  };
  if (std::string e = model.Validate(); !e.empty()) return fail(e);
  if (!solver.Fits(model)) return fail("the solver was factored for another template");
  if (beta.size() > model.shape.component_count()) {
    return fail("shape has " + std::to_string(beta.size()) + " coefficients, the model " +
                std::to_string(model.shape.component_count()));
  }
  for (size_t i = 0; i < beta.size(); ++i) {
    if (!std::isfinite(beta[i])) return fail("shape coefficient " + std::to_string(i) + " is not finite");
  }
  ScapeBody body;
  body.solver_ = &solver;
  body.parents_ = model.skeleton.parents;
  std::vector<Quat> rest_rotations;
  for (const Transform& t : model.skeleton.rest_local) {
    rest_rotations.push_back(t.rotation);
    body.rest_local_translations_.push_back(t.translation);
  }
  for (const Mat4& m : RigidWorld(body.parents_, rest_rotations, body.rest_local_translations_)) {
    body.rest_world_rotations_.push_back(m.topLeftCorner<3, 3>());
    body.rest_world_positions_.push_back(m.topRightCorner<3, 1>());
  }
  for (const ScapePart& p : model.parts)
    body.parts_.push_back({p.driving_joint, p.regression_joints});
  body.triangle_parts_ = model.triangle_parts;
  body.twist_references_ = TwistReferences(model);
  for (const ScapeComponent& c : solver.components())
    body.anchor_joints_.push_back(model.parts[c.anchor_part].driving_joint);
  body.edge_maps_ = FoldEdgeMaps(model, beta);
  return body;
}

bool ScapeBody::PoseFits(const ScapePose& pose) const {
  const auto joints = static_cast<size_t>(joint_count());
  return pose.local_rotations.size() == joints &&
         (pose.local_translations.empty() || pose.local_translations.size() == joints);
}

void ScapeBody::PoseParts(const ScapePose& pose, std::vector<PartFrame>& parts,
                          std::vector<Vec3>& anchor_targets) const {
  const std::span<const Vec3> translations =
      pose.local_translations.empty() ? std::span<const Vec3>(rest_local_translations_) : pose.local_translations;
  const std::vector<Mat4> world = RigidWorld(parents_, pose.local_rotations, translations);
  std::vector<Mat3> world_rotations(world.size());
  for (size_t j = 0; j < world.size(); ++j) world_rotations[j] = world[j].topLeftCorner<3, 3>();
  auto rotation = [&](int32_t j) {
    return PartRotation(world[static_cast<size_t>(j)].topLeftCorner<3, 3>(),
                        rest_world_rotations_[static_cast<size_t>(j)]);
  };
  parts.resize(parts_.size());
  for (size_t p = 0; p < parts_.size(); ++p) {
    parts[p].rotation = rotation(parts_[p].driving);
    parts[p].input = PartTwistInput(parts_[p].regression, twist_references_, rest_world_rotations_, world_rotations);
  }
  anchor_targets.resize(anchor_joints_.size());
  for (size_t c = 0; c < anchor_joints_.size(); ++c) {
    const auto a = static_cast<size_t>(anchor_joints_[c]);
    const Vec3 from_joint = solver_->components()[c].template_anchor_mean - rest_world_positions_[a];
    anchor_targets[c] = rotation(anchor_joints_[c]) * from_joint + world[a].topRightCorner<3, 1>();
  }
}

template <class Sink>
void ScapeBody::ForEachEdgePair(const std::vector<PartFrame>& parts, const Sink& sink) const {
  for (size_t k = 0; k < triangle_parts_.size(); ++k) {
    const PartFrame& part = parts[triangle_parts_[k]];
    const Eigen::Matrix<double, 6, 1> folded =
        Eigen::Map<const EdgeMap>(edge_maps_.data() + kEdgeMapValues * k) * part.input;
    sink(k, part.rotation * folded.head<3>(), part.rotation * folded.tail<3>());
  }
}

bool ScapeBody::PredictEdges(const ScapePose& pose, std::span<Vec3> edges) const {
  if (!PoseFits(pose) || edges.size() != 2 * triangle_parts_.size()) return false;
  std::vector<PartFrame> parts;
  std::vector<Vec3> anchor_targets;
  PoseParts(pose, parts, anchor_targets);
  ForEachEdgePair(parts, [&](size_t k, const Vec3& e2, const Vec3& e3) {
    edges[2 * k] = e2;
    edges[2 * k + 1] = e3;
  });
  return true;
}

bool ScapeBody::Evaluate(const ScapePose& pose, std::span<double> positions, ScapeSolver::Scratch& scratch) const {
  if (!PoseFits(pose) || positions.size() != 3 * vertex_count()) return false;
  std::vector<PartFrame> parts;
  std::vector<Vec3> anchor_targets;
  PoseParts(pose, parts, anchor_targets);
  solver_->Begin(scratch);
  ForEachEdgePair(parts,
                  [&](size_t k, const Vec3& e2, const Vec3& e3) { solver_->AddTriangleEdges(k, e2, e3, scratch); });
  solver_->Finish(anchor_targets, positions, scratch);
  return true;
}

bool ScapeBody::EvaluateFrames(std::span<const ScapePose> poses, std::span<double> positions, int threads) const {
  const size_t per_frame = 3 * vertex_count();
  if (positions.size() != per_frame * poses.size()) return false;
  if (!std::all_of(poses.begin(), poses.end(), [&](const ScapePose& p) { return PoseFits(p); })) return false;
  // A few ranges per thread: each allocates its scratch once.
  const size_t grain = std::max<size_t>(1, poses.size() / (4 * static_cast<size_t>(skin::ResolveThreadCount(threads))));
  skin::ParallelRanges(poses.size(), threads, grain, [&](size_t begin, size_t end) {
    ScapeSolver::Scratch scratch;
    for (size_t f = begin; f < end; ++f) Evaluate(poses[f], positions.subspan(per_frame * f, per_frame), scratch);
  });
  return true;
}

bool EvaluateScape(const ScapeModel& model, const ScapeSolver& solver, std::span<const Quat> local_rotations,
                   std::span<const double> beta, std::vector<double>& positions, std::string* error) {
  const std::optional<ScapeBody> body = ScapeBody::Bind(model, solver, beta, error);
  if (!body) return false;
  if (local_rotations.size() != static_cast<size_t>(body->joint_count())) {
    if (error)
      *error = "the pose has " + std::to_string(local_rotations.size()) + " rotations for " +
               std::to_string(body->joint_count()) + " joints";
    return false;
  }
  positions.resize(3 * body->vertex_count());
  ScapeSolver::Scratch scratch;
  return body->Evaluate({local_rotations, {}}, positions, scratch);
}

bool EvaluateScape(const ScapeModel& model, const ScapeSolver& solver, const Clip& clip, int64_t frame,
                   std::span<const double> beta, std::vector<double>& positions, std::string* error) {
  auto fail = [&](std::string message) {
    if (error) *error = std::move(message);
    return false;
  };
  if (clip.joint_count != model.skeleton.joint_count())
    return fail("the clip has " + std::to_string(clip.joint_count) + " joints, the model's skeleton " +
                std::to_string(model.skeleton.joint_count()));
  if (frame < 0 || frame >= clip.frame_count)
    return fail("frame " + std::to_string(frame) + " is outside the clip's " + std::to_string(clip.frame_count));
  if (std::string e = clip.Validate(model.skeleton); !e.empty()) return fail("clip: " + e);
  const std::optional<ScapeBody> body = ScapeBody::Bind(model, solver, beta, error);
  if (!body) return false;
  positions.resize(3 * body->vertex_count());
  ScapeSolver::Scratch scratch;
  std::vector<Vec3> translations;
  return body->Evaluate(ScapePose::FromClip(clip, frame, translations), positions, scratch);
}

}  // namespace mocap::body
