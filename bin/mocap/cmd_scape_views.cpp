// SPDX-License-Identifier: MIT
// mocap scape fit MODEL --silhouette CAMERA.json IMAGE.png [--silhouette ...] [--pose MOTION [--frame F]]
//                 [--json] [-o COEFFS.json]
// mocap scape render MODEL [--shape COEFFS.json] [--pose MOTION [--frame F]] --camera CAMERA.json -o IMAGE.png
//                    [--preview PREVIEW.png]
// mocap scape measure MESH.obj [--up AXIS] [--json]
// mocap scape reshape MODEL (--mesh BODY.obj | --shape COEFFS.json) --shapes DIR --set NAME=V|+P%|-P% ...
//                     -o OUT.(obj|json) [--json]
//   Bodies seen in calibrated silhouettes (body/silhouette_fit.h), drawn by the project's exact
//   rasterizer (body/body_raster.h), measured (body/body_measurements.h) and reshaped by
//   measurements (body/scape_reshape.h). COEFFS.json: {"shape": [...]} and, from a silhouette
//   fit, {"placement": {"rotation": [9, row-major], "translation": [3], "centre": [3]}}: the body
//   is R (Y - centre) + centre + translation, which render applies; from a fit with --fit-pose also
//   {"pose": {"joints": [names], "rotations": [[w, x, y, z] local, per joint]}, "fitted_joints":
//   [names]}, which render poses the body in when no --pose is given.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "command.h"
#include "mocap/base/file_io.h"
#include "mocap/base/number_text.h"
#include "mocap/body/body_measurements.h"
#include "mocap/body/body_raster.h"
#include "mocap/body/scape_reshape.h"
#include "mocap/body/scape_training.h"
#include "mocap/body/silhouette_fit.h"
#include "mocap/formats/vertex_cache.h"
#include "mocap/skeleton/coordinate_system.h"
#include "scape_cli.h"
#include "scape_views.h"

namespace mocap::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// A number for JSON: null when it is not finite (a measurement that cannot be taken); for people: "-".
Json Number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }
std::string Shown(double v) { return std::isfinite(v) ? FormatDouble(v) : "-"; }

// ---- poses, placements, meshes ---------------------------------------------------------------

// The pose of a body: frame `frame` of a motion retargeted onto the model's skeleton, or the rest
// pose (a one-frame clip at rest) when there is no motion.
struct BodyPose {
  Clip clip;
  int64_t frame = 0;
  mutable std::vector<Vec3> translations;  // the pose's, gathered by pose()
  body::ScapePose pose() const { return body::ScapePose::FromClip(clip, frame, translations); }
};

int LoadPose(const char* command, const std::string& motion, int64_t frame, const InputOptions& input,
             const Skeleton& skeleton, BodyPose& out) {
  if (motion.empty()) {
    out.clip = Clip::AtRest(skeleton, 1, 1.0 / 30);
    out.frame = 0;
    return kExitOk;
  }
  BodyMotion m;
  if (const int c = RetargetOntoBody(command, motion, input, skeleton, m); c) return c;
  if (frame < 0 || frame >= m.clip.frame_count) {
    return UsageError(command, "--frame " + std::to_string(frame) + ": " + motion + " has " +
                                   std::to_string(m.clip.frame_count) + " frames (0 to " +
                                   std::to_string(m.clip.frame_count - 1) + ")");
  }
  out.clip = std::move(m.clip);
  out.frame = frame;
  return kExitOk;
}

// X = R (Y - centre) + centre + translation.
struct Placement {
  Mat3 rotation = Mat3::Identity();
  Vec3 translation = Vec3::Zero(), centre = Vec3::Zero();

  void Apply(std::vector<double>& y) const {
    for (size_t v = 0; 3 * v < y.size(); ++v) {
      Eigen::Map<Vec3> x(&y[3 * v]);
      x = rotation * (x - centre) + centre + translation;
    }
  }
  Json ToJson() const {
    Json r = Json::array();
    for (int i = 0; i < 9; ++i) r.push_back(rotation(i / 3, i % 3));
    return Json{{"rotation", r},
                {"translation", {translation.x(), translation.y(), translation.z()}},
                {"centre", {centre.x(), centre.y(), centre.z()}}};
  }
};

// An OBJ with the template's vertex count, as doubles; an exit code on failure.
int ReadBodyObj(const std::string& path, size_t vertex_count, uint64_t max_bytes, std::vector<double>& positions) {
  auto mesh = formats::ReadObj(path, max_bytes);
  PrintDiagnostics(mesh.diagnostics);
  if (!mesh.ok()) return ExitCodeFor(mesh.diagnostics);
  if (mesh.value->mesh.vertex_count() != vertex_count) {
    std::fprintf(stderr, "%s:1:1: error: %zu vertices, the model's template has %zu\n", path.c_str(),
                 mesh.value->mesh.vertex_count(), vertex_count);
    return kExitBadInput;
  }
  positions.assign(mesh.value->mesh.positions.begin(), mesh.value->mesh.positions.end());
  return kExitOk;
}

bool WriteBodyObj(const std::string& path, const body::ScapeModel& model, std::span<const double> y, Diagnostics& d) {
  skin::Mesh mesh;
  mesh.name = fs::path(path).stem().string();
  mesh.positions.assign(y.begin(), y.end());
  mesh.triangles = model.triangles;
  return formats::WriteObj(path, mesh, d);
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// ---- fit ---------------------------------------------------------------------------------------

// The views of --silhouette; an exit code on failure (each problem located in its file).
int LoadViews(const SilhouetteFitCli& args, std::vector<body::SilhouetteView>& views) {
  for (const auto& [camera_path, image_path] : args.views) {
    auto camera = body::LoadCamera(camera_path);
    PrintDiagnostics(camera.diagnostics);
    if (!camera.ok()) return ExitCodeFor(camera.diagnostics);
    auto image = body::LoadSilhouettePng(image_path);
    PrintDiagnostics(image.diagnostics);
    if (!image.ok()) return ExitCodeFor(image.diagnostics);
    body::SilhouetteView view{*camera.value, std::move(*image.value)};
    if (const std::string e = body::CheckSilhouetteView(view); !e.empty()) {
      std::fprintf(stderr, "%s: error: %s (camera %s)\n", image_path.c_str(), e.c_str(), camera_path.c_str());
      return kExitBadInput;
    }
    views.push_back(std::move(view));
  }
  return kExitOk;
}

// The pose of a --fit-pose fit: joint names and local rotations (w, x, y, z).
Json PoseJson(const Skeleton& skeleton, const body::SilhouettePoseFitResult& p) {
  Json rotations = Json::array();
  for (const Quat& q : p.local_rotations) rotations.push_back({q.w(), q.x(), q.y(), q.z()});
  return Json{{"joints", skeleton.names}, {"rotations", rotations}};
}

Json FitJson(const SilhouetteFitCli& args, const body::SilhouetteFitResult& r) {
  Json views = Json::array();
  for (size_t v = 0; v < r.iou.size(); ++v) {
    views.push_back(Json{{"camera", args.views[v].first},
                         {"image", args.views[v].second},
                         {"iou", r.iou[v]},
                         {"chamfer_px", r.chamfer_px[v]}});
  }
  Placement placement{r.rotation, r.translation, r.centre};
  Json out{{"shape", r.beta}, {"placement", placement.ToJson()}, {"views", views}, {"iterations", r.iterations},
           {"ok", r.ok}};
  if (!r.ok) out["failure"] = r.failure;
  return out;
}

void PrintFit(const SilhouetteFitCli& args, const body::SilhouetteFitResult& r) {
  for (size_t v = 0; v < r.iou.size(); ++v) {
    std::printf("view %zu (%s): IoU %.4f, chamfer %.3f px\n", v + 1, args.views[v].second.c_str(), r.iou[v],
                r.chamfer_px[v]);
  }
  std::printf("shape:");
  for (double b : r.beta) std::printf(" %s", FormatDouble(b).c_str());
  const Eigen::AngleAxisd turn(r.rotation);
  std::printf("\nplacement: rotation %.4g deg, translation %s %s %s\n%d Gauss-Newton steps\n",
              turn.angle() / kDegToRad, FormatDouble(r.translation.x()).c_str(), FormatDouble(r.translation.y()).c_str(),
              FormatDouble(r.translation.z()).c_str(), r.iterations);
}

}  // namespace

std::shared_ptr<SilhouetteFitCli> AddSilhouetteFitOptions(CLI::App& fit) {
  auto args = std::make_shared<SilhouetteFitCli>();
  fit.add_option("--silhouette", args->views,
                 "CAMERA.json IMAGE.png: a calibrated view and its silhouette PNG (nonzero = body); repeatable");
  fit.add_option("--pose", args->pose, "With --silhouette: the body's pose, a motion retargeted onto the model");
  fit.add_option("--frame", args->frame, "The frame of --pose (default 0)")->check(CLI::NonNegativeNumber);
  fit.add_flag("--fit-pose", args->fit_pose,
               "Fit the pose too (limbs, spine, neck), starting at --pose or the rest pose; COEFFS.json gets it");
  fit.add_option("--levels", args->levels, "Coarse-to-fine resolutions (default 3)")->check(CLI::Range(1, 8));
  fit.add_option("--iterations", args->iterations, "Gauss-Newton steps per resolution, at most (default 15)")
      ->check(CLI::Range(1, 1000));
  fit.add_option("--prior", args->prior, "Weight of the shape prior sum beta^2 / variance (default 0.01)")
      ->check(CLI::Range(0.0, 1e6));
  fit.add_option("--min-iou", args->min_iou, "A view's silhouette IoU below this fails the fit (default 0.9)")
      ->check(CLI::Range(0.0, 1.0));
  return args;
}

int RunSilhouetteFit(const std::string& model_path, bool json, const std::string& out, const InputOptions& input,
                     const SilhouetteFitCli& args) {
  body::ScapeModel model;
  std::optional<body::ScapeSolver> solver;
  if (const int c = LoadScapeForCommand(model_path, input, model, solver); c) return c;
  BodyPose pose;
  if (const int c = LoadPose("scape fit", args.pose, args.frame, input, model.skeleton, pose); c) return c;
  std::string error;
  std::optional<body::ScapeShapeSpace> space;  // at the fixed pose; a pose fit makes its own
  if (!args.fit_pose) {
    space = body::ScapeShapeSpace::Make(model, *solver, pose.pose(), &error);
    if (!space) {
      std::fprintf(stderr, "mocap scape fit: error: %s\n", error.c_str());
      return kExitBadInput;
    }
  }
  std::vector<body::SilhouetteView> views;
  if (const int c = LoadViews(args, views); c) return c;
  body::SilhouettePoseFitOptions options;
  options.fit.levels = args.levels;
  options.fit.iterations = args.iterations;
  options.fit.prior_weight = args.prior;
  options.fit.min_iou = args.min_iou;
  body::SilhouettePoseFitResult posed;
  if (args.fit_pose) posed = body::FitSilhouettesAndPose(model, *solver, pose.pose(), views, options);
  const body::SilhouetteFitResult r =
      args.fit_pose ? posed.fit : body::FitSilhouettes(*space, model.triangles, model.shape.variances, views, options.fit);
  Json result = FitJson(args, r);
  if (args.fit_pose && !posed.local_rotations.empty()) {
    Json fitted = Json::array();
    for (int32_t j : posed.fitted_joints) fitted.push_back(model.skeleton.names[static_cast<size_t>(j)]);
    result["pose"] = PoseJson(model.skeleton, posed);
    result["fitted_joints"] = fitted;
  }
  if (json) {
    std::printf("%s\n", JsonText(result).c_str());
  } else {
    PrintFit(args, r);
    if (result.contains("fitted_joints")) std::printf("pose: %zu joints fitted\n", result["fitted_joints"].size());
  }
  if (!r.ok) {
    std::fprintf(stderr, "mocap scape fit: error: the fit failed: %s%s\n", r.failure.c_str(),
                 out.empty() ? "" : ("; " + out + " not written").c_str());
    return kExitFailure;
  }
  if (out.empty()) return kExitOk;
  Json coeffs = std::move(result);
  coeffs.erase("ok");
  Diagnostics d;
  WriteFileBytes(out, JsonText(coeffs, 1) + "\n", d);
  PrintDiagnostics(d);
  return ExitCodeFor(d);
}

namespace {

// ---- render ------------------------------------------------------------------------------------

struct RenderArgs {
  std::string model, shape, pose, camera, out, preview;
  int64_t frame = 0;
  InputOptions input;
};

int RunRender(const RenderArgs& a) {
  for (const std::string& png : {a.out, a.preview}) {
    if (!png.empty() && Lower(fs::path(png).extension().string()) != ".png")
      return UsageError("scape render", png + ": the image must be .png");
  }
  body::ScapeModel model;
  std::optional<body::ScapeSolver> solver;
  if (const int c = LoadScapeForCommand(a.model, a.input, model, solver); c) return c;
  body::ScapeCoefficients coefficients;
  if (!a.shape.empty()) {
    if (const int c = ReadScapeCoefficients(a.shape, model, a.input.limits.max_bytes, coefficients); c) return c;
  }
  const std::vector<double>& beta = coefficients.shape;
  Placement placement;
  if (coefficients.placement) {
    placement = {coefficients.placement->rotation, coefficients.placement->translation, coefficients.placement->centre};
  }
  auto camera = body::LoadCamera(a.camera);
  PrintDiagnostics(camera.diagnostics);
  if (!camera.ok()) return ExitCodeFor(camera.diagnostics);
  BodyPose pose;
  if (const int c = LoadPose("scape render", a.pose, a.frame, a.input, model.skeleton, pose); c) return c;
  if (a.pose.empty()) {  // the fitted pose, when COEFFS.json has one
    for (size_t j = 0; j < coefficients.pose_rotations.size(); ++j)
      pose.clip.rotations[pose.clip.index(0, static_cast<int32_t>(j))] = coefficients.pose_rotations[j];
  }
  std::string error;
  auto scape = body::ScapeBody::Bind(model, *solver, beta, &error);
  if (!scape) {
    std::fprintf(stderr, "mocap scape render: error: %s\n", error.c_str());
    return kExitBadInput;
  }
  std::vector<double> y(model.template_positions.size());
  body::ScapeSolver::Scratch scratch;
  scape->Evaluate(pose.pose(), y, scratch);
  placement.Apply(y);
  const body::BodyImage silhouette = body::RenderSilhouette(*camera.value, y, model.triangles);
  Diagnostics d;
  if (body::WriteGrayPng(silhouette, 255, a.out, d) && !a.preview.empty())
    body::WriteGrayPng(body::RenderShaded(*camera.value, y, model.triangles), 1, a.preview, d);
  PrintDiagnostics(d);
  if (d.HasErrors()) return ExitCodeFor(d);
  const size_t body_pixels = silhouette.CountNonzero();
  std::printf("%s: %d x %d, %zu body pixels (%.1f%%)%s\n", a.out.c_str(), silhouette.width, silhouette.height,
              body_pixels, 100.0 * static_cast<double>(body_pixels) / static_cast<double>(silhouette.pixels.size()),
              body_pixels ? "" : ": the body is not in view");
  return kExitOk;
}

// ---- measure -----------------------------------------------------------------------------------

struct MeasureArgs {
  std::string mesh, up = "+y";
  bool json = false;
};

Json MeasurementsJson(const body::BodyMeasurements& m) {
  Json out = Json::object();
  for (size_t i = 0; i < body::kMeasurementCount; ++i) out[body::MeasurementName(static_cast<body::Measurement>(i))] = Number(m.values[i]);
  return out;
}

int RunMeasure(const MeasureArgs& a) {
  const std::optional<Axis> up = ParseAxis(a.up);
  if (!up) return UsageError("scape measure", "--up " + a.up + ": expected x, y, z, -x, -y or -z");
  auto obj = formats::ReadObj(a.mesh);
  PrintDiagnostics(obj.diagnostics);
  if (!obj.ok()) return ExitCodeFor(obj.diagnostics);
  const skin::Mesh& mesh = obj.value->mesh;
  const std::vector<double> positions(mesh.positions.begin(), mesh.positions.end());
  const body::BodyMeasurements m = body::MeasureBody(positions, mesh.triangles, AxisVector(*up));
  if (a.json) {
    Json sections = Json::object();
    for (body::Measurement s : {body::Measurement::kChest, body::Measurement::kWaist, body::Measurement::kHips})
      sections[body::MeasurementName(s)] = *body::SectionHeightFraction(s);
    Json out{{"file", a.mesh}, {"vertices", mesh.vertex_count()}, {"triangles", mesh.triangle_count()},
             {"up", AxisName(*up)}, {"closed", m.closed()}, {"boundary_edges", m.boundary_edges},
             {"nonmanifold_edges", m.nonmanifold_edges}};
    out.update(MeasurementsJson(m));
    out["section_height_fractions"] = sections;
    std::printf("%s\n", JsonText(out).c_str());
    return kExitOk;
  }
  std::printf("%s: %zu vertices, %zu triangles, up %s (the mesh's units)\n", a.mesh.c_str(), mesh.vertex_count(),
              mesh.triangle_count(), AxisName(*up));
  for (size_t i = 0; i < body::kMeasurementCount; ++i) {
    const auto which = static_cast<body::Measurement>(i);
    std::printf("%s: %s", body::MeasurementName(which), Shown(m.values[i]).c_str());
    if (const auto f = body::SectionHeightFraction(which)) std::printf(" (at %.2f of the height)", *f);
    if (which == body::Measurement::kVolume && !m.closed())
      std::printf(" (not closed: %zu boundary, %zu non-manifold edges)", m.boundary_edges, m.nonmanifold_edges);
    std::printf("\n");
  }
  return kExitOk;
}

// ---- reshape -----------------------------------------------------------------------------------

struct ReshapeArgs {
  std::string model, mesh, shape, shapes, out;
  std::vector<std::string> sets;
  bool json = false;
  InputOptions input;
};

// --set NAME=V (a value in the model's units), NAME=+P% or NAME=-P% (relative to the body).
struct SetRequest {
  body::Measurement measurement;
  double value = 0;
  bool relative = false;  // value: the percentage
};

int ParseSets(const std::vector<std::string>& sets, std::vector<SetRequest>& out) {
  for (const std::string& s : sets) {
    const size_t eq = s.find('=');
    const std::optional<body::Measurement> m = body::MeasurementByName(s.substr(0, eq));
    if (eq == std::string::npos || !m)
      return UsageError("scape reshape", "--set " + s + ": expected NAME=VALUE with NAME height, volume, chest, waist or hips");
    std::string value = s.substr(eq + 1);
    SetRequest r{*m};
    r.relative = !value.empty() && value.back() == '%' && (value[0] == '+' || value[0] == '-');
    if (r.relative) value.pop_back();
    const std::optional<double> v = ParseDecimal(value);
    if (!v || !std::isfinite(*v) || (!r.relative && !(*v > 0)) || (r.relative && !(*v > -100))) {
      return UsageError("scape reshape", "--set " + s + ": expected a positive value, or +P% / -P% (P above -100)");
    }
    r.value = *v;
    if (std::any_of(out.begin(), out.end(), [&](const SetRequest& o) { return o.measurement == r.measurement; }))
      return UsageError("scape reshape", "--set " + s + ": " + body::MeasurementName(*m) + " is set twice");
    out.push_back(r);
  }
  if (out.empty()) return UsageError("scape reshape", "nothing to change: give --set NAME=VALUE");
  return kExitOk;
}

// The map over the training bodies of --shapes: their coefficients (the registered-mesh fit) and
// the measurements of the model's bodies of those coefficients.
int LearnMap(const ReshapeArgs& a, const body::ScapeModel& model, const body::ScapeShapeSpace& space,
             const body::ScapeShapeFitter& fitter, const Vec3& up, std::span<const body::Measurement> which,
             body::ReshapeMap& map, size_t& bodies) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(a.shapes, ec)) {
    if (e.path().extension() == ".obj") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<std::vector<double>> betas;
  std::vector<body::BodyMeasurements> measured;
  ProgressBar progress("reading bodies", static_cast<int64_t>(files.size()), 20);
  for (const fs::path& f : files) {
    std::vector<double> positions;
    if (const int c = ReadBodyObj(f.string(), model.vertex_count(), a.input.limits.max_bytes, positions); c) return c;
    betas.push_back(fitter.Coefficients(positions));
    measured.push_back(body::MeasureBody(space.Positions(betas.back()), model.triangles, up));
    progress.Update(static_cast<int64_t>(betas.size()));
  }
  bodies = betas.size();
  if (const std::string e = body::LearnReshapeMap(betas, measured, which, map); !e.empty()) {
    std::fprintf(stderr, "mocap scape reshape: error: %s: %s\n", a.shapes.c_str(), e.c_str());
    return kExitBadInput;
  }
  return kExitOk;
}

Json ReshapeJson(const body::ReshapeResult& r, std::span<const body::ReshapeTarget> targets) {
  Json t = Json::object();
  for (const body::ReshapeTarget& target : targets) t[body::MeasurementName(target.measurement)] = target.value;
  return Json{{"shape", r.beta}, {"before", MeasurementsJson(r.before)}, {"after", MeasurementsJson(r.after)},
              {"targets", t}, {"newton_steps", r.iterations}, {"reached", r.reached}};
}

int RunReshape(const ReshapeArgs& a) {
  const std::string ext = Lower(fs::path(a.out).extension().string());
  if (ext != ".obj" && ext != ".json") return UsageError("scape reshape", "-o " + a.out + ": the output must be .obj or .json");
  if (a.mesh.empty() == a.shape.empty()) return UsageError("scape reshape", "give one of --mesh BODY.obj and --shape COEFFS.json");
  std::vector<SetRequest> sets;
  if (const int c = ParseSets(a.sets, sets); c) return c;
  body::ScapeModel model;
  std::optional<body::ScapeSolver> solver;
  if (const int c = LoadScapeForCommand(a.model, a.input, model, solver); c) return c;
  const BodyPose rest{Clip::AtRest(model.skeleton, 1, 1.0 / 30), 0, {}};
  std::string error;
  const auto space = body::ScapeShapeSpace::Make(model, *solver, rest.pose(), &error);
  if (!space) {
    std::fprintf(stderr, "mocap scape reshape: error: %s\n", error.c_str());
    return kExitBadInput;
  }
  const body::ScapeShapeFitter fitter(model);
  std::vector<double> beta0;
  if (!a.mesh.empty()) {
    std::vector<double> positions;
    if (const int c = ReadBodyObj(a.mesh, model.vertex_count(), a.input.limits.max_bytes, positions); c) return c;
    beta0 = fitter.Coefficients(positions);
  } else if (const int c = ReadScapeShape(a.shape, model, a.input.limits.max_bytes, beta0); c) {
    return c;
  }
  const Vec3 up = AxisVector(model.skeleton.coords.axes.up);
  std::vector<body::Measurement> which;
  for (const SetRequest& s : sets) which.push_back(s.measurement);
  body::ReshapeMap map;
  size_t bodies = 0;
  if (const int c = LearnMap(a, model, *space, fitter, up, which, map, bodies); c) return c;
  const body::BodyMeasurements m0 = body::MeasureBody(space->Positions(beta0), model.triangles, up);
  std::vector<body::ReshapeTarget> targets;
  for (const SetRequest& s : sets) {
    const double now = m0[s.measurement];
    if (s.relative && !std::isfinite(now)) {
      std::fprintf(stderr, "mocap scape reshape: error: the body's %s cannot be measured\n", body::MeasurementName(s.measurement));
      return kExitBadInput;
    }
    targets.push_back({s.measurement, s.relative ? now * (1 + s.value / 100) : s.value});
  }
  body::ReshapeOptions options;
  options.up = up;
  const body::ReshapeResult r = body::Reshape(*space, model.triangles, map, beta0, targets, options);
  if (a.json) {
    std::printf("%s\n", JsonText(ReshapeJson(r, targets)).c_str());
  } else {
    for (size_t i = 0; i < body::kMeasurementCount; ++i) {
      const auto m = static_cast<body::Measurement>(i);
      std::printf("%s: %s -> %s", body::MeasurementName(m), Shown(r.before[m]).c_str(), Shown(r.after[m]).c_str());
      for (const body::ReshapeTarget& t : targets) {
        if (t.measurement == m) std::printf(" (target %s)", FormatDouble(t.value).c_str());
      }
      std::printf("\n");
    }
    std::printf("%d Newton steps; the map learned over %zu training bodies\n", r.iterations, bodies);
  }
  if (!r.reached) {
    std::fprintf(stderr, "mocap scape reshape: error: %s; %s not written\n", r.failure.c_str(), a.out.c_str());
    return kExitFailure;
  }
  Diagnostics d;
  if (ext == ".json")
    WriteFileBytes(a.out, JsonText(Json{{"shape", r.beta}}) + "\n", d);
  else
    WriteBodyObj(a.out, model, space->Positions(r.beta), d);
  PrintDiagnostics(d);
  return ExitCodeFor(d);
}

}  // namespace

void SetupScapeViews(CLI::App* scape, int& exit_code) {
  auto render = std::make_shared<RenderArgs>();
  CLI::App* r = scape->add_subcommand("render", "Render a body's silhouette (and a shaded preview) as PNG");
  r->add_option("MODEL", render->model, "The model (.scape)")->required();
  r->add_option("--shape", render->shape, "COEFFS.json {\"shape\": [...]} (missing values 0; its placement applied)");
  r->add_option("--pose", render->pose, "A motion, retargeted onto the model's skeleton");
  r->add_option("--frame", render->frame, "The frame of --pose (default 0)")->check(CLI::NonNegativeNumber);
  r->add_option("--camera", render->camera, "CAMERA.json {\"width\", \"height\", \"P\": [3 x 4, row-major]}")->required();
  r->add_option("-o,--output", render->out, "The silhouette, IMAGE.png (0 / 255)")->required();
  r->add_option("--preview", render->preview, "A flat-shaded preview, PREVIEW.png");
  render->input.Register(*r);
  r->callback([render, &exit_code] { exit_code = RunRender(*render); });

  auto measure = std::make_shared<MeasureArgs>();
  CLI::App* m = scape->add_subcommand("measure", "Measure a body mesh: height, volume, chest, waist and hips");
  m->add_option("MESH", measure->mesh, "MESH.obj")->required();
  m->add_option("--up", measure->up, "The mesh's up axis (default +y)");
  m->add_flag("--json", measure->json, "Print JSON");
  m->callback([measure, &exit_code] { exit_code = RunMeasure(*measure); });

  auto reshape = std::make_shared<ReshapeArgs>();
  CLI::App* s = scape->add_subcommand("reshape", "Change a body's measurements, keeping the rest of its shape");
  s->add_option("MODEL", reshape->model, "The model (.scape)")->required();
  s->add_option("--mesh", reshape->mesh, "BODY.obj: a registered rest-pose mesh (the template's vertices)");
  s->add_option("--shape", reshape->shape, "COEFFS.json {\"shape\": [...]}");
  s->add_option("--shapes", reshape->shapes, "The training bodies (rest pose .obj): the map is learned over them")
      ->required();
  s->add_option("--set", reshape->sets, "NAME=VALUE, NAME=+P% or NAME=-P%; NAME height, volume, chest, waist, hips")
      ->required();
  s->add_option("-o,--output", reshape->out, "OUT.obj (the body) or OUT.json (its coefficients)")->required();
  s->add_flag("--json", reshape->json, "Print JSON");
  reshape->input.Register(*s);
  s->callback([reshape, &exit_code] { exit_code = RunReshape(*reshape); });
}

}  // namespace mocap::cli
