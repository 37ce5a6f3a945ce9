// SPDX-License-Identifier: MIT
// Learning a SCAPE model (Anguelov et al. 2005; conventions in scape_conventions.h): body parts
// merged from dominant-joint parts, the pose model from meshes of one body in many poses, the
// shape model from many bodies in one pose, and shape coefficients for a registered mesh.
//
// Parts. RigidScapeModel gives one part per dominant joint (about 120 on MakeHuman). MergeScapeParts
// joins each of them into the part of its driving joint's nearest ancestor-or-self among a chosen
// set of part-driving joints. Regression joints of a merged part (the two joints nearest to it):
// its driving joint and the driving joint of its first child part (joint order), i.e. the joints
// at its two ends; a part without child parts takes its parent part's driving joint instead. A
// part driven by a skeleton root takes its first two child parts' driving joints: a root's twist
// is the body's global orientation, which does not deform it.
//
// Pose model, per training pose (same topology as the template, its skeleton pose given):
//  R_part from the pose (scape_conventions.h), then Q per triangle minimising
//    sum_k sum_j |R_part Q_k vhat_kj - v_kj|^2 + w_s sum_{adjacent k1, k2 in one part} |Q_k1 - Q_k2|_F^2
//      + eps sum_k |Q_k - I|_F^2
//  with w_s = 0.001 * mean template edge length (algorithms.md 1.3) and eps = 1e-6 * the mean squared
//  edge length (it only pins the out-of-plane column of a triangle in a flat region, where edges and
//  smoothness leave it free). Row l of every Q is one independent sparse system of 3P unknowns; all
//  three rows and all poses share its matrix (it depends on the template only), so it is factored
//  once (Eigen SimplicialLDLT). Then per part, each Q entry of each triangle is regressed on
//  [twist(j1); twist(j2); 1]: the normal matrix X^T X + ridge (7 x 7, ridge on the twist terms only)
//  is factored once per part.
//
// Shape model, per training body (rest pose: R = I, Q_k = Q_k(rest) from the pose model): S per
// triangle minimising sum |S_k Q_k vhat_kj - v_kj|^2 + w_s sum_{adjacent} |S_k1 - S_k2|_F^2 + eps |S_k - I|^2
// (adjacent across parts too, algorithms.md 1.4), then PCA of the 9P vectors through the N x N
// Gram matrix of the centred samples (never a 9P x 9P matrix).
//
// Fitting a registered mesh: its S (as for a training body) projected on the basis,
// beta = U^T (s - mean) (the components are orthonormal), i.e. through the deformation gradients,
// not through the vertex solve.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "mocap/body/scape_model.h"

namespace mocap::body {

// The part-driving joints of MakeHuman's default skeleton that `skeleton` has: root, spine05,
// spine03, spine01, neck01, head and per side clavicle, upperarm01, lowerarm01, wrist (hand and
// fingers), upperleg01, lowerleg01, foot (with toes): 20 parts.
std::vector<int32_t> MakeHumanPartJoints(const Skeleton& skeleton);

// Merges the parts of `model` as described above, keeping only driving joints that get triangles
// (in joint order, named after them). Empty on success, else why not (a part whose joint has no
// ancestor in `driving_joints`, a joint out of range); the model is unchanged on failure.
std::string MergeScapeParts(ScapeModel& model, std::span<const int32_t> driving_joints);

struct ScapeTrainingOptions {
  double smoothness_factor = 0.001;  // w_s = factor * mean template edge length
  double ridge = 1e-3;               // added to the twist terms of each part's 7 x 7 normal matrix, times N
};

// A mesh of the training set: positions #V x 3 in the template's vertex order and, for a pose,
// the local rotations of every skeleton joint.
struct ScapeTrainingMesh {
  std::vector<double> positions;
  std::vector<Quat> local_rotations;
};

// Learns model.pose_regression from `poses` (at least one; the template and parts of `model` are
// used, its shape basis is not). Empty on success, else why not (model unchanged).
std::string LearnPoseModel(ScapeModel& model, std::span<const ScapeTrainingMesh> poses,
                           const ScapeTrainingOptions& options = {});

// Per-triangle S (9P, row-major per triangle) of a rest-pose body given the model's pose model.
// `positions` must have the template's size.
std::vector<double> ShapeDeformationsOf(const ScapeModel& model, std::span<const double> positions,
                                        const ScapeTrainingOptions& options = {});

struct ShapeTrainingReport {
  std::vector<double> eigenvalues;          // of the centred samples' Gram matrix, largest first (all of them)
  std::vector<double> explained_variance;   // cumulative fraction of the total variance, per component
};

// Learns model.shape from rest-pose `bodies` (at least one): `components` > 0 keeps that many (at
// most N - 1, fewer when the data has fewer non-zero modes), else the fewest whose cumulative
// explained variance reaches `variance` (0 < variance <= 1). Empty on success, else why not.
std::string LearnShapeModel(ScapeModel& model, std::span<const std::vector<double>> bodies, int components,
                            double variance, ShapeTrainingReport* report = nullptr,
                            const ScapeTrainingOptions& options = {});

// beta of a registered rest-pose mesh (projection of its S on the basis; see above).
std::vector<double> FitShapeCoefficients(const ScapeModel& model, std::span<const double> positions,
                                         const ScapeTrainingOptions& options = {});

// The same for many meshes: the S fit's matrix factored once. Refers to `model`, which must
// outlive it.
class ScapeShapeFitter {
 public:
  explicit ScapeShapeFitter(const ScapeModel& model, const ScapeTrainingOptions& options = {});
  ~ScapeShapeFitter();
  ScapeShapeFitter(const ScapeShapeFitter&) = delete;
  ScapeShapeFitter& operator=(const ScapeShapeFitter&) = delete;

  bool ok() const;  // false when the matrix could not be factored (then every answer is empty or zero)
  std::vector<double> Deformations(std::span<const double> positions) const;  // 9P, as ShapeDeformationsOf
  std::vector<double> Coefficients(std::span<const double> positions) const;  // beta

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Vertex errors of `predicted` against `target` (#V x 3 each) after the best common translation
// (SCAPE places a body by its anchor part, the training meshes by their own skinning).
struct VertexError {
  double mean = 0, max = 0;
};
VertexError TranslationFreeVertexError(std::span<const double> predicted, std::span<const double> target);
// The distance of every vertex after that translation.
std::vector<double> TranslationFreeVertexDistances(std::span<const double> predicted, std::span<const double> target);

}  // namespace mocap::body
