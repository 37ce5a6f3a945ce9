// SPDX-License-Identifier: MIT
// The conventions of the SCAPE body model (Anguelov et al. 2005), written once; each is pinned
// by tests/body/scape_conventions_test.cpp, and the model, its evaluation, its file and (later)
// its training all go through these functions.
//
//  - Triangle k = (x1, x2, x3) of the template has two template edges from its first vertex:
//    vhat_kj = x_j - x_1, j = 2, 3.
//  - Predicted edge in a pose and shape:  v_kj = R_part(k) * S_k * Q_k * vhat_kj  (this order: Q acts
//    in the template's rest frame, the shape after it, the part's rotation last).
//  - R_part = W_pose(d) * W_rest(d)^-1 for the part's driving joint d, W = the joint's world
//    rotation (product of local rotations from the root; scales are not part of it). Identity in
//    the rest pose.
//  - twist(j) of a regression joint j = the rotation vector (unit axis * angle, angle in [0, pi])
//    of (W_rest(a)^-1 W_rest(j))^-1 * (W_pose(a)^-1 W_pose(j)), where a = the twist reference of j:
//    its nearest proper ancestor among the parts' driving joints (none: W(a) = I). That is the
//    rotation of j's part frame relative to the adjacent part's frame, against rest, in j's rest
//    frame; zero in the rest pose. When a is j's parent it is rest_local(j)^-1 * local(j); through
//    joints between them (a twist bone, a spine segment) it carries their rotations too, as the
//    relative rotation of two adjacent rigid parts of the paper does.
//  - Q_k: a 3x3 matrix whose 9 entries, row-major (entry 3 l + m is row l, column m), are each
//    a_{k,lm}^T [twist(j1); twist(j2); 1] with 7 coefficients per entry, stored entry-major
//    (coefficient c of entry e at 7 e + c): 63 per triangle. j1, j2 are the part's regression
//    joints; a missing one (index -1) contributes a zero twist. Q = I is a_{k,lm} = [0 ... 0 delta_lm].
//  - S_k(beta) = the 9 values (row-major) of triangle k in mean + sum_i beta_i * component_i, where
//    mean and each component hold 9 values per triangle (triangle-major: triangle k at 9 k);
//    coefficients past the end of beta are 0.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "mocap/skeleton/conventions.h"

namespace mocap::body {

inline constexpr int kScapeTwistInputs = 7;    // [twist(j1) (3); twist(j2) (3); 1]
inline constexpr int kScapeMatrixEntries = 9;  // one 3x3 matrix, row-major
inline constexpr int kScapeCoefficientsPerTriangle = kScapeMatrixEntries * kScapeTwistInputs;  // 63

using TwistInput = Eigen::Matrix<double, kScapeTwistInputs, 1>;

// The rotation vector of rest^-1 * posed, angle in [0, pi] (any norm-1 quaternions; q and -q
// give the same vector): twist(j) from the rest and posed rotations of j relative to its twist
// reference (for a reference that is j's parent: j's rest and posed local rotations).
Vec3 JointTwist(const Quat& rest_relative_rotation, const Quat& relative_rotation);

// twist(j) from world rotation matrices: of the reference a and of j, at rest and in the pose.
// Without a reference pass identities for a's.
Vec3 RegressionTwist(const Mat3& rest_reference, const Mat3& rest_joint, const Mat3& reference, const Mat3& joint);

// The twist reference of every joint (-1 when it has none): its nearest proper ancestor whose
// `is_driving` flag is set. `parents` in skeleton order (a parent before its children).
std::vector<int32_t> TwistReferences(std::span<const int32_t> parents, std::span<const uint8_t> is_driving);

// [t1; t2; 1], the regression input of a part.
TwistInput MakeTwistInput(const Vec3& twist1, const Vec3& twist2);

// World rotation matrices of every joint from its local rotations (scales are not part of a pose).
std::vector<Mat3> WorldRotations(std::span<const int32_t> parents, std::span<const Quat> local_rotations);

// [twist(j1); twist(j2); 1] of a part with regression joints `regression` (-1: a zero twist), from
// every joint's twist reference and world rotations at rest and in the pose.
TwistInput PartTwistInput(const std::array<int32_t, 2>& regression, std::span<const int32_t> references,
                          std::span<const Mat3> rest_world, std::span<const Mat3> world);

// R_part from the driving joint's world rotation matrices in the pose and at rest.
inline Mat3 PartRotation(const Mat3& world_rotation_posed, const Mat3& world_rotation_rest) {
  return world_rotation_posed * world_rotation_rest.transpose();
}

// Q_k from its 63 coefficients (entry-major, see above) and the part's regression input.
Mat3 PoseDeformation(std::span<const double> coefficients, const TwistInput& input);

// S_k(beta) of triangle `triangle` from a shape basis of `triangle_count` triangles: `mean` holds
// 9 * triangle_count values, `components` K * 9 * triangle_count (component-major) with
// K >= beta.size().
Mat3 ShapeDeformation(std::span<const double> mean, std::span<const double> components, size_t triangle_count,
                      size_t triangle, std::span<const double> beta);

// The template edges vhat_k2, vhat_k3 of triangle k (`positions`: #V x 3, `triangles`: #F x 3).
std::array<Vec3, 2> TemplateEdges(std::span<const double> positions, std::span<const uint32_t> triangles, size_t k);

// v_kj = R S Q vhat_kj.
inline Vec3 PredictedEdge(const Mat3& r, const Mat3& s, const Mat3& q, const Vec3& template_edge) {
  return r * (s * (q * template_edge));
}

}  // namespace mocap::body
