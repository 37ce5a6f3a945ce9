// SPDX-License-Identifier: MIT
// Fitting SCAPE shape coefficients to silhouettes (silhouette_fit.h), the acceptance of issue 16
// on the MakeHuman shape model of makehuman_shape_model.h: bodies of coefficients the model never
// saw, rendered by body_raster.h from 4 and from 2 orthographic views of 512 pixels, are fitted
// with a mean vertex error below 1% (4 views) and 2% (2 views) of the body's height and a
// silhouette IoU above 0.97 in every view; silhouettes no body explains fail the fit.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "makehuman_shape_model.h"
#include "mocap/body/body_raster.h"
#include "mocap/body/scape_body.h"
#include "mocap/body/silhouette_fit.h"

namespace mocap::body {
namespace {

using test::ShapeModel;

constexpr int32_t kImagePixels = 512;
constexpr double kMinIoU = 0.97;  // issue 16

struct Extent {
  Vec3 centre;
  double height, size;  // along y; the largest side of the box
};

Extent ExtentOf(std::span<const double> y) {
  Vec3 lo = Vec3::Constant(1e300), hi = -lo;
  for (size_t v = 0; 3 * v < y.size(); ++v) {
    lo = lo.cwiseMin(Eigen::Map<const Vec3>(&y[3 * v]));
    hi = hi.cwiseMax(Eigen::Map<const Vec3>(&y[3 * v]));
  }
  return {(lo + hi) / 2, hi.y() - lo.y(), (hi - lo).maxCoeff()};
}

// Orthographic cameras around the vertical at `yaws` (degrees; 0 looks at the front of the body,
// which faces +z), framing the mean body with a margin.
std::vector<Camera> Cameras(std::initializer_list<double> yaws) {
  const Extent e = ExtentOf(ShapeModel().space->Positions({}));
  std::vector<Camera> cameras;
  for (double yaw : yaws) {
    const double a = yaw * kDegToRad;
    cameras.push_back(OrthographicCamera(Vec3(-std::sin(a), 0, -std::cos(a)), Vec3::UnitY(), e.centre,
                                         0.85 * kImagePixels / e.size, kImagePixels, kImagePixels));
  }
  return cameras;
}

std::vector<SilhouetteView> Render(const std::vector<Camera>& cameras, std::span<const double> body) {
  std::vector<SilhouetteView> views;
  for (const Camera& c : cameras) views.push_back({c, RenderSilhouette(c, body, ShapeModel().model.triangles)});
  return views;
}

SilhouetteFitResult Fit(const std::vector<SilhouetteView>& views) {
  const test::ShapeModelFixture& f = ShapeModel();
  return FitSilhouettes(*f.space, f.model.triangles, f.model.shape.variances, views);
}

// Fits unseen shapes seen from `yaws`; the worst mean vertex error (shape only, after the best
// translation) as a fraction of the body's height.
void ExpectFits(std::initializer_list<double> yaws, double max_error_fraction) {
  const test::ShapeModelFixture& f = ShapeModel();
  for (uint64_t seed : {101u, 202u}) {
    const std::vector<double> beta = test::UnseenShape(f.model, seed);
    const std::vector<double> truth = f.space->Positions(beta);
    const double height = ExtentOf(truth).height;
    const auto start = std::chrono::steady_clock::now();
    const SilhouetteFitResult r = Fit(Render(Cameras(yaws), truth));
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    const VertexError shape = TranslationFreeVertexError(f.space->Positions(r.beta), truth);
    const VertexError placed = TranslationFreeVertexError(r.Positions(*f.space), truth);
    double placed_mean = 0;  // the placed body against the truth, no translation removed
    const std::vector<double> x = r.Positions(*f.space);
    for (size_t v = 0; 3 * v < x.size(); ++v)
      placed_mean += (Eigen::Map<const Vec3>(&x[3 * v]) - Eigen::Map<const Vec3>(&truth[3 * v])).norm() / (x.size() / 3.0);
    std::printf("silhouette fit, %zu views, seed %llu: shape error mean %.4f dm (%.3f%% of %.2f dm) max %.4f; placed mean "
                "%.4f (%.4f after the best translation); IoU",
                yaws.size(), static_cast<unsigned long long>(seed), shape.mean, 100 * shape.mean / height, height,
                shape.max, placed_mean, placed.mean);
    for (double iou : r.iou) std::printf(" %.4f", iou);
    std::printf("; chamfer px");
    for (double c : r.chamfer_px) std::printf(" %.3f", c);
    std::printf("; %d steps, %.0f ms\n", r.iterations, ms);
    EXPECT_TRUE(r.ok) << r.failure;
    EXPECT_LT(shape.mean, max_error_fraction * height) << "seed " << seed;
    for (double iou : r.iou) EXPECT_GT(iou, kMinIoU) << "seed " << seed;
  }
}

TEST(SilhouetteFit, FourOrthographicViewsRecoverUnseenShapes) {
  MOCAP_REQUIRE_SHAPE_MODEL();
  ExpectFits({0, 45, 90, 135}, 0.01);
}

TEST(SilhouetteFit, TwoOrthographicViewsRecoverUnseenShapes) {
  MOCAP_REQUIRE_SHAPE_MODEL();
  ExpectFits({0, 90}, 0.02);
}

TEST(SilhouetteFit, PerspectiveViewsFitToo) {
  MOCAP_REQUIRE_SHAPE_MODEL();
  // Two pinhole cameras 40 dm from the body's centre (front and side), 512 pixels, a 35-degree
  // field of view: P = K [R | -R C].
  const test::ShapeModelFixture& f = ShapeModel();
  const Extent e = ExtentOf(f.space->Positions({}));
  const double focal = 0.5 * kImagePixels / std::tan(17.5 * kDegToRad);
  std::vector<Camera> cameras;
  for (const Vec3& forward : {Vec3(0, 0, -1), Vec3(-1, 0, 0)}) {
    const Camera o = OrthographicCamera(forward, Vec3::UnitY(), e.centre, 1, kImagePixels, kImagePixels);
    Mat3 r;  // rows: right, down, forward
    r << o.P.row(0).head<3>(), o.P.row(1).head<3>(), forward.transpose();
    Mat3 k;
    k << focal, 0, kImagePixels / 2.0, 0, focal, kImagePixels / 2.0, 0, 0, 1;
    Mat34 P;
    P << k * r, -k * r * (e.centre - 40 * forward);
    Camera c;
    ASSERT_EQ(MakeCamera(P, kImagePixels, kImagePixels, c), "");
    cameras.push_back(c);
  }
  const std::vector<double> truth = f.space->Positions(test::UnseenShape(f.model, 303));
  const SilhouetteFitResult r = Fit(Render(cameras, truth));
  const VertexError shape = TranslationFreeVertexError(f.space->Positions(r.beta), truth);
  std::printf("perspective, 2 views: shape error mean %.4f dm (%.3f%% of the height), IoU %.4f %.4f\n", shape.mean,
              100 * shape.mean / ExtentOf(truth).height, r.iou[0], r.iou[1]);
  EXPECT_TRUE(r.ok) << r.failure;
  EXPECT_LT(shape.mean, 0.02 * ExtentOf(truth).height);
  // Not part of the acceptance (orthographic views are); measured 0.982 and 0.973.
  for (double iou : r.iou) EXPECT_GT(iou, 0.96);
}

TEST(SilhouetteFit, SilhouettesOfNoBodyFailTheFit) {
  MOCAP_REQUIRE_SHAPE_MODEL();
  const std::vector<Camera> cameras = Cameras({0, 90});
  const std::vector<double> mean = ShapeModel().space->Positions({});
  // A box: the body's bounding rectangle in each view, filled.
  std::vector<SilhouetteView> boxes = Render(cameras, mean);
  for (SilhouetteView& v : boxes) {
    int32_t x0 = v.mask.width, x1 = 0, y0 = v.mask.height, y1 = 0;
    for (int32_t y = 0; y < v.mask.height; ++y) {
      for (int32_t x = 0; x < v.mask.width; ++x) {
        if (!v.mask.at(x, y)) continue;
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    }
    for (int32_t y = y0; y <= y1; ++y) {
      for (int32_t x = x0; x <= x1; ++x) v.mask.pixels[static_cast<size_t>(y * v.mask.width + x)] = 1;
    }
  }
  const SilhouetteFitResult box = Fit(boxes);
  std::printf("box silhouettes: ok %d, IoU %.3f %.3f: %s\n", box.ok, box.iou[0], box.iou[1], box.failure.c_str());
  EXPECT_FALSE(box.ok);
  EXPECT_NE(box.failure, "");
  // Mismatched cameras: the side view's camera magnified 1.3 times about the image centre (the
  // views disagree on the body's height), or upside down. (Swapping the two cameras is not a
  // mismatch: the body turned by 90 degrees explains the images, up to a mirror.)
  const std::vector<SilhouetteView> truth = Render(cameras, ShapeModel().space->Positions(test::UnseenShape(ShapeModel().model, 7)));
  const double c = kImagePixels / 2.0;
  Mat3 zoom, flip;
  zoom << 1.3, 0, -0.3 * c, 0, 1.3, -0.3 * c, 0, 0, 1;
  flip << 1, 0, 0, 0, -1, 2 * c, 0, 0, 1;
  for (const Mat3& change : {zoom, flip}) {
    std::vector<SilhouetteView> views = truth;
    ASSERT_EQ(MakeCamera(change * views[1].camera.P, kImagePixels, kImagePixels, views[1].camera), "");
    const SilhouetteFitResult mismatched = Fit(views);
    std::printf("mismatched camera: ok %d, IoU %.3f %.3f: %s\n", mismatched.ok, mismatched.iou[0], mismatched.iou[1],
                mismatched.failure.c_str());
    EXPECT_FALSE(mismatched.ok);
    EXPECT_NE(mismatched.failure, "");
  }
}

// A pose the fit does not know: the rest pose with these joints turned about world axes
// through them (degrees; the body faces +z, y is up): arms lowered, an elbow and a knee bent,
// a hip flexed and the neck bowed.
struct Turn {
  const char* joint;
  Vec3 axis;
  double degrees;
};
const Turn kUnseenPose[] = {
    {"upperarm01.L", Vec3(0, 0, 1), -25}, {"upperarm01.R", Vec3(0, 0, 1), 25},  {"lowerarm01.L", Vec3(1, 0, 0), -35},
    {"upperleg01.R", Vec3(1, 0, 0), -20}, {"lowerleg01.R", Vec3(1, 0, 0), 30},  {"neck01", Vec3(1, 0, 0), 15},
};

// The rest pose turned by `scale` times kUnseenPose.
std::vector<Quat> PosedRotations(const Skeleton& skeleton, double scale) {
  std::vector<Quat> q = test::RestRotations(skeleton);
  for (const Turn& t : kUnseenPose) {
    const std::optional<int32_t> j = skeleton.FindJoint(t.joint);
    EXPECT_TRUE(j) << t.joint;
    if (!j) continue;
    // Parents before children: the parent's world rotation of the pose so far.
    const std::vector<Mat3> world = WorldRotations(skeleton.parents, q);
    const int32_t parent = skeleton.parents[static_cast<size_t>(*j)];
    const Vec3 axis = parent >= 0 ? Vec3(world[static_cast<size_t>(parent)].transpose() * t.axis) : t.axis;
    q[static_cast<size_t>(*j)] = Quat(Eigen::AngleAxisd(scale * t.degrees * kDegToRad, axis)) * q[static_cast<size_t>(*j)];
  }
  return q;
}

// Shape and pose from four views, starting at the rest pose, for kUnseenPose at `scale`: the
// placed body within 1% of the height of the truth (which measures the pose), the shape at rest
// within 1%, every view's IoU above `min_iou`; the rest-pose fit of the same views below it.
void ExpectPoseFit(double scale, double min_iou) {
  const test::ShapeModelFixture& f = ShapeModel();
  const std::vector<Quat> posed = PosedRotations(f.model.skeleton, scale);
  const std::vector<double> beta = test::UnseenShape(f.model, 404);
  std::vector<double> truth;
  std::string error;
  ASSERT_TRUE(EvaluateScape(f.model, *f.solver, posed, beta, truth, &error)) << error;
  const double height = ExtentOf(f.space->Positions(beta)).height;
  const std::vector<SilhouetteView> views = Render(Cameras({0, 45, 90, 135}), truth);
  const SilhouetteFitResult at_rest = Fit(views);
  const std::vector<Quat> rest = test::RestRotations(f.model.skeleton);
  const auto start = std::chrono::steady_clock::now();
  const SilhouettePoseFitResult r = FitSilhouettesAndPose(f.model, *f.solver, {rest, {}}, views);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(r.local_rotations.size(), posed.size());
  const VertexError placed = TranslationFreeVertexError(r.positions, truth);
  const VertexError shape = TranslationFreeVertexError(f.space->Positions(r.fit.beta), f.space->Positions(beta));
  std::printf("pose x %.2f and shape, 4 views: %zu joints fitted; placed error mean %.4f dm (%.3f%% of %.2f dm), "
              "shape error at rest %.4f dm (%.3f%%); IoU",
              scale, r.fitted_joints.size(), placed.mean, 100 * placed.mean / height, height, shape.mean,
              100 * shape.mean / height);
  for (double iou : r.fit.iou) std::printf(" %.4f", iou);
  std::printf(" (fitted at the rest pose:");
  for (double iou : at_rest.iou) std::printf(" %.4f", iou);
  std::printf("); %d steps, %.0f ms\n", r.fit.iterations, ms);
  EXPECT_TRUE(r.fit.ok) << r.fit.failure;
  for (double iou : r.fit.iou) EXPECT_GT(iou, min_iou) << "scale " << scale;
  EXPECT_LT(*std::min_element(at_rest.iou.begin(), at_rest.iou.end()), min_iou) << "scale " << scale;
  EXPECT_LT(placed.mean, 0.01 * height) << "scale " << scale;
  EXPECT_LT(shape.mean, 0.01 * height) << "scale " << scale;
}

TEST(SilhouetteFit, PoseAndShapeFromFourViewsStartingAtRest) {
  MOCAP_REQUIRE_SHAPE_MODEL();
  // Half the turns (up to 17.5 degrees): the acceptance's IoU. The whole turns (up to 35 degrees),
  // near the reach of a fit from the rest pose: measured 0.965-0.977.
  ExpectPoseFit(0.5, kMinIoU);
  ExpectPoseFit(1.0, 0.95);
}

TEST(SilhouetteFit, PoseFitRefusesAStartOfAnotherSkeleton) {
  MOCAP_REQUIRE_SHAPE_MODEL();
  const test::ShapeModelFixture& f = ShapeModel();
  const std::vector<Quat> short_pose(3, Quat::Identity());
  const std::vector<SilhouetteView> views = Render(Cameras({0, 90}), f.space->Positions({}));
  const SilhouettePoseFitResult r = FitSilhouettesAndPose(f.model, *f.solver, {short_pose, {}}, views);
  EXPECT_FALSE(r.fit.ok);
  EXPECT_EQ(r.fit.failure, "the start pose has 3 joints, the model's skeleton " +
                               std::to_string(f.model.skeleton.joint_count()));
}

TEST(SilhouetteFit, UnusableViewsAreRefusedBeforeFitting) {
  const Camera c = OrthographicCamera(Vec3(0, 0, -1), Vec3::UnitY(), Vec3::Zero(), 10, 64, 48);
  BodyImage some = BlankImage(64, 48);
  some.pixels[100] = 1;
  BodyImage full = BlankImage(64, 48);
  std::fill(full.pixels.begin(), full.pixels.end(), 1);
  EXPECT_EQ(CheckSilhouetteViews({}), "no views");
  EXPECT_EQ(CheckSilhouetteViews(std::vector<SilhouetteView>{{c, some}, {c, BlankImage(64, 48)}}),
            "view 2: the silhouette is empty (no nonzero pixel)");
  EXPECT_EQ(CheckSilhouetteViews(std::vector<SilhouetteView>{{c, full}}),
            "view 1: the silhouette fills the whole image (it has no outline)");
  EXPECT_EQ(CheckSilhouetteViews(std::vector<SilhouetteView>{{c, BlankImage(48, 64)}}),
            "view 1: the image is 48 x 64, its camera 64 x 48");
  EXPECT_EQ(CheckSilhouetteViews(std::vector<SilhouetteView>{{c, some}}), "");
}

}  // namespace
}  // namespace mocap::body
