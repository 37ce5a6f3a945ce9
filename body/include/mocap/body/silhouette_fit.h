// SPDX-License-Identifier: MIT
// Shape coefficients and global placement of a SCAPE body from silhouettes in several calibrated
// views (after Sigal et al. 2007 and Guan et al. 2009, who fit SCAPE to silhouettes).
//
// Unknowns: beta (the model's K coefficients), a rotation R (about the body's centre c, the
// vertex mean of Y0) and a translation t; the body is
//   X_v = R (Y_v(beta) - c) + c + t,  Y(beta) from a ScapeShapeSpace (the pose is fixed there).
// Energy, per view, in pixels of the view's full resolution (a symmetric chamfer distance):
//   E_view = mean over the model's contour vertices v of |p_v - nearest image boundary point|^2
//          + mean over the image's boundary points b of |b - nearest point of the contour|^2
// plus the prior  prior_weight * sum_i beta_i^2 / variance_i  (the model's shape variances).
//  - p_v: the vertex projected by the view's camera. Contour vertices: the ends of the mesh's
//    rim edges (one adjacent triangle facing the camera, the other away: opposite signs of the
//    projected area), kept when their pixel lies within 1.5 pixels of the rendered body's
//    boundary (so rims hidden behind the body do not count); the contour's points are those
//    vertices and the rim edges between two of them (an image point is matched to the nearest
//    point of the edges at its nearest contour vertex).
//  - Image boundary points: the midpoints between 4-neighbour pixel centres of which one is body
//    and the other is not (sub-pixel, no bias to either side).
//  - Nearest points come from exact Euclidean feature transforms of the pixel grid.
// Minimization: Gauss-Newton with the correspondences fixed in each step (an ICP), the step
// damped (Marquardt, 1e-4 of the diagonal) and its rotation limited to 0.2 rad; coarse to fine
// over `levels` resolutions (each twice the previous; the masks reduced by majority), the
// coarsest fitting the first third of the coefficients, the finest all of them; each level stops
// after `iterations` steps or when its best energy has not improved by 1e-4 of itself for three
// steps (the matches change discretely, so one step may not improve), and keeps its best state. The start: beta = 0, R = I, t moving the silhouettes' centroids onto those of
// the rendered mean body (least squares over the views).
//
// The fit is flagged as failed (ok = false, `failure` says why) when a view's silhouette IoU
// (the fitted body rendered by body_raster.h against the image) is below `min_iou`, or a
// coefficient lies beyond `max_sigma` standard deviations: no body of the model explains the
// images. Views that cannot be used (sizes differing from their camera's, no body pixel) are
// refused before fitting by CheckSilhouetteViews.
//
// FitSilhouettesAndPose fits the pose as well (Guan et al. 2009 fit pose and shape together): the
// local rotations of the joints that drive large parts, see SilhouettePoseFitOptions.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "mocap/body/body_image.h"
#include "mocap/body/camera.h"
#include "mocap/body/scape_model.h"
#include "mocap/body/scape_shape_space.h"
#include "mocap/body/scape_solver.h"

namespace mocap::body {

struct SilhouetteView {
  Camera camera;
  BodyImage mask;  // the camera's size; nonzero = body
};

struct SilhouetteFitOptions {
  int levels = 3;             // resolutions (the finest the images' own)
  int iterations = 15;        // Gauss-Newton steps per level, at most
  double prior_weight = 0.01; // against mean squared pixel distances
  double min_iou = 0.9;       // a view below this fails the fit
  double max_sigma = 4;       // a coefficient beyond this many standard deviations fails the fit
};

struct SilhouetteFitResult {
  std::vector<double> beta;             // K
  Mat3 rotation = Mat3::Identity();     // R
  Vec3 translation = Vec3::Zero();      // t
  Vec3 centre = Vec3::Zero();           // c
  std::vector<double> iou;              // per view, at full resolution
  std::vector<double> chamfer_px;       // per view, the root of E_view (pixels)
  int iterations = 0;                   // Gauss-Newton steps over all levels
  bool ok = false;
  std::string failure;                  // why not ok

  // The fitted body placed (#V x 3): X = R (Y(beta) - c) + c + t.
  std::vector<double> Positions(const ScapeShapeSpace& space) const;
};

// Empty when the view can be fitted; else what is wrong ("the image is 640 x 480, its camera
// 512 x 512", "the silhouette is empty (no nonzero pixel)", "... fills the whole image ...").
std::string CheckSilhouetteView(const SilhouetteView& view);
// The same for every view: "no views", or the first refusal prefixed with "view N: " (1-based).
std::string CheckSilhouetteViews(std::span<const SilhouetteView> views);

// Fits `space` (triangles: the model's, #F x 3; variances: the model's shape variances, K) to the
// views (at least one; two or more to see depth). Views that CheckSilhouetteViews refuses give a
// failed result with its message.
SilhouetteFitResult FitSilhouettes(const ScapeShapeSpace& space, std::span<const uint32_t> triangles,
                                   std::span<const double> variances, std::span<const SilhouetteView> views,
                                   const SilhouetteFitOptions& options = {});

// ---- with the pose unknown too ----------------------------------------------------------------
// Unknowns beside beta and the placement: rotation vectors theta_j of the fitted joints, turning
// their start rotations in the parent's frame,
//   q_j = exp(theta_j) q_start_j,
// with the prior  w * sum_j |theta_j|^2  (radians^2, against the same mean squared pixel
// distances), which holds turns the silhouettes do not show (mostly twists about a limb) at the
// start pose; w is pose_prior_weight at the finest resolution and 3 times more at each coarser
// one, so that the coarse levels, whose matches are the least sure, move the joints least.
// Fitted joints: those driving a part whose subtree's parts reach at least `min_joint_extent` of
// the template's size (the largest side of its box) from the joint at rest, except the skeleton's
// roots (the placement turns them): limbs, spine and neck, not hands, fingers or toes, which
// silhouettes of a whole body do not resolve (28 of the MakeHuman skeleton's 163 joints).
// Each resolution runs a shape stage (beta and the placement in the shape space of the current
// pose: the start's size and placement errors are the shape's to explain, not the joints'), then
// `rounds` times a pose stage (theta and the placement at fixed beta) and a shape stage, each as
// the Gauss-Newton loop above. A pose stage evaluates the SCAPE body exactly at every step, and
// takes its derivatives as rigid turns of each fitted joint's subtree about the joint's centre
// (the mean of the vertices its subtree shares with the rest of the mesh); the energy is exact,
// the step Gauss-Newton's for the rigid linearization. No turn exceeds 0.2 radians per step.
// The centre c is the mean body's at the start pose. The fit is local: from the rest pose it
// finds limbs turned by up to 25-35 degrees (tests/body/silhouette_fit_test.cpp);
// larger poses need a start near them (--pose).
struct SilhouettePoseFitOptions {
  SilhouetteFitOptions fit;         // the stages' steps, levels, shape prior and failure checks
  int rounds = 2;                   // pose-then-shape alternations per resolution
  double pose_prior_weight = 3.0;
  double min_joint_extent = 0.15;
};

struct SilhouettePoseFitResult {
  SilhouetteFitResult fit;             // beta, placement, IoU, chamfer, steps of both stages, ok
  std::vector<Quat> local_rotations;   // the fitted pose (joint_count; unfitted joints as started)
  std::vector<int32_t> fitted_joints;  // in skeleton order
  std::vector<double> positions;       // the fitted body in its pose, placed (#V x 3)
};

// The joints FitSilhouettesAndPose fits for `model` (skeleton order).
std::vector<int32_t> SilhouettePoseJoints(const ScapeModel& model, double min_joint_extent);

// Fits shape, placement and pose of `model` (whose solver is `solver`) to the views, starting at
// `start` (the model skeleton's joint count; local translations stay `start`'s). A start of another
// joint count, or views CheckSilhouetteViews refuses, give a failed result with the reason.
SilhouettePoseFitResult FitSilhouettesAndPose(const ScapeModel& model, const ScapeSolver& solver, const ScapePose& start,
                                              std::span<const SilhouetteView> views,
                                              const SilhouettePoseFitOptions& options = {});

}  // namespace mocap::body
