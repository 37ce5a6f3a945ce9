// SPDX-License-Identifier: MIT
// mocap scape synth --makehuman DIR --poses N --shapes M --seed S -o OUTDIR [--motion FILE ...]
//   The SCAPE training set from MakeHuman's CC0 assets: OUTDIR/poses/pose_NNNN.obj (one body
//   posed by DQS), OUTDIR/shapes/shape_NNNN.obj (base.obj plus convex mixes of targets/*.target,
//   rest pose) and OUTDIR/manifest.json (each pose's joint rotations, each shape's mix).
#include <algorithm>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "command.h"
#include "mocap/base/atomic_output.h"
#include "mocap/base/file_io.h"
#include "mocap/body/training_set.h"
#include "mocap/formats/makehuman.h"
#include "mocap/formats/vertex_cache.h"
#include "mocap/retarget/retarget_job.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skin/skinner.h"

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
  InputOptions input;
};

// A pose of the training set: local rotations of every joint, and where they came from.
struct SynthPose {
  std::vector<Quat> rotations;
  Json source;
};

// The frames of the motions, retargeted onto the body's skeleton (root rotation kept, root
// translation left at rest: the body stays in place). Empty with an exit code on failure.
int RetargetedFrames(const SynthArgs& args, const Skeleton& body, std::vector<std::vector<Quat>>& frames,
                     std::vector<Json>& sources) {
  for (const std::string& path : args.motions) {
    int code = kExitOk;
    auto loaded = LoadForCommand(path, args.input, code);
    if (!loaded) return code;
    Motion& source = loaded->motion;
    CoordinateSystem in_body_axes = source.skeleton.coords;
    in_body_axes.axes = body.coords.axes;
    in_body_axes.axes_origin = body.coords.axes_origin;
    ChangeCoordinates(source, in_body_axes);
    const retarget::JointMap map = retarget::BuildJointMap(source.skeleton, body, {});
    if (map.pairs.empty()) {
      std::fprintf(stderr, "mocap scape synth: error: %s: no joint maps onto the MakeHuman skeleton\n", path.c_str());
      return kExitBadInput;
    }
    const retarget::RetargetResult r = retarget::Retargeter(source.skeleton, body, map).Run(source.clip, {});
    for (int64_t f = 0; f < r.clip.frame_count; ++f) {
      std::vector<Quat> q(static_cast<size_t>(body.joint_count()));
      for (int32_t j = 0; j < body.joint_count(); ++j) q[static_cast<size_t>(j)] = r.clip.Local(f, j).rotation;
      frames.push_back(std::move(q));
      sources.push_back(Json{{"motion", fs::path(path).filename().string()}, {"frame", f}});
    }
  }
  return kExitOk;
}

// Pose i: a retargeted motion frame for even i when motions are given, else a random pose.
std::vector<SynthPose> ChoosePoses(const SynthArgs& args, const Skeleton& body, const std::vector<std::vector<Quat>>& frames,
                                   const std::vector<Json>& sources, body::TrainingRandom& random) {
  std::vector<SynthPose> poses;
  for (int64_t i = 0; i < args.poses; ++i) {
    SynthPose pose;
    if (!frames.empty() && i % 2 == 0) {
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
  return Json{{"format", "mocapkit-scape-training-set"},
              {"version", 1},
              {"seed", args.seed},
              {"generator", "mocap scape synth: poses by DQS (default.mhskel + default_weights.mhw), shapes = base.obj + "
                            "convex mixes of targets/*.target"},
              {"template", {{"vertices", body.skinned.mesh.vertex_count()},
                            {"triangles", body.skinned.mesh.triangle_count()},
                            {"unit", "dm"},
                            {"vertex_k_is_base_obj_vertex_k", prefix}}},
              {"joints", joints}};
}

int RunSynth(const SynthArgs& args) {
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
  if (const int code = RetargetedFrames(args, body.value->skeleton, frames, sources); code != kExitOk) return code;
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

void SetupScape(CLI::App& app, int& exit_code) {
  CLI::App* scape = app.add_subcommand("scape", "SCAPE body models: training sets (more to come)");
  scape->require_subcommand(1);
  auto args = std::make_shared<SynthArgs>();
  CLI::App* synth = scape->add_subcommand("synth", "Write a SCAPE training set from MakeHuman's assets");
  synth->add_option("--makehuman", args->makehuman, "MakeHuman folder: base.obj, default.mhskel, the weights, targets/")
      ->required();
  synth->add_option("--poses", args->poses, "Posed meshes of the base body (default 100)")->check(CLI::Range(0, 100000));
  synth->add_option("--shapes", args->shapes, "Bodies of other shapes in the rest pose (default 100)")
      ->check(CLI::Range(0, 100000));
  synth->add_option("--seed", args->seed, "Random seed: the same seed writes the same set (default 1)");
  synth->add_option("--motion", args->motions, "Motions whose frames, retargeted, give every other pose (repeatable)");
  synth->add_option("--max-mix", args->max_mix, "Targets mixed per shape, at most (default 3)")->check(CLI::Range(1, 1000));
  synth->add_option("-o,--output", args->out, "Output folder")->required();
  args->input.Register(*synth);
  synth->callback([args, &exit_code] { exit_code = RunSynth(*args); });
}

}  // namespace

MOCAP_REGISTER_COMMAND(80, SetupScape);

}  // namespace mocap::cli
