// SPDX-License-Identifier: MIT
// Part rotations of a posed mesh of the template body, for training a SCAPE pose model from
// meshes that come without their skeleton pose (Anguelov et al. 2005 align each part rigidly;
// algorithms.md 1.3).
//
// R_part by orthogonal Procrustes (Kabsch): the proper rotation (det +1) that best carries the
// part's template vertices onto the posed ones, both centred on their means (translation is not
// part of R_part), unweighted, through the SVD of the 3x3 cross-covariance. A part's vertices are
// those only its triangles use: a vertex shared with another part's triangles is left out, as
// the skin blends both parts' motions there (on MakeHuman posed by DQS this lowers the mean
// R_part error from 2.1 to 1.6 degrees; tests/body/scape_procrustes_test.cpp). A part with fewer
// than 3 such vertices takes every corner of its triangles. Parts that share a driving joint are
// fitted together (a skeleton pose gives one rotation per joint), so they get one R. A part whose
// vertices are collinear leaves the rotation about their line undetermined: one of the equally
// good fits is returned.
//
// Local rotations from part rotations (so that LearnPoseModel takes them unchanged), joints in
// order (parents first):
//  - a part's driving joint d gets the world rotation W(d) = R_part * W_rest(d), hence the local
//    rotation W(parent)^-1 * W(d) (a root: W(d));
//  - a joint that drives no part follows its parent: it keeps its rest local rotation.
// Forward kinematics of these rotations gives back R_part = W(d) W_rest(d)^-1 for every part
// (scape_conventions.h). A driving joint's twist is then its rotation relative to the nearest
// driving ancestor's frame with the joints between them at rest: where a pose also turned those
// joints (MakeHuman's spine04, upperarm02, ...), the twist holds their rotation too and differs
// from the pose's own local twist.
#pragma once

#include <span>
#include <vector>

#include "mocap/body/scape_model.h"

namespace mocap::body {

// `model` must be valid (ScapeModel::Validate); its template, parts and skeleton are used.

// R_part of every part of `model` (parts.size() rotations) from `positions` (#V x 3, the
// template's vertex order). Empty when `positions` does not have the template's size.
std::vector<Mat3> EstimatePartRotations(const ScapeModel& model, std::span<const double> positions);

// The local rotations of every skeleton joint (joint_count, unit) that realise `part_rotations`
// (one per part) as described above. Empty when the count does not match the parts.
std::vector<Quat> LocalRotationsFromParts(const ScapeModel& model, std::span<const Mat3> part_rotations);

// Both steps: the local rotations of the pose of a posed mesh (empty on a size mismatch).
std::vector<Quat> EstimatePoseRotations(const ScapeModel& model, std::span<const double> positions);

}  // namespace mocap::body
