// SPDX-License-Identifier: MIT
// mocap scape synth --makehuman DIR --poses N --shapes M --seed S -o OUTDIR [--motion FILE ...]
// mocap scape train --poses DIR --shapes DIR [--makehuman DIR] [--procrustes] [--components K | --variance V] -o MODEL.scape
// mocap scape eval MODEL [--shape COEFFS.json] [--pose MOTION [--frames ...]] -o OUT.(obj|pc2|mdd|glb|gltf|exr)
// mocap scape fit MODEL --mesh BODY.obj [--json] [-o COEFFS.json]   (--silhouette: cmd_scape_views.cpp)
//   The SCAPE training set from MakeHuman's CC0 assets: OUTDIR/poses/pose_NNNN.obj (one body
//   posed by DQS), OUTDIR/shapes/shape_NNNN.obj (base.obj plus convex mixes of targets/*.target,
//   rest pose) and OUTDIR/manifest.json (the MakeHuman folder, each pose's joint rotations, each
//   shape's mix). train takes a pose's rotations from the manifest, else by per-part Procrustes.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <span>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "command.h"
#include "scape_cli.h"
#include "mocap/base/atomic_output.h"
#include "mocap/base/file_io.h"
#include "mocap/body/scape_body.h"
#include "mocap/body/scape_file.h"
#include "mocap/body/scape_procrustes.h"
#include "mocap/body/scape_training.h"
#include "mocap/body/training_set.h"
#include "mocap/formats/gltf.h"
#include "mocap/formats/makehuman.h"
#ifdef MOCAP_HAVE_OPENEXR
#include "mocap/formats/vat.h"
#endif
#include "mocap/formats/vertex_cache.h"
#include "mocap/formats/writer_coordinates.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skin/mesh_normals.h"
#include "mocap/skin/skinner.h"
#include "scape_views.h"

namespace mocap::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

struct SynthArgs {
  std::string makehuman, out;
  std::vector<std::string> motions;
  int64_t poses = 100, shapes = 100;
  uint64_t seed = 1;
  uint32_t max_mix = 3;
  double random_poses = 0.5;  // with motions: the fraction of poses that are random
  InputOptions input;
};

// A pose of the training set: local rotations of every joint, and where they came from.
struct SynthPose {
  std::vector<Quat> rotations;
  Json source;
};

// The frames of the motions retargeted onto the body's skeleton: each frame's local rotations
// (root rotation kept; the translations are left out, so a posed body stays in place) and where
// it came from. An exit code on failure.
int RetargetedFrames(const std::vector<std::string>& motions, const InputOptions& input, const Skeleton& body,
                     std::vector<std::vector<Quat>>& frames, std::vector<Json>& sources) {
  for (const std::string& path : motions) {
    BodyMotion motion;
    if (const int code = RetargetOntoBody("scape synth", path, input, body, motion); code != kExitOk) return code;
    for (int64_t f = 0; f < motion.clip.frame_count; ++f) {
      std::vector<Quat> q(static_cast<size_t>(body.joint_count()));
      for (int32_t j = 0; j < body.joint_count(); ++j) q[static_cast<size_t>(j)] = motion.clip.Local(f, j).rotation;
      frames.push_back(std::move(q));
      sources.push_back(Json{{"motion", fs::path(path).filename().string()}, {"frame", f}});
    }
  }
  return kExitOk;
}

// Whether pose i is random when a fraction f of the poses is: when floor((i + 1) f) steps past
// floor(i f), which spreads them evenly (f = 0.5: the odd poses).
bool IsRandomPose(int64_t i, double f) {
  return std::floor(static_cast<double>(i + 1) * f) > std::floor(static_cast<double>(i) * f);
}

// Pose i: a retargeted motion frame when motions are given and IsRandomPose says no, else a random pose.
std::vector<SynthPose> ChoosePoses(const SynthArgs& args, const Skeleton& body, const std::vector<std::vector<Quat>>& frames,
                                   const std::vector<Json>& sources, body::TrainingRandom& random) {
  std::vector<SynthPose> poses;
  for (int64_t i = 0; i < args.poses; ++i) {
    SynthPose pose;
    if (!frames.empty() && !IsRandomPose(i, args.random_poses)) {
      const size_t f = static_cast<size_t>(random.Below(frames.size()));
      pose.rotations = frames[f];
      pose.source = sources[f];
    } else {
      pose.rotations = body::RandomPose(body, random);
      pose.source = "random";
    }
    poses.push_back(std::move(pose));
  }
  return poses;
}

Json RotationsJson(const std::vector<Quat>& rotations) {
  Json out = Json::array();
  for (const Quat& q : rotations) out.push_back(Json::array({q.w(), q.x(), q.y(), q.z()}));
  return out;
}

// Poses every pose by DQS and writes poses/pose_NNNN.obj; their manifest entries in `entries`.
bool WritePoses(const SynthArgs& args, const formats::MakeHumanBody& body, const std::vector<SynthPose>& poses,
                Json& entries, Diagnostics& d) {
  skin::SkinnerOptions options;
  options.method = skin::SkinningMethod::kDualQuat;
  options.max_influences = static_cast<int>(std::clamp<uint32_t>(body.max_influences, 1, 8));
  skin::Skinner skinner;
  skin::WeightReport report;
  if (!skinner.Init(body.skinned, options, report, d)) return false;
  formats::ObjSequenceWriter writer;
  formats::ObjSequenceOptions obj;
  obj.write_normals = false;
  if (!writer.Open((fs::path(args.out) / "poses" / "pose_####.obj").string(), body.skinned.mesh, obj, d)) return false;
  const Skeleton& sk = body.skeleton;
  std::vector<Transform> local(sk.rest_local.begin(), sk.rest_local.end());
  std::vector<Mat4> model(local.size());
  std::vector<float> positions(body.skinned.mesh.positions.size());
  ProgressBar progress("posing", static_cast<int64_t>(poses.size()), 20);
  for (size_t i = 0; i < poses.size(); ++i) {
    for (size_t j = 0; j < local.size(); ++j) local[j].rotation = poses[i].rotations[j];
    local[0].translation = sk.rest_local[0].translation;
    LocalToModelJob{sk.parents, local, model}.Run();
    if (!skinner.Run(model, positions, {}) || !writer.WriteFrame(positions, {}, d)) return false;
    entries.push_back(Json{{"file", fs::path(formats::ObjSequenceFramePath("poses/pose_####.obj", static_cast<int64_t>(i))).string()},
                           {"source", poses[i].source},
                           {"rotations", RotationsJson(poses[i].rotations)}});
    progress.Update(static_cast<int64_t>(i + 1));
  }
  return true;
}

// The targets of DIR/targets, in name order.
int LoadTargets(const SynthArgs& args, size_t obj_vertices, std::vector<std::string>& names,
                std::vector<formats::MakeHumanTarget>& targets) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::path(args.makehuman) / "targets", ec)) {
    if (e.path().extension() == ".target") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    auto t = formats::ReadMakeHumanTarget(f.string(), obj_vertices, args.input.limits.max_bytes);
    PrintDiagnostics(t.diagnostics);
    if (!t.ok()) return ExitCodeFor(t.diagnostics);
    names.push_back(f.stem().string());
    targets.push_back(std::move(*t.value));
  }
  return kExitOk;
}

// Writes shapes/shape_NNNN.obj: the rest body with a convex mix of targets added.
bool WriteShapes(const SynthArgs& args, const formats::MakeHumanBody& body, const std::vector<std::string>& names,
                 const std::vector<formats::MakeHumanTarget>& targets, body::TrainingRandom& random, Json& entries,
                 Diagnostics& d) {
  formats::ObjSequenceWriter writer;
  formats::ObjSequenceOptions obj;
  obj.write_normals = false;
  if (!writer.Open((fs::path(args.out) / "shapes" / "shape_####.obj").string(), body.skinned.mesh, obj, d)) return false;
  const std::vector<float>& kept = body.skinned.mesh.positions;
  std::vector<float> full(3 * body.obj_vertex_count), positions(kept.size());
  for (int64_t i = 0; i < args.shapes; ++i) {
    std::fill(full.begin(), full.end(), 0.0f);
    for (size_t k = 0; k < body.source_vertex.size(); ++k) {
      std::copy_n(kept.begin() + static_cast<std::ptrdiff_t>(3 * k), 3, full.begin() + 3 * static_cast<std::ptrdiff_t>(body.source_vertex[k]));
    }
    const body::ShapeMix mix = body::RandomShapeMix(static_cast<uint32_t>(targets.size()), args.max_mix, random);
    Json used = Json::array();
    for (size_t t = 0; t < mix.targets.size(); ++t) {
      formats::ApplyMakeHumanTarget(targets[mix.targets[t]], mix.weights[t], full);
      used.push_back(names[mix.targets[t]]);
    }
    for (size_t k = 0; k < body.source_vertex.size(); ++k) {
      std::copy_n(full.begin() + 3 * static_cast<std::ptrdiff_t>(body.source_vertex[k]), 3, positions.begin() + static_cast<std::ptrdiff_t>(3 * k));
    }
    if (!writer.WriteFrame(positions, {}, d)) return false;
    entries.push_back(Json{{"file", formats::ObjSequenceFramePath("shapes/shape_####.obj", i)}, {"targets", used}, {"weights", mix.weights}});
  }
  return true;
}

Json ManifestHead(const SynthArgs& args, const formats::MakeHumanBody& body) {
  Json joints = Json::array();
  for (const std::string& n : body.skeleton.names) joints.push_back(n);
  bool prefix = true;  // template vertex k is base.obj vertex k
  for (size_t k = 0; k < body.source_vertex.size(); ++k) prefix = prefix && body.source_vertex[k] == k;
  std::error_code ec;
  fs::path folder = fs::absolute(args.makehuman, ec).lexically_normal();  // where train finds the template
  if (folder.filename().empty()) folder = folder.parent_path();           // a trailing slash
  return Json{{"format", "mocapkit-scape-training-set"},
              {"version", 1},
              {"seed", args.seed},
              {"makehuman", folder.string()},
              {"generator", "mocap scape synth: poses by DQS (default.mhskel + default_weights.mhw), shapes = base.obj + "
                            "convex mixes of targets/*.target"},
              {"template", {{"vertices", body.skinned.mesh.vertex_count()},
                            {"triangles", body.skinned.mesh.triangle_count()},
                            {"unit", "dm"},
                            {"vertex_k_is_base_obj_vertex_k", prefix}}},
              {"joints", joints}};
}

// The first of OUTDIR/poses and OUTDIR/shapes that already holds an .obj file (train reads every
// .obj there, so a set written over an older one would be mixed with it), or "".
std::string FolderWithMeshes(const SynthArgs& args) {
  for (const char* sub : {"poses", "shapes"}) {
    const fs::path folder = fs::path(args.out) / sub;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(folder, ec)) {
      if (e.path().extension() == ".obj") return folder.string();
    }
  }
  return {};
}

int RunSynth(const SynthArgs& args) {
  if (const std::string used = FolderWithMeshes(args); !used.empty()) {
    return UsageError("scape synth", used + " already holds .obj files; write the set to a new or empty folder");
  }
  formats::MakeHumanOptions mo;
  mo.max_bytes = args.input.limits.max_bytes;
  auto body = formats::LoadMakeHuman(formats::MakeHumanFolderPaths(args.makehuman), mo);
  PrintDiagnostics(body.diagnostics);
  if (!body.ok()) return ExitCodeFor(body.diagnostics);
  std::vector<std::string> names;
  std::vector<formats::MakeHumanTarget> targets;
  if (const int code = LoadTargets(args, body.value->obj_vertex_count, names, targets); code != kExitOk) return code;
  if (args.shapes > 0 && targets.empty()) {
    return UsageError("scape synth", "no .target files in " + (fs::path(args.makehuman) / "targets").string());
  }
  std::vector<std::vector<Quat>> frames;
  std::vector<Json> sources;
  if (const int code = RetargetedFrames(args.motions, args.input, body.value->skeleton, frames, sources); code != kExitOk) return code;
  body::TrainingRandom random(args.seed);
  const std::vector<SynthPose> poses = ChoosePoses(args, body.value->skeleton, frames, sources, random);
  std::error_code ec;
  fs::create_directories(fs::path(args.out) / "poses", ec);
  fs::create_directories(fs::path(args.out) / "shapes", ec);
  Diagnostics d;
  Json manifest = ManifestHead(args, *body.value);
  Json pose_entries = Json::array(), shape_entries = Json::array();
  const bool ok = WritePoses(args, *body.value, poses, pose_entries, d) &&
                  WriteShapes(args, *body.value, names, targets, random, shape_entries, d);
  manifest["poses"] = std::move(pose_entries);
  manifest["shapes"] = std::move(shape_entries);
  if (ok) WriteFileBytes((fs::path(args.out) / "manifest.json").string(), manifest.dump(1) + "\n", d);
  PrintDiagnostics(d);
  if (d.HasErrors()) return ExitCodeFor(d);
  std::printf("%lld poses, %lld shapes of %zu vertices written to %s\n", static_cast<long long>(args.poses),
              static_cast<long long>(args.shapes), body.value->skinned.mesh.vertex_count(), args.out.c_str());
  return kExitOk;
}

// ---- train, eval, fit -------------------------------------------------------------------------

struct TrainArgs {
  std::string makehuman, poses, shapes, out;
  std::string test_poses, test_shapes;  // held out of training: only measured
  bool procrustes = false;               // every pose's rotations by per-part Procrustes
  int components = 0;
  double variance = 0.99;
  body::ScapeTrainingOptions training;
  InputOptions input;
};

std::vector<double> ToDoubles(std::span<const float> values) { return {values.begin(), values.end()}; }

// The OBJ files of `dir`, in name order.
std::vector<fs::path> ObjFiles(const std::string& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".obj") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// A mesh of the template's vertex count as doubles; an exit code on failure.
int ReadTrainingObj(const fs::path& file, size_t vertex_count, uint64_t max_bytes, std::vector<double>& positions) {
  auto mesh = formats::ReadObj(file.string(), max_bytes);
  PrintDiagnostics(mesh.diagnostics);
  if (!mesh.ok()) return ExitCodeFor(mesh.diagnostics);
  if (mesh.value->mesh.vertex_count() != vertex_count) {
    std::fprintf(stderr, "%s:1:1: error: %zu vertices, the template has %zu\n", file.string().c_str(),
                 mesh.value->mesh.vertex_count(), vertex_count);
    return kExitBadInput;
  }
  positions = ToDoubles(mesh.value->mesh.positions);
  return kExitOk;
}

// The synth manifest beside a poses folder (DIR/../manifest.json): its path, and its contents
// when the file exists.
struct PoseManifest {
  std::string path;
  std::optional<body::SynthManifest> manifest;
};

// Reads and checks the manifest beside `poses_dir` (no file is no manifest); an exit code on failure.
int ReadManifest(const std::string& poses_dir, uint64_t max_bytes, PoseManifest& manifest) {
  manifest.path = ((fs::path(poses_dir) / "..").lexically_normal() / "manifest.json").string();
  std::error_code ec;
  if (!fs::exists(manifest.path, ec)) return kExitOk;
  Diagnostics d;
  const auto bytes = ReadFileBytes(manifest.path, max_bytes, d);
  PrintDiagnostics(d);
  if (!bytes) return kExitIo;
  auto parsed = body::ParseSynthManifest(*bytes, manifest.path);
  PrintDiagnostics(parsed.diagnostics);
  if (!parsed.ok()) return ExitCodeFor(parsed.diagnostics);
  manifest.manifest = std::move(parsed.value);
  return kExitOk;
}

// The MakeHuman folder of the template: --makehuman, else the manifest's /makehuman (relative to
// the manifest's folder); a usage error when neither gives it.
int TemplateFolder(const TrainArgs& args, const PoseManifest& manifest, std::string& folder) {
  if (!args.makehuman.empty()) {
    folder = args.makehuman;
    return kExitOk;
  }
  if (!manifest.manifest) {
    return UsageError("scape train", "no --makehuman, and no manifest beside --poses (" + manifest.path +
                                         ") to say which MakeHuman folder the template comes from");
  }
  if (!manifest.manifest->makehuman) {
    return UsageError("scape train", "no --makehuman, and " + manifest.path +
                                         " has no /makehuman (the MakeHuman folder scape synth read)");
  }
  folder = (fs::path(manifest.path).parent_path() / *manifest.manifest->makehuman).string();
  return kExitOk;
}

// The manifest pose of pose file `file` (matched by file name), or null.
const body::SynthManifestPose* ManifestEntry(const PoseManifest& manifest, const fs::path& file) {
  if (!manifest.manifest) return nullptr;
  for (const body::SynthManifestPose& p : manifest.manifest->poses) {
    if (fs::path(p.file).filename() == file.filename()) return &p;
  }
  return nullptr;
}

// The training poses: each OBJ of `dir` with its rotations from `manifest` when its entry there
// has them (and not --procrustes), else by per-part Procrustes on the model's template.
int LoadTrainingPoses(const TrainArgs& args, const std::string& dir, const PoseManifest& manifest,
                      const body::ScapeModel& model, std::vector<body::ScapeTrainingMesh>& poses) {
  const Skeleton& sk = model.skeleton;
  if (manifest.manifest) {
    const std::vector<std::string>& joints = manifest.manifest->joints;
    Diagnostics d;
    for (size_t j = 0; j <= joints.size() && !d.HasErrors(); ++j) {
      if (j == joints.size() ? j != sk.names.size() : j >= sk.names.size() || joints[j] != sk.names[j]) {
        d.Error(DiagCode::kBodyManifest, SourceLocation::Json(manifest.path, "/joints/" + std::to_string(j)),
                j == joints.size() ? "the MakeHuman skeleton has " + std::to_string(sk.names.size()) + " joints, the manifest " +
                                         std::to_string(joints.size())
                                   : "does not match joint " + std::to_string(j) + " of the MakeHuman skeleton");
      }
    }
    PrintDiagnostics(d);
    if (d.HasErrors()) return kExitBadInput;
  }
  const std::vector<fs::path> files = ObjFiles(dir);
  ProgressBar progress("reading poses", static_cast<int64_t>(files.size()), 20);
  size_t from_manifest = 0;
  for (const fs::path& file : files) {
    const body::SynthManifestPose* entry = args.procrustes ? nullptr : ManifestEntry(manifest, file);
    const bool listed = entry && !entry->rotations.empty();
    body::ScapeTrainingMesh mesh;
    if (listed) mesh.local_rotations = entry->rotations;
    if (const int c = ReadTrainingObj(file, model.vertex_count(), args.input.limits.max_bytes, mesh.positions); c) return c;
    if (!listed) mesh.local_rotations = body::EstimatePoseRotations(model, mesh.positions);
    from_manifest += listed ? 1 : 0;
    poses.push_back(std::move(mesh));
    progress.Update(static_cast<int64_t>(poses.size()));
  }
  if (poses.empty()) return UsageError("scape train", "no .obj files in " + dir);
  std::printf("pose rotations (%s): %zu from the manifest, %zu by per-part Procrustes\n", dir.c_str(), from_manifest,
              poses.size() - from_manifest);
  return kExitOk;
}

// The part of every vertex: that of the first triangle using it.
std::vector<uint32_t> VertexParts(const body::ScapeModel& model) {
  std::vector<uint32_t> parts(model.vertex_count(), UINT32_MAX);
  for (size_t k = 0; k < model.triangle_count(); ++k) {
    for (int c = 0; c < 3; ++c) {
      uint32_t& p = parts[model.triangles[3 * k + static_cast<size_t>(c)]];
      if (p == UINT32_MAX) p = model.triangle_parts[k];
    }
  }
  return parts;
}

// Mean and max vertex error of `trained`'s pose model over posed meshes of the template body
// (translation-free, scape_training.h); S = I, since those meshes have the template's shape, not
// the shape basis' mean. `part_means`, when given, gets the mean error of each part's vertices
// (VertexParts).
body::VertexError PoseResidual(const body::ScapeModel& trained, const std::vector<body::ScapeTrainingMesh>& poses,
                               std::vector<double>* part_means = nullptr) {
  body::VertexError total;
  body::ScapeModel model = trained;
  model.shape = body::IdentityShapeBasis(model.triangle_count());
  std::string error;
  auto solver = body::ScapeSolver::Factor(model, &error);
  if (!solver) return total;
  auto scape = body::ScapeBody::Bind(model, *solver, {}, &error);
  body::ScapeSolver::Scratch scratch;
  std::vector<double> y(model.template_positions.size());
  const std::vector<uint32_t> vertex_parts = VertexParts(model);
  std::vector<double> sums(model.parts.size(), 0.0), counts(model.parts.size(), 0.0);
  for (const body::ScapeTrainingMesh& p : poses) {
    scape->Evaluate({p.local_rotations, {}}, y, scratch);
    const std::vector<double> d = body::TranslationFreeVertexDistances(y, p.positions);
    double mean = 0;
    for (size_t v = 0; v < d.size(); ++v) {
      mean += d[v] / static_cast<double>(d.size());
      total.max = std::max(total.max, d[v]);
      sums[vertex_parts[v]] += d[v];
      counts[vertex_parts[v]] += 1;
    }
    total.mean += mean / static_cast<double>(poses.size());
  }
  if (part_means) {
    part_means->resize(sums.size());
    for (size_t i = 0; i < sums.size(); ++i) (*part_means)[i] = sums[i] / std::max(counts[i], 1.0);
  }
  return total;
}

// Mean and max error of fitting each body with the model's shape basis.
body::VertexError ShapeResidual(const body::ScapeModel& model, const std::vector<std::vector<double>>& bodies) {
  body::VertexError total;
  auto solver = body::ScapeSolver::Factor(model);
  if (!solver) return total;
  std::vector<Quat> rest;
  for (const Transform& t : model.skeleton.rest_local) rest.push_back(t.rotation);
  std::vector<double> y;
  const body::ScapeShapeFitter fitter(model);
  for (const std::vector<double>& b : bodies) {
    body::EvaluateScape(model, *solver, rest, fitter.Coefficients(b), y);
    const body::VertexError e = body::TranslationFreeVertexError(y, b);
    total.mean += e.mean / static_cast<double>(bodies.size());
    total.max = std::max(total.max, e.max);
  }
  return total;
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// The template with merged parts: base.obj's body, the skeleton, dominant-joint parts merged.
int TemplateModel(const TrainArgs& args, const std::string& folder, body::ScapeModel& model) {
  formats::MakeHumanOptions mo;
  mo.max_bytes = args.input.limits.max_bytes;
  mo.compute_normals = false;
  auto mh = formats::LoadMakeHuman(formats::MakeHumanFolderPaths(folder), mo);
  PrintDiagnostics(mh.diagnostics);
  if (!mh.ok()) return ExitCodeFor(mh.diagnostics);
  auto rigid = body::RigidScapeModel(mh.value->skeleton, mh.value->skinned);
  PrintDiagnostics(rigid.diagnostics);
  if (!rigid.ok()) return ExitCodeFor(rigid.diagnostics);
  model = std::move(*rigid.value);
  if (const std::string e = body::MergeScapeParts(model, body::MakeHumanPartJoints(model.skeleton)); !e.empty()) {
    std::fprintf(stderr, "mocap scape train: error: %s\n", e.c_str());
    return kExitBadInput;
  }
  return kExitOk;
}

int LoadBodies(const TrainArgs& args, const std::string& dir, size_t vertex_count, std::vector<std::vector<double>>& bodies) {
  const std::vector<fs::path> files = ObjFiles(dir);
  ProgressBar progress("reading bodies", static_cast<int64_t>(files.size()), 20);
  for (const fs::path& f : files) {
    bodies.emplace_back();
    if (const int c = ReadTrainingObj(f, vertex_count, args.input.limits.max_bytes, bodies.back()); c) return c;
    progress.Update(static_cast<int64_t>(bodies.size()));
  }
  if (bodies.empty()) return UsageError("scape train", "no .obj files in " + dir);
  return kExitOk;
}

// The mean vertex error of each part, rigid and learned, largest learned error first.
void PrintPartErrors(const body::ScapeModel& model, const std::vector<double>& rigid, const std::vector<double>& learned) {
  std::vector<size_t> order(model.parts.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return learned[a] > learned[b]; });
  std::printf("held-out poses by part (mean, rigid / learned):");
  for (size_t i : order) std::printf(" %s %.3g/%.3g", model.parts[i].name.c_str(), rigid[i], learned[i]);
  std::printf("\n");
}

// Residuals on --test-poses / --test-shapes, held out of training (rigid: `rigid`, the model before training).
int PrintHeldOut(const TrainArgs& args, const body::ScapeModel& rigid, const body::ScapeModel& model) {
  if (!args.test_poses.empty()) {
    PoseManifest manifest;
    if (const int c = ReadManifest(args.test_poses, args.input.limits.max_bytes, manifest); c) return c;
    std::vector<body::ScapeTrainingMesh> poses;
    if (const int c = LoadTrainingPoses(args, args.test_poses, manifest, model, poses); c) return c;
    std::vector<double> rigid_parts, learned_parts;
    const body::VertexError r = PoseResidual(rigid, poses, &rigid_parts), l = PoseResidual(model, poses, &learned_parts);
    std::printf("held-out poses (%zu): rigid parts mean %.4g max %.4g, learned mean %.4g max %.4g\n", poses.size(), r.mean,
                r.max, l.mean, l.max);
    PrintPartErrors(model, rigid_parts, learned_parts);
  }
  if (!args.test_shapes.empty()) {
    std::vector<std::vector<double>> bodies;
    if (const int c = LoadBodies(args, args.test_shapes, model.vertex_count(), bodies); c) return c;
    const body::VertexError e = ShapeResidual(model, bodies);
    std::printf("held-out shapes (%zu): fit mean %.4g max %.4g\n", bodies.size(), e.mean, e.max);
  }
  return kExitOk;
}

int RunTrain(const TrainArgs& args) {
  PoseManifest manifest;
  if (const int code = ReadManifest(args.poses, args.input.limits.max_bytes, manifest); code != kExitOk) return code;
  std::string folder;
  if (const int code = TemplateFolder(args, manifest, folder); code != kExitOk) return code;
  body::ScapeModel model;
  if (const int code = TemplateModel(args, folder, model); code != kExitOk) return code;
  std::vector<body::ScapeTrainingMesh> poses;
  if (const int code = LoadTrainingPoses(args, args.poses, manifest, model, poses); code != kExitOk) return code;
  std::vector<std::vector<double>> bodies;
  if (const int code = LoadBodies(args, args.shapes, model.vertex_count(), bodies); code != kExitOk) return code;
  const body::ScapeModel rigid_model = model;
  std::printf("template: %zu vertices, %zu triangles, %zu parts\n", model.vertex_count(), model.triangle_count(),
              model.parts.size());
  const body::VertexError rigid = PoseResidual(model, poses);
  auto start = std::chrono::steady_clock::now();
  if (const std::string e = body::LearnPoseModel(model, poses, args.training); !e.empty()) {
    std::fprintf(stderr, "mocap scape train: error: %s\n", e.c_str());
    return kExitBadInput;
  }
  const double pose_seconds = Seconds(start);
  const body::VertexError learned = PoseResidual(model, poses);
  std::printf("pose model: %zu poses in %.2f s; training residual: rigid parts mean %.4g max %.4g, learned mean %.4g max %.4g\n",
              poses.size(), pose_seconds, rigid.mean, rigid.max, learned.mean, learned.max);
  start = std::chrono::steady_clock::now();
  body::ShapeTrainingReport report;
  if (const std::string e = body::LearnShapeModel(model, bodies, args.components, args.variance, &report, args.training); !e.empty()) {
    std::fprintf(stderr, "mocap scape train: error: %s\n", e.c_str());
    return kExitBadInput;
  }
  std::printf("shape model: %zu bodies in %.2f s, %zu components; explained variance:", bodies.size(), Seconds(start),
              model.shape.component_count());
  for (size_t k = 0; k < report.explained_variance.size(); ++k) std::printf(" %zu:%.4f", k + 1, report.explained_variance[k]);
  const body::VertexError fit = ShapeResidual(model, bodies);
  std::printf("\nshape fit residual: mean %.4g max %.4g\n", fit.mean, fit.max);
  if (const int c = PrintHeldOut(args, rigid_model, model); c) return c;
  Diagnostics d;
  body::WriteScapeModel(model, args.out, d);
  PrintDiagnostics(d);
  return ExitCodeFor(d);
}

struct EvalArgs {
  std::string model, shape, pose, frames, out;
  bool vat_half = false, vat_offsets = false, vat_normals = false;  // .exr
  InputOptions input;
};

// A pose to evaluate: local rotations and translations of every joint.
struct EvalPose {
  std::vector<Quat> rotations;
  std::vector<Vec3> translations;
};

EvalPose RestPose(const Skeleton& sk) {
  EvalPose rest;
  for (const Transform& t : sk.rest_local) {
    rest.rotations.push_back(t.rotation);
    rest.translations.push_back(t.translation);
  }
  return rest;
}

// The poses to evaluate: the rest pose, or the selected frames of --pose retargeted onto the model
// (its root translation moves the body). `times`: each pose's time in the motion (seconds; the
// rest pose: 0); `first_frame`: the number of the first; `frame_time`: the motion's seconds per
// frame (the rest pose: 0).
int EvalPoses(const EvalArgs& args, const body::ScapeModel& model, std::vector<EvalPose>& poses,
              std::vector<double>& times, int64_t& first_frame, double& frame_time) {
  const Skeleton& sk = model.skeleton;
  if (args.pose.empty()) {
    times.push_back(0.0);
    frame_time = 0;
    poses.push_back(RestPose(sk));
    return kExitOk;
  }
  BodyMotion motion;
  if (const int c = RetargetOntoBody("scape eval", args.pose, args.input, sk, motion); c) return c;
  frame_time = motion.clip.frame_time_s;
  std::string error;
  const auto selection = ParseFrameSelection(args.frames.empty() ? "all" : args.frames, motion.clip.frame_count, error);
  if (!selection) return UsageError("scape eval", "--frames: " + error);
  first_frame = selection->frames.empty() ? 0 : selection->frames.front();
  for (int64_t f : selection->frames) {
    EvalPose& pose = poses.emplace_back();
    for (int32_t j = 0; j < sk.joint_count(); ++j) {
      pose.rotations.push_back(motion.clip.Local(f, j).rotation);
      pose.translations.push_back(motion.clip.Local(f, j).translation);
    }
    times.push_back(static_cast<double>(f) * frame_time);
  }
  return kExitOk;
}

// One evaluated frame (#V x 3 floats) as a mesh: the model's triangles and area-weighted normals.
skin::Mesh FrameMesh(const body::ScapeModel& model, const std::vector<float>& positions) {
  skin::Mesh mesh;
  mesh.positions = positions;
  mesh.triangles = model.triangles;
  skin::ComputeVertexNormals(mesh);
  return mesh;
}

// The frames as a glTF mesh sequence (one mesh per frame, see formats::WriteGltfMeshSequence):
// positions from the model's coordinates into glTF's metres, +y up, normals computed per frame
// and turned with them.
bool WriteGltfFrames(const EvalArgs& args, const body::ScapeModel& model, const std::vector<std::vector<float>>& frames,
                     std::span<const double> times, Diagnostics& d) {
  const CoordinateSystem gltf = CoordinateSystem::Gltf();
  formats::WarnUnknownUnit(model.skeleton.coords, gltf, "glTF", args.out, d);
  const CoordinateChange change = ChangeBetween(model.skeleton.coords, gltf);
  formats::GltfMeshSequence sequence;
  sequence.name = fs::path(args.out).stem().string();
  sequence.vertex_count = static_cast<uint32_t>(model.vertex_count());
  sequence.times_s.assign(times.begin(), times.end());
  for (const auto& f : frames) {
    skin::Mesh mesh = FrameMesh(model, f);
    skin::ChangeCoordinates(mesh, change);
    sequence.positions.insert(sequence.positions.end(), mesh.positions.begin(), mesh.positions.end());
    sequence.normals.insert(sequence.normals.end(), mesh.normals.begin(), mesh.normals.end());
    if (sequence.triangles.empty()) sequence.triangles = std::move(mesh.triangles);  // a mirror reverses the winding
  }
  formats::GltfWriteOptions options;
  options.binary = fs::path(args.out).extension() == ".glb";
  options.source_file = args.model;
  options.options_text = "mocap scape eval" + (args.shape.empty() ? "" : " --shape " + fs::path(args.shape).filename().string()) +
                         (args.pose.empty() ? "" : " --pose " + fs::path(args.pose).filename().string()) +
                         (args.frames.empty() ? "" : " --frames " + args.frames);
  d.Append(formats::WriteGltfMeshSequence(args.out, sequence, options));
  return !d.HasErrors();
}

#ifdef MOCAP_HAVE_OPENEXR
// The frames as a vertex animation texture in the model's coordinates; with --vat-offsets, as
// offsets from `rest` (the body of the shape in the rest pose), with --vat-normals also the
// normals texture (normals computed per frame).
bool WriteVatFrames(const EvalArgs& args, const body::ScapeModel& model, const std::vector<std::vector<float>>& frames,
                    std::span<const double> times, double frame_time, std::span<const float> rest, Diagnostics& d) {
  formats::VertexCache cache;
  cache.vertex_count = static_cast<uint32_t>(model.vertex_count());
  cache.times_s.assign(times.begin(), times.end());
  for (const auto& f : frames) {
    cache.positions.insert(cache.positions.end(), f.begin(), f.end());
    if (!args.vat_normals) continue;
    const skin::Mesh mesh = FrameMesh(model, f);
    cache.normals.insert(cache.normals.end(), mesh.normals.begin(), mesh.normals.end());
  }
  formats::VatOptions options;
  options.half = args.vat_half;
  options.offsets_from_rest = args.vat_offsets;
  options.write_normals = args.vat_normals;
  if (frame_time > 0) options.fps = 1.0 / frame_time;
  d.Append(formats::WriteVat(args.out, cache, rest, options));
  return !d.HasErrors();
}
#endif

// The body's vertex positions (#V x 3 floats) in each pose.
std::vector<std::vector<float>> EvaluateBodies(const body::ScapeBody& scape, const body::ScapeModel& model,
                                               const std::vector<EvalPose>& poses) {
  std::vector<body::ScapePose> frames;
  for (const EvalPose& p : poses) frames.push_back({p.rotations, p.translations});
  const size_t n = model.template_positions.size();
  std::vector<double> y(n * frames.size());
  scape.EvaluateFrames(frames, y, 0);
  std::vector<std::vector<float>> out(poses.size());
  for (size_t f = 0; f < poses.size(); ++f) {
    out[f].assign(y.begin() + static_cast<std::ptrdiff_t>(f * n), y.begin() + static_cast<std::ptrdiff_t>((f + 1) * n));
  }
  return out;
}

// The -o extensions eval writes.
bool IsEvalOutput(const std::string& ext) {
  return ext == ".obj" || ext == ".pc2" || ext == ".mdd" || ext == ".glb" || ext == ".gltf" || ext == ".exr";
}

int RunEval(const EvalArgs& args) {
  const std::string ext = fs::path(args.out).extension().string();
  if (!IsEvalOutput(ext))
    return UsageError("scape eval", "-o " + args.out + ": the output must be .obj, .pc2, .mdd, .glb, .gltf or .exr");
#ifndef MOCAP_HAVE_OPENEXR
  if (ext == ".exr") return UsageError("scape eval", "-o: this build has no OpenEXR (MOCAP_WITH_OPENEXR=OFF)");
#endif
  if ((args.vat_half || args.vat_offsets || args.vat_normals) && ext != ".exr")
    return UsageError("scape eval", "--vat-half, --vat-offsets and --vat-normals apply to .exr output only");
  body::ScapeModel model;
  std::optional<body::ScapeSolver> solver;
  if (const int c = LoadScapeForCommand(args.model, args.input, model, solver); c) return c;
  std::vector<double> beta;
  if (!args.shape.empty()) {
    if (const int c = ReadScapeShape(args.shape, model, args.input.limits.max_bytes, beta); c) return c;
  }
  std::vector<EvalPose> poses;
  std::vector<double> times;
  int64_t first_frame = 0;
  double frame_time = 0;
  if (const int c = EvalPoses(args, model, poses, times, first_frame, frame_time); c) return c;
  std::string error;
  auto scape = body::ScapeBody::Bind(model, *solver, beta, &error);
  if (!scape) {
    std::fprintf(stderr, "mocap scape eval: error: %s\n", error.c_str());
    return kExitBadInput;
  }
  // --vat-offsets: the offsets are from the body in the rest pose, evaluated after the frames.
  std::vector<EvalPose> bodies = poses;
  if (args.vat_offsets) bodies.push_back(RestPose(model.skeleton));
  std::vector<std::vector<float>> out = EvaluateBodies(*scape, model, bodies);
  const std::vector<float> rest = args.vat_offsets ? std::move(out.back()) : std::vector<float>();
  out.resize(poses.size());
  Diagnostics d;
  if (ext == ".glb" || ext == ".gltf") {
    WriteGltfFrames(args, model, out, times, d);
#ifdef MOCAP_HAVE_OPENEXR
  } else if (ext == ".exr") {
    WriteVatFrames(args, model, out, times, frame_time, rest, d);
#endif
  } else {
    skin::Mesh topology;
    topology.name = fs::path(args.out).stem().string();
    topology.positions = out.front();
    topology.triangles = model.triangles;
    formats::WriteVertexFrames(args.out, topology, out, times, static_cast<float>(first_frame), d);
  }
  PrintDiagnostics(d);
  if (d.HasErrors()) return ExitCodeFor(d);
  std::printf("%zu frames of %zu vertices written to %s\n", out.size(), model.vertex_count(), args.out.c_str());
  return kExitOk;
}

struct FitArgs {
  std::string model, mesh, out;
  bool json = false;
  InputOptions input;
};

int RunFit(const FitArgs& args) {
  body::ScapeModel model;
  std::optional<body::ScapeSolver> solver;
  if (const int c = LoadScapeForCommand(args.model, args.input, model, solver); c) return c;
  std::vector<double> target;
  if (const int c = ReadTrainingObj(args.mesh, model.vertex_count(), args.input.limits.max_bytes, target); c) return c;
  const std::vector<double> beta = body::FitShapeCoefficients(model, target);
  std::vector<Quat> rest;
  for (const Transform& t : model.skeleton.rest_local) rest.push_back(t.rotation);
  std::vector<double> y;
  body::EvaluateScape(model, *solver, rest, beta, y);
  const body::VertexError e = body::TranslationFreeVertexError(y, target);
  Json result{{"shape", beta}, {"mean_error", e.mean}, {"max_error", e.max}};
  if (args.json) {
    std::printf("%s\n", JsonText(result).c_str());
  } else {
    std::printf("shape:");
    for (double b : beta) std::printf(" %s", FormatDouble(b).c_str());
    std::printf("\nmean_error: %s\nmax_error: %s\n", FormatDouble(e.mean).c_str(), FormatDouble(e.max).c_str());
  }
  if (args.out.empty()) return kExitOk;
  Diagnostics d;
  WriteFileBytes(args.out, JsonText(Json{{"shape", beta}}) + "\n", d);
  PrintDiagnostics(d);
  return ExitCodeFor(d);
}

void SetupModelCommands(CLI::App* scape, int& exit_code) {
  auto train = std::make_shared<TrainArgs>();
  CLI::App* t = scape->add_subcommand("train", "Learn a SCAPE model (.scape) from a training set");
  t->add_option("--makehuman", train->makehuman,
                "MakeHuman folder of the template (default: the one ../manifest.json of --poses records)");
  t->add_option("--poses", train->poses,
                "Posed meshes of one body; rotations from ../manifest.json, else by per-part Procrustes")
      ->required();
  t->add_flag("--procrustes", train->procrustes, "Rotations of every pose by per-part Procrustes, not the manifest");
  t->add_option("--shapes", train->shapes, "Bodies in the rest pose")->required();
  auto* k = t->add_option("--components", train->components, "Shape components to keep")->check(CLI::Range(1, 100000));
  t->add_option("--variance", train->variance, "Explained variance to keep (default 0.99)")
      ->check(CLI::Range(1e-9, 1.0))
      ->excludes(k);
  t->add_option("--ridge", train->training.ridge, "Ridge of the pose regression, times the pose count (default 0.001)")
      ->check(CLI::Range(0.0, 1e6));
  t->add_option("--test-poses", train->test_poses, "Posed meshes held out of training: residuals printed");
  t->add_option("--test-shapes", train->test_shapes, "Bodies held out of training: fit residuals printed");
  t->add_option("-o,--output", train->out, "The model (.scape)")->required();
  train->input.Register(*t);
  t->callback([train, &exit_code] { exit_code = RunTrain(*train); });
  auto eval = std::make_shared<EvalArgs>();
  CLI::App* e = scape->add_subcommand("eval", "Evaluate a SCAPE model: a shape in the rest pose or a motion");
  e->add_option("MODEL", eval->model, "The model (.scape)")->required();
  e->add_option("--shape", eval->shape, "COEFFS.json {\"shape\": [...]} (missing values 0)");
  e->add_option("--pose", eval->pose, "A motion, retargeted onto the model's skeleton");
  e->add_option("--frames", eval->frames, "Frames of --pose: A:B, i,j,k or all (default all)");
  e->add_option("-o,--output", eval->out,
                 "OUT.obj, .pc2, .mdd, .glb/.gltf (a mesh per frame, metres) or .exr (VAT + .json sidecar)")
      ->required();
  e->add_flag("--vat-half", eval->vat_half, "EXR: half-float texels (default float, exact)");
  e->add_flag("--vat-offsets", eval->vat_offsets, "EXR: store offsets from the body of the shape in the rest pose");
  e->add_flag("--vat-normals", eval->vat_normals, "EXR: also write <stem>_normals.exr");
  eval->input.Register(*e);
  e->callback([eval, &exit_code] { exit_code = RunEval(*eval); });
  auto fit = std::make_shared<FitArgs>();
  CLI::App* f = scape->add_subcommand("fit", "Shape coefficients of a registered rest-pose mesh or of silhouettes");
  f->add_option("MODEL", fit->model, "The model (.scape)")->required();
  f->add_option("--mesh", fit->mesh, "BODY.obj with the template's vertices");
  const std::shared_ptr<SilhouetteFitCli> views = AddSilhouetteFitOptions(*f);
  f->add_flag("--json", fit->json, "Print JSON");
  f->add_option("-o,--output", fit->out, "COEFFS.json");
  fit->input.Register(*f);
  f->callback([fit, views, &exit_code] {
    if (fit->mesh.empty() == views->views.empty())
      exit_code = UsageError("scape fit", "give one of --mesh BODY.obj and --silhouette CAMERA.json IMAGE.png");
    else
      exit_code = fit->mesh.empty() ? RunSilhouetteFit(fit->model, fit->json, fit->out, fit->input, *views) : RunFit(*fit);
  });
}

void SetupScape(CLI::App& app, int& exit_code) {
  CLI::App* scape = app.add_subcommand("scape", "SCAPE body models: training sets, training, evaluation, fitting to meshes and silhouettes, rendering, measuring, reshaping");
  scape->require_subcommand(1);
  auto args = std::make_shared<SynthArgs>();
  CLI::App* synth = scape->add_subcommand("synth", "Write a SCAPE training set from MakeHuman's assets");
  synth->add_option("--makehuman", args->makehuman, "MakeHuman folder: base.obj, default.mhskel, the weights, targets/")
      ->required();
  synth->add_option("--poses", args->poses, "Posed meshes of the base body (default 100)")->check(CLI::Range(0, 100000));
  synth->add_option("--shapes", args->shapes, "Bodies of other shapes in the rest pose (default 100)")
      ->check(CLI::Range(0, 100000));
  synth->add_option("--seed", args->seed, "Random seed: the same seed writes the same set (default 1)");
  synth->add_option("--motion", args->motions, "Motions whose frames, retargeted, give the poses that are not random (repeatable)");
  synth->add_option("--random-poses", args->random_poses,
                    "With --motion: the fraction of poses that are random, spread evenly (default 0.5: every other one)")
      ->check(CLI::Range(0.0, 1.0));
  synth->add_option("--max-mix", args->max_mix, "Targets mixed per shape, at most (default 3)")->check(CLI::Range(1, 1000));
  synth->add_option("-o,--output", args->out, "Output folder")->required();
  args->input.Register(*synth);
  synth->callback([args, &exit_code] { exit_code = RunSynth(*args); });
  SetupModelCommands(scape, exit_code);
  SetupScapeViews(scape, exit_code);
}

}  // namespace

MOCAP_REGISTER_COMMAND(80, SetupScape);

}  // namespace mocap::cli
