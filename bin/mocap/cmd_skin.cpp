// SPDX-License-Identifier: MIT
// mocap skin MOTION [--mesh MESH | --scape MODEL [--shape COEFFS.json]] -o OUT [--method rigid|lbs|dqs|blend]
//           [--fps F | --times t,...]
// Drives a mesh's skeleton with a motion (joints matched by name, by the retarget library's
// MotionDriver) and writes the skinned vertices per frame: .pc2, .mdd, .obj (a sequence, see
// --help), .exr (vertex animation texture + JSON sidecar) or .glb/.gltf/.fbx (skin + animation).
// MESH: a MakeHuman folder (base.obj + default.mhskel + default_weights.mhw) or its .mhskel, an
// OBJ (automatic weights on the motion's skeleton at rest), a skinned glTF, or an FBX/Collada
// file with a skinned mesh (through Assimp; vertices as Assimp delivers them after joining
// identical vertices). Without --mesh the motion must be a skinned glTF (its own meshes and
// animation). MODEL: a SCAPE body (mocap scape train); the motion is retargeted onto its
// skeleton and each frame is the model's least-squares body, so its glTF is a mesh sequence.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli_common.h"
#include "command.h"
#include "mocap/base/sha256.h"
#include "mocap/body/scape_body.h"
#include "scape_cli.h"
#include "mocap/formats/fbx.h"
#include "mocap/formats/gltf.h"
#ifdef MOCAP_HAVE_OPENEXR
#include "mocap/formats/vat.h"
#endif
#include "mocap/formats/vertex_cache.h"
#include "mocap/frontend/mesh_rig.h"
#include "mocap/retarget/motion_driver.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skeleton/resample.h"
#include "mocap/skin/mesh_normals.h"
#include "mocap/skin/skinner.h"

namespace mocap::cli {
namespace {

struct SkinArgs {
  std::string motion;
  std::string mesh;
  std::string scape;  // --scape MODEL.scape instead of --mesh
  std::string shape;  // --shape COEFFS.json (with --scape)
  std::string out;
  std::string method = "lbs";
  std::string fps_text;
  std::string times_text;
  double blend_amount = 0.5;
  int influences = 8;
  std::string auto_weights = "smooth";
  int auto_influences = 4;
  int threads = 0;  // all cores
  std::string precision = "auto";
  bool include_helpers = false;
  bool vat_half = false;
  bool vat_offsets = false;
  bool vat_normals = false;
  uint32_t vat_width = 4096;
  bool no_rest_mesh = false;  // .pc2/.mdd/.exr: leave out <stem>_rest.obj
  OutputBudget budget;  // --max-output-bytes
  InputOptions input;
  OutputCoordinateOptions output;  // unit and axes of the written vertices (default: the mesh's)
};

// A SCAPE body (--scape) and the motion retargeted onto its skeleton. Held by pointer: the body
// refers to the solver, which must stay where it is.
struct ScapeRig {
  body::ScapeModel model;
  std::optional<body::ScapeSolver> solver;
  std::optional<body::ScapeBody> body;
};

// A skeleton and the meshes bound to it, in output vertex order (frontend::MeshRig), and what
// drives it when it is not a motion through MotionDriver.
struct Rig : frontend::MeshRig {
  // Skinned glTF driven by its own animation: evaluated exactly at each time through the
  // glTF sampler (not through the uniformly resampled clip).
  std::optional<frontend::GltfOwnAnimation> gltf;
  // --scape: the body; `meshes` then holds its rest mesh (in that shape), without a binding.
  std::unique_ptr<ScapeRig> scape;
};

frontend::MeshRigOptions RigOptions(const SkinArgs& args) {
  frontend::MeshRigOptions options;
  options.strict = args.input.strict;
  options.limits = args.input.limits;
  options.include_helpers = args.include_helpers;
  options.auto_weights = args.auto_weights;
  options.auto_influences = args.auto_influences;
  options.threads = args.threads;
  return options;
}

int Fail(const std::string& message, int code) {
  std::fprintf(stderr, "mocap skin: error: %s\n", message.c_str());
  return code;
}

// MOTION's own skinned glTF: the rig and its animation (--animation) as the motion.
int LoadOwnGltfRig(const SkinArgs& args, Rig& rig, std::optional<Motion>& motion) {
  mocap::Diagnostics diagnostics;
  std::string error;
  rig.gltf.emplace();
  const int rc = frontend::LoadGltfRig(args.motion, RigOptions(args), rig, &*rig.gltf, args.input.animation, diagnostics, error);
  PrintDiagnostics(diagnostics);
  if (rc != kExitOk) return error.empty() ? rc : Fail(error, rc);
  motion = rig.gltf->motion;
  return kExitOk;
}

// --mesh MESH (see frontend::LoadMeshRig) for `motion`.
int LoadRig(const SkinArgs& args, const Motion& motion, Rig& rig) {
  mocap::Diagnostics diagnostics;
  std::string error;
  const int rc = frontend::LoadMeshRig(args.mesh, RigOptions(args), &motion.skeleton, rig, diagnostics, error);
  PrintDiagnostics(diagnostics);
  if (rc != kExitOk && !error.empty()) return Fail("--mesh: " + error, rc);
  return rc;
}

// Sample times: --times list, --fps over the clip's duration, else the clip's frames.
bool SampleTimes(const SkinArgs& args, const Clip& clip, std::vector<double>& times, double& fps, bool& uniform,
                 std::string& error) {
  uniform = true;
  if (!args.times_text.empty()) {
    std::stringstream ss(args.times_text);
    std::string item;
    while (std::getline(ss, item, ',')) {
      char* end = nullptr;
      const double t = std::strtod(item.c_str(), &end);
      if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(t)) {
        error = "--times: bad time '" + item + "'";
        return false;
      }
      times.push_back(t);
    }
    uniform = false;
    fps = clip.rate.fps() > 0 ? clip.rate.fps() : 30.0;
    return !times.empty();
  }
  if (!args.fps_text.empty()) {
    const auto rate = ParseFrameRate(args.fps_text);
    if (!rate) {
      error = "--fps: bad frame rate '" + args.fps_text + "'";
      return false;
    }
    fps = rate->fps();
    if (std::floor(clip.duration_s() * fps + 1e-9) + 1 > 10'000'000) {
      error = "--fps: too many frames";
      return false;
    }
    times = frontend::SkinSampleTimes(clip, fps);
    return true;
  }
  fps = clip.frame_time_s > 0 ? 1.0 / clip.frame_time_s : 30.0;
  times = frontend::SkinSampleTimes(clip, 0.0);
  return true;
}

// Local transforms from model transforms (rotation + translation; rest scale kept).
void ModelToLocal(const Skeleton& s, const std::vector<Mat4>& model, int64_t frame, Clip& clip) {
  for (int32_t j = 0; j < s.joint_count(); ++j) {
    const int32_t p = s.parents[static_cast<size_t>(j)];
    const Mat4 local = p < 0 ? model[static_cast<size_t>(j)] : Mat4(model[static_cast<size_t>(p)].inverse() * model[static_cast<size_t>(j)]);
    Mat3 r, st;
    skin::PolarDecompose(local.topLeftCorner<3, 3>(), r, st);
    const size_t i = clip.index(frame, j);
    clip.rotations[i] = Quat(r).normalized();
    clip.translation_key(frame, j) = local.topRightCorner<3, 1>();
  }
}

// Checks the options that need no file: kExitOk, else the usage error's exit code.
int CheckSkinArgs(const SkinArgs& args, const std::string& out_ext) {
  if (!skin::ParseSkinningMethod(args.method)) return UsageError("skin", "--method must be rigid, lbs, dqs or blend");
  if (args.influences < 1 || args.influences > 8) return UsageError("skin", "--influences must be in 1..8");
  if (args.auto_weights != "rigid" && args.auto_weights != "smooth") return UsageError("skin", "--auto-weights must be rigid or smooth");
  if (!skin::ParseSkinPrecision(args.precision)) return UsageError("skin", "--precision must be auto, float or double");
  if (!args.fps_text.empty() && !args.times_text.empty()) return UsageError("skin", "--fps and --times exclude each other");
  if (!args.scape.empty() && !args.mesh.empty()) return UsageError("skin", "--scape and --mesh exclude each other");
  if (!args.shape.empty() && args.scape.empty()) return UsageError("skin", "--shape needs --scape");
  if (!args.scape.empty() && out_ext == ".fbx") {
    return UsageError("skin", "-o: a SCAPE body deforms per frame and this FBX writer has no vertex caches: write .glb, "
                              ".gltf, .pc2, .mdd, .obj or .exr");
  }
  if (out_ext != ".pc2" && out_ext != ".mdd" && out_ext != ".obj" && out_ext != ".exr" && out_ext != ".glb" &&
      out_ext != ".gltf" && out_ext != ".fbx") {
    return UsageError("skin", "-o: output must end in .pc2, .mdd, .obj, .exr, .glb, .gltf or .fbx");
#ifndef MOCAP_HAVE_OPENEXR
  if (out_ext == ".exr") return UsageError("skin", "-o: this build has no OpenEXR (MOCAP_WITH_OPENEXR=OFF)");
#endif
  }
  return kExitOk;
}

// --scape: the model in shape --shape, its rest mesh as the rig's mesh, and MOTION retargeted
// onto its skeleton (so `motion` is on the rig's skeleton, in its units and axes).
int LoadScapeRig(const SkinArgs& args, Rig& rig, std::optional<Motion>& motion) {
  rig.scape = std::make_unique<ScapeRig>();
  ScapeRig& scape = *rig.scape;
  if (const int rc = LoadScapeForCommand(args.scape, args.input, scape.model, scape.solver); rc != kExitOk) return rc;
  std::vector<double> beta;
  if (!args.shape.empty()) {
    if (const int rc = ReadScapeShape(args.shape, scape.model, args.input.limits.max_bytes, beta); rc != kExitOk) return rc;
  }
  std::string error;
  scape.body = body::ScapeBody::Bind(scape.model, *scape.solver, beta, &error);
  if (!scape.body) return Fail(args.scape + ": " + error, kExitBadInput);
  BodyMotion retargeted;
  if (const int rc = RetargetOntoBody("skin", args.motion, args.input, scape.model.skeleton, retargeted); rc != kExitOk)
    return rc;
  rig.skeleton = scape.model.skeleton;
  motion = Motion{rig.skeleton, std::move(retargeted.clip)};
  skin::SkinnedMesh rest;
  std::vector<Quat> rotations;
  for (const Transform& t : rig.skeleton.rest_local) rotations.push_back(t.rotation);
  std::vector<double> y;
  if (!body::EvaluateScape(scape.model, *scape.solver, rotations, beta, y, &error)) return Fail(error, kExitBadInput);
  rest.mesh.name = "scape";
  rest.mesh.positions.assign(y.begin(), y.end());
  rest.mesh.triangles = scape.model.triangles;
  skin::ComputeVertexNormals(rest.mesh);
  rig.meshes.push_back(std::move(rest));
  rig.description = "SCAPE body, " + std::to_string(scape.model.vertex_count()) + " vertices, " +
                    std::to_string(beta.size()) + " of " + std::to_string(scape.model.shape.component_count()) +
                    " shape coefficients given; motion retargeted: " + retargeted.summary;
  return kExitOk;
}

// The motion and the rig it drives: MOTION's own skinned glTF without --mesh, else --mesh or --scape.
int LoadMotionAndRig(const SkinArgs& args, Rig& rig, std::optional<Motion>& motion) {
  if (!args.scape.empty()) return LoadScapeRig(args, rig, motion);
  if (args.mesh.empty()) {
    const std::string motion_ext = formats::LowerExtension(args.motion);
    if (motion_ext != ".glb" && motion_ext != ".gltf") return UsageError("skin", "--mesh is required unless MOTION is a skinned glTF");
    return LoadOwnGltfRig(args, rig, motion);
  }
  int rc = kExitOk;
  auto loaded = LoadForCommand(args.motion, args.input, rc);
  if (!loaded) return rc;
  motion = std::move(loaded->motion);
  return LoadRig(args, *motion, rig);
}

// The motion in the rig's unit and axes (a note says what changed).
void AlignMotionToRig(const std::string& motion_path, const Rig& rig, Motion& motion) {
  const std::string note = frontend::AlignMotionToRig(motion_path, rig, motion);
  if (!note.empty() && !QuietOutput()) std::fprintf(stderr, "mocap skin: note: %s\n", note.c_str());
}

// Prints the errors of `diagnostics` as "mocap skin: error: ..." and returns `code`.
int Fail(const mocap::Diagnostics& diagnostics, int code) {
  for (const mocap::Diagnostic& d : diagnostics.items()) {
    if (d.severity == mocap::Severity::kError) Fail(d.message, code);
  }
  return code;
}

// One Skinner per mesh; notes on the weights conversion, refusals under --strict.
int MakeSkinners(const SkinArgs& args, skin::SkinningMethod method, const Rig& rig,
                 std::vector<skin::Skinner>& skinners, bool& with_normals) {
  skin::SkinnerOptions so;
  so.method = method;
  so.max_influences = args.influences;
  so.blend_dqs_amount = static_cast<float>(std::clamp(args.blend_amount, 0.0, 1.0));
  so.thread_count = args.threads;
  so.precision = *skin::ParseSkinPrecision(args.precision);
  std::vector<std::string> notes;
  std::string error;
  const int rc = frontend::MakeSkinners(rig, so, args.input.strict, skinners, with_normals, notes, error);
  for (const std::string& note : notes) {
    if (!QuietOutput()) std::fprintf(stderr, "mocap skin: note: %s\n", note.c_str());
  }
  return rc == kExitOk ? rc : Fail(error, rc);
}

// Where the frames go: skinned vertices into a .pc2/.mdd/.obj sequence/.exr, or, for
// .glb/.gltf/.fbx, the joint poses into a clip written with the skin.
struct SkinOutput {
  std::string ext;
  bool glb = false;  // a rig output: the skin and the clip (.glb, .gltf or .fbx), not vertices
  uint32_t vertex_count = 0;
  bool want_normals = false;
  formats::Pc2Writer pc2;
  formats::MddWriter mdd;
  skin::Mesh topology;  // .obj: every mesh's triangles over the combined vertices (the writer keeps a pointer)
  formats::ObjSequenceWriter obj;
#ifdef MOCAP_HAVE_OPENEXR
  formats::VatWriter vat;  // streamed like the others: one frame's rows at a time
#endif
  CoordinateChange change;  // the rig's coordinates -> the output's
  Clip clip;  // glTF
  // --scape to glTF: every frame's vertices (glTF coordinates), written as a mesh sequence.
  std::optional<formats::GltfMeshSequence> sequence;
  mocap::Diagnostics d;
};

// A cache holds positions only: .pc2, .mdd and .exr get the rest mesh they apply to.
bool CacheNeedsRestMesh(const SkinArgs& args, const std::string& ext) {
  return !args.no_rest_mesh && (ext == ".pc2" || ext == ".mdd" || ext == ".exr");
}

// "<stem>_rest.obj" beside the cache.
std::string RestMeshPath(const std::string& out) {
  std::filesystem::path p(out);
  return (p.parent_path() / (p.stem().string() + "_rest.obj")).string();
}

// The bytes the output will take: exact for .pc2 and .mdd (header + frames x vertices x 12),
// an upper estimate for the others (the longest text of every value for OBJ, uncompressed
// texels for EXR). `what` says how it was computed.
uint64_t EstimateSkinBytes(const SkinArgs& args, const std::string& ext, const Rig& rig, uint64_t frames, uint64_t nv,
                           bool with_normals, std::string& what) {
  what = std::to_string(frames) + " frames x " + std::to_string(nv) + " vertices";
  uint64_t triangles = 0, uvs = 0;
  for (const auto& sm : rig.meshes) {
    triangles += sm.mesh.triangles.size() / 3;
    uvs += sm.mesh.uvs.size() / 2;
  }
  // The rest mesh beside a cache: one OBJ frame, upper estimate as below (its corner uvs: each
  // distinct one written once).
  const uint64_t rest =
      CacheNeedsRestMesh(args, ext) ? 64 + nv * 101 + (uvs + formats::DistinctCornerUvCount(rig.corner_uvs)) * 34 + triangles * 102 : 0;
  if (rest > 0) what += " (and the rest mesh)";
  if (ext == ".pc2") {
    what += " x 12 bytes + 32";
    return rest + 32 + frames * nv * 12;
  }
  if (ext == ".mdd") {
    what += " x 12 bytes + 8 + 4 per frame";
    return rest + 8 + frames * 4 + frames * nv * 12;
  }
  if (ext == ".obj") {
    // "v" + 3 floats of at most 15 characters; "vn" alike; "vt" 2 floats; a face 3 x v/vt/vn.
    what += ", upper estimate of the OBJ text";
    return frames * (64 + nv * 50 + (with_normals ? nv * 51 : 0) + uvs * 34 + triangles * 102);
  }
  if (ext == ".exr") {
    const uint64_t width = std::max<uint64_t>(1, std::min<uint64_t>(nv, args.vat_width));
    const uint64_t texels = width * ((nv + width - 1) / width) * frames;
    const uint64_t textures = args.vat_normals ? 2 : 1;
    what += ", uncompressed texels";
    return rest + textures * (4096 + texels * 3 * (args.vat_half ? 2 : 4) + texels / width) + 4096 + frames * 26;
  }
  const auto joints = static_cast<uint64_t>(rig.skeleton.joint_count());
  if (ext == ".fbx") {
    // Binary FBX before compression: double positions and normals, double UVs, per influence an
    // int32 index and a double weight, int32 corners; per joint its objects, clusters and curve
    // headers, and per frame nine float keys with int64 times.
    uint64_t influences = 0;
    for (const auto& sm : rig.meshes) influences += sm.binding.influences.joints.size();
    what += " and " + std::to_string(joints) + " joints, upper estimate";
    return 65536 + joints * 12288 + nv * 48 + influences * 12 + uvs * 16 + triangles * 12 + frames * joints * 9 * 12;
  }
  if (rig.scape) {
    // A mesh sequence: per frame positions and normals, a node, a mesh and its animation keys;
    // the indices once.
    what += ", a glTF mesh sequence, upper estimate";
    return 65536 + triangles * 12 + frames * (1024 + nv * 24);
  }
  // glTF: positions, normals, uvs, joints and weights per vertex, the indices, and per frame
  // every joint's rotation, translation and scale.
  what += " and " + std::to_string(joints) + " joints, upper estimate";
  return 65536 + joints * 1024 + nv * 80 + uvs * 8 + triangles * 12 + frames * (4 + joints * 40);
}

// Vertex streams (xyz triples) in other coordinates: positions scaled and turned, normals turned.
void ChangeStreams(const CoordinateChange& change, std::vector<float>& positions, std::vector<float>& normals) {
  skin::Mesh streams;
  streams.positions.swap(positions);
  streams.normals.swap(normals);
  skin::ChangeCoordinates(streams, change);
  positions.swap(streams.positions);
  normals.swap(streams.normals);
}

// Opens the .pc2 writer. PC2 places sample k at frame start + k x step (readers count frames at
// the scene's rate, here `fps`: the motion's, or --fps), so evenly spaced times are exact and
// others can only be approximated by their first step: a warning, an error under --strict.
int OpenPc2(const SkinArgs& args, const std::vector<double>& times, double fps, SkinOutput& out) {
  const double step = times.size() > 1 ? times[1] - times[0] : 1.0 / fps;
  bool even = step > 0;
  for (size_t k = 2; even && k < times.size(); ++k) {
    even = std::abs(times[k] - times[0] - static_cast<double>(k) * step) <= 1e-9 * std::max(1.0, std::abs(times[k]));
  }
  if (!even) {
    const std::string what = "PC2 holds a start frame and a step only, and the --times are not evenly spaced: readers will "
                             "place the frames of " + args.out + " at the first step (write .mdd, which keeps every time)";
    if (args.input.strict) return Fail("--strict: " + what, kExitBadInput);
    std::fprintf(stderr, "mocap skin: warning: %s\n", what.c_str());
  }
  if (!out.pc2.Open(args.out, out.vertex_count, static_cast<float>(times.front() * fps), static_cast<float>(step * fps), out.d)) {
    PrintDiagnostics(out.d);
    return ExitCodeFor(out.d);
  }
  return kExitOk;
}

// Opens the vertex writers (or prepares the glTF clip); kExitOk or the exit code of a failure.
int OpenSkinOutput(const SkinArgs& args, skin::SkinningMethod method, const Rig& rig, const Motion& motion,
                   const std::vector<double>& times, double fps, bool uniform, bool with_normals, SkinOutput& out) {
  out.glb = out.ext == ".glb" || out.ext == ".gltf" || out.ext == ".fbx";
  const uint32_t nv = out.vertex_count;
  bool opened = true;
  if (out.ext == ".pc2") {
    if (const int rc = OpenPc2(args, times, fps, out); rc != kExitOk) return rc;
  }
  if (out.ext == ".mdd") opened = out.mdd.Open(args.out, nv, times, out.d);
  if (out.ext == ".obj") {
    skin::Mesh& topology = out.topology;
    uint32_t base = 0;
    for (const auto& sm : rig.meshes) {
      for (uint32_t i : sm.mesh.triangles) topology.triangles.push_back(base + i);
      base += static_cast<uint32_t>(sm.mesh.vertex_count());
    }
    topology.positions.assign(static_cast<size_t>(nv) * 3, 0.f);
    opened = out.obj.Open(args.out, topology, formats::ObjSequenceOptions{}, out.d);
  }
#ifdef MOCAP_HAVE_OPENEXR
  if (out.ext == ".exr") {
    if (args.vat_normals && !with_normals) return Fail("--vat-normals: the mesh has no normals", kExitBadInput);
    // The rest mesh (for --vat-offsets) in the output's coordinates, like the frames.
    std::vector<float> rest, no_normals;
    for (const auto& sm : rig.meshes) rest.insert(rest.end(), sm.mesh.positions.begin(), sm.mesh.positions.end());
    if (!out.change.is_identity()) ChangeStreams(out.change, rest, no_normals);
    formats::VatOptions vo;
    vo.half = args.vat_half;
    vo.offsets_from_rest = args.vat_offsets;
    vo.write_normals = args.vat_normals;
    vo.max_width = args.vat_width;
    vo.fps = fps;
    opened = out.vat.Open(args.out, nv, times.size(), times, rest, vo, out.d);
  }
#endif
  if (!opened) {
    PrintDiagnostics(out.d);
    return ExitCodeFor(out.d);
  }
  if (out.glb && rig.scape) {
    // The sequence's frames play at the sample times (a mesh sequence keys them one by one).
    out.sequence.emplace();
    out.sequence->name = "scape";
    out.sequence->vertex_count = nv;
    out.sequence->triangles = rig.scape->model.triangles;
    out.sequence->times_s = times;
  } else if (out.glb) {
    if (!uniform) return UsageError("skin", "--times cannot be written to glTF or FBX; use --fps");
    // glTF and FBX skins are linear blend: the file carries the skin and the animation, and
    // every viewer skins it with LBS whatever --method says.
    if (method != skin::SkinningMethod::kLinear) {
      const std::string what = std::string(out.ext == ".fbx" ? "FBX" : "glTF") +
                               " skins are linear blend skinning: viewers will not apply --method " + args.method +
                               " to " + args.out;
      if (args.input.strict) return Fail("--strict: " + what, kExitBadInput);
      std::fprintf(stderr, "mocap skin: warning: %s\n", what.c_str());
    }
    out.clip = Clip::AtRest(rig.skeleton, static_cast<int64_t>(times.size()), 1.0 / fps);
    // The rate as the motion or --fps gives it (a rational 24, not 1 / 0.041667 s): FBX declares it.
    const std::optional<FrameRate> asked = args.fps_text.empty() ? std::nullopt : ParseFrameRate(args.fps_text);
    out.clip.rate = asked ? *asked : motion.clip.rate.fps() > 0 ? motion.clip.rate : FrameRate::FromFps(fps);
    out.clip.name = motion.clip.name.empty() ? "skin" : motion.clip.name;
    for (size_t j = 0; j < out.clip.translation_animated.size(); ++j) out.clip.translation_animated[j] = 1;
  }
  out.want_normals = with_normals && (out.ext == ".obj" || (out.ext == ".exr" && args.vat_normals) || out.sequence);
  return kExitOk;
}

// One frame of skinned vertices (all meshes, in order) to the writer.
bool WriteSkinnedFrame(SkinOutput& out, std::span<const float> positions, std::span<const float> normals) {
  if (out.ext == ".pc2") return out.pc2.WriteFrame(positions, out.d);
  if (out.ext == ".mdd") return out.mdd.WriteFrame(positions, out.d);
  if (out.ext == ".obj") return out.obj.WriteFrame(positions, normals, out.d);
  if (out.sequence) {
    out.sequence->positions.insert(out.sequence->positions.end(), positions.begin(), positions.end());
    out.sequence->normals.insert(out.sequence->normals.end(), normals.begin(), normals.end());
  }
#ifdef MOCAP_HAVE_OPENEXR
  if (out.ext == ".exr") return out.vat.WriteFrame(positions, normals, out.d);
#endif
  return true;
}

// glTF options: binary for .glb, and the provenance of the motion. Its reader does not keep the
// bytes, so they are read again here for the hash (and an error doing so is reported, not dropped).
formats::GltfWriteOptions GltfProvenance(const SkinArgs& args, const std::string& options_text, SkinOutput& out) {
  formats::GltfWriteOptions go;
  go.binary = out.ext == ".glb";
  go.source_file = args.motion;
  if (const auto bytes = mocap::ReadFileBytes(args.motion, args.input.limits.max_bytes, out.d)) {
    go.source_sha256 = mocap::Sha256Hex(*bytes);
  }
  go.options_text = options_text;
  return go;
}

// Closes the streams or writes the whole-file outputs (.exr, .glb/.gltf, .fbx).
void FinishSkinOutput(const SkinArgs& args, const Rig& rig, SkinOutput& out) {
  if (out.ext == ".pc2") out.pc2.Close(out.d);
  if (out.ext == ".mdd") out.mdd.Close(out.d);
  if (CacheNeedsRestMesh(args, out.ext) && !out.d.HasErrors()) {
    // In the cache's units and axes; a mirror reverses the triangles' winding, and their corner uvs with them.
    skin::Mesh rest = rig.Combined();
    std::vector<float> corner_uvs = rig.corner_uvs;
    skin::ChangeCoordinates(rest, out.change);
    if (out.change.mirrors()) {
      for (size_t c = 0; c + 5 < corner_uvs.size(); c += 6) {
        std::swap(corner_uvs[c + 2], corner_uvs[c + 4]);
        std::swap(corner_uvs[c + 3], corner_uvs[c + 5]);
      }
    }
    formats::WriteObj(RestMeshPath(args.out), rest, corner_uvs, out.d);
  }
#ifdef MOCAP_HAVE_OPENEXR
  if (out.ext == ".exr") out.vat.Close(out.d);
#endif
  if (out.sequence) {
    const formats::GltfWriteOptions go = GltfProvenance(args, "mocap skin --scape " + std::filesystem::path(args.scape).filename().string(), out);
    out.d.Append(formats::WriteGltfMeshSequence(args.out, *out.sequence, go));
  } else if (out.ext == ".fbx") {
    // The weights this command skinned with (the --influences largest, renormalized), so that an
    // FBX reader's linear blend gives the vertices `skin` writes to its caches.
    std::vector<skin::SkinnedMesh> meshes = rig.meshes;
    for (skin::SkinnedMesh& sm : meshes) {
      skin::WeightReport report;
      auto& influences = sm.binding.influences;
      influences = skin::ToVariable(skin::ToFixed(influences, args.influences, sm.binding.joints.size(), report));
    }
    const std::vector<Clip> clips = {out.clip};
    out.d.Append(formats::WriteFbx(args.out, rig.skeleton, clips, meshes, formats::FbxWriteOptions{}));
  } else if (out.glb) {
    const formats::GltfWriteOptions go = GltfProvenance(args, "mocap skin --method " + args.method, out);
    const std::vector<Clip> clips = {out.clip};
    out.d.Append(formats::WriteGltf(args.out, rig.skeleton, clips, rig.meshes, go));
  }
}

// Joint model transforms of the rig at time t: a glTF's own animation exactly through the glTF
// sampler, else the motion mapped onto the rig's skeleton.
void RigPose(const Rig& rig, const retarget::MotionDriver& driver, double t, std::vector<Mat4>& model) {
  if (!rig.gltf) {
    driver.Evaluate(t, model);
    return;
  }
  const frontend::GltfOwnAnimation& own = *rig.gltf;
  const std::vector<Mat4> world = formats::SampleNodeWorld(own.asset, own.animation, std::span<const double>(&t, 1));
  model.resize(own.node_of_joint.size());
  for (size_t j = 0; j < model.size(); ++j) model[j] = world[static_cast<size_t>(own.node_of_joint[j])];
}

// The frames of a SCAPE body at the sample times: the retargeted clip sampled at each time (its
// root translation moves the body), evaluated in batches on up to --threads threads.
class ScapeFrames {
 public:
  ScapeFrames(const Rig& rig, const Clip& clip, const std::vector<double>& times, int threads)
      : rig_(rig), clip_(clip), times_(times), threads_(threads) {
    normals_mesh_.triangles = rig.scape->model.triangles;
  }

  // Positions (and normals when asked) of frame f as floats; frames are asked for in order.
  bool Frame(size_t f, std::vector<float>& positions, std::vector<float>* normals) {
    const size_t n = positions.size();
    if (f < first_ || f >= first_ + count_) Evaluate(f);
    const double* y = values_.data() + (f - first_) * n;
    std::copy(y, y + n, positions.begin());
    if (normals) {
      normals_mesh_.positions.swap(positions);
      skin::ComputeVertexNormals(normals_mesh_);
      normals_mesh_.positions.swap(positions);
      normals->swap(normals_mesh_.normals);
    }
    return ok_;
  }

 private:
  static constexpr size_t kBatch = 32;

  void Evaluate(size_t first) {
    const Skeleton& sk = rig_.skeleton;
    const auto joints = static_cast<size_t>(sk.joint_count());
    first_ = first;
    count_ = std::min(kBatch, times_.size() - first);
    rotations_.resize(count_ * joints);
    translations_.resize(count_ * joints);
    std::vector<body::ScapePose> poses(count_);
    for (size_t i = 0; i < count_; ++i) {
      SampleLocalPoseOrRest(sk, clip_, times_[first + i], local_);
      for (size_t j = 0; j < joints; ++j) {
        rotations_[i * joints + j] = local_[j].rotation;
        translations_[i * joints + j] = local_[j].translation;
      }
      poses[i] = {std::span<const Quat>(rotations_).subspan(i * joints, joints),
                  std::span<const Vec3>(translations_).subspan(i * joints, joints)};
    }
    values_.resize(count_ * rig_.scape->model.template_positions.size());
    ok_ = rig_.scape->body->EvaluateFrames(poses, values_, threads_);
  }

  const Rig& rig_;
  const Clip& clip_;
  const std::vector<double>& times_;
  int threads_ = 1;
  size_t first_ = 0, count_ = 0;
  bool ok_ = true;
  std::vector<Transform> local_;
  std::vector<Quat> rotations_;
  std::vector<Vec3> translations_;
  std::vector<double> values_;
  skin::Mesh normals_mesh_;
};

int RunSkin(const SkinArgs& args) {
  const std::string out_ext = formats::LowerExtension(args.out);
  if (int rc = CheckSkinArgs(args, out_ext); rc != kExitOk) return rc;
  const skin::SkinningMethod method = *skin::ParseSkinningMethod(args.method);
  Rig rig;
  std::optional<Motion> motion;
  if (int rc = LoadMotionAndRig(args, rig, motion); rc != kExitOk) return rc;
  if (!args.mesh.empty()) AlignMotionToRig(args.motion, rig, *motion);
  // Vertices are skinned in the rig's coordinates and written in --out-units/--out-up.
  CoordinateSystem written;
  std::string coordinate_error;
  if (!args.output.Resolve(rig.skeleton.coords, written, coordinate_error)) return UsageError("skin", coordinate_error);
  if (args.output.given() && (out_ext == ".glb" || out_ext == ".gltf")) {
    return UsageError("skin", "--out-units/--out-up do not apply to glTF output, which is always metres with +y up");
  }
  if (args.output.given() && out_ext == ".fbx") {
    return UsageError("skin", "--out-units/--out-up do not apply to FBX output, which keeps the mesh's unit and axes");
  }
  // A SCAPE body's glTF is a mesh sequence in glTF's own unit and axes.
  if (rig.scape && (out_ext == ".glb" || out_ext == ".gltf")) written = CoordinateSystem::Gltf();
  const CoordinateChange output_change = ChangeBetween(rig.skeleton.coords, written);
  // The motion's source -> rig mapping is the retarget library's; skin only sees rig poses.
  // (A SCAPE body's motion was retargeted onto its skeleton when it was loaded.)
  retarget::MotionDriver driver;
  if (rig.scape) {
    if (!QuietOutput()) std::fprintf(stderr, "mocap skin: %s\n", rig.description.c_str());
  } else {
    retarget::DriveReport drive_report;
    mocap::Diagnostics drive_diagnostics;
    if (!driver.Init(rig.skeleton, *motion, retarget::DriveOptions{}, drive_report, drive_diagnostics)) {
      return Fail(drive_diagnostics, kExitBadInput);
    }
    if (!QuietOutput()) std::fprintf(stderr, "mocap skin: %s; %s\n", rig.description.c_str(), drive_report.Summary().c_str());
  }

  std::vector<double> times;
  double fps = 30;
  bool uniform = true;
  std::string error;
  if (!SampleTimes(args, motion->clip, times, fps, uniform, error)) return UsageError("skin", error);

  std::vector<skin::Skinner> skinners;
  size_t total_vertices = 0;
  bool with_normals = true;
  if (rig.scape) {
    total_vertices = rig.scape->model.vertex_count();  // normals come from each frame's triangles
  } else if (int rc = MakeSkinners(args, method, rig, skinners, with_normals); rc != kExitOk) {
    return rc;
  } else {
    total_vertices = rig.vertex_count();
  }
  if (total_vertices > 0xffffffffull) return Fail("too many vertices", kExitBadInput);
  std::string budget_what;
  const uint64_t estimate = EstimateSkinBytes(args, out_ext, rig, times.size(), total_vertices, with_normals, budget_what);
  if (int rc = args.budget.Check("skin", args.out, estimate, budget_what); rc != kExitOk) return rc;
  SkinOutput out;
  out.ext = out_ext;
  out.vertex_count = static_cast<uint32_t>(total_vertices);
  out.change = output_change;
  if (int rc = OpenSkinOutput(args, method, rig, *motion, times, fps, uniform, with_normals, out); rc != kExitOk) return rc;
  // The OBJ faces follow (a mirror reverses their winding).
  if (!output_change.is_identity()) skin::ChangeCoordinates(out.topology, output_change);

  std::vector<Mat4> model;
  std::vector<float> positions(static_cast<size_t>(out.vertex_count) * 3), normals;
  if (out.want_normals) normals.resize(positions.size());
  ProgressBar progress("skin", static_cast<int64_t>(times.size()), 200);
  std::optional<ScapeFrames> scape_frames;
  if (rig.scape) scape_frames.emplace(rig, motion->clip, times, args.threads);
  for (size_t f = 0; f < times.size(); ++f) {
    if (scape_frames) {
      if (!scape_frames->Frame(f, positions, out.want_normals ? &normals : nullptr)) {
        return Fail("SCAPE evaluation failed at frame " + std::to_string(f), kExitBadInput);
      }
    } else {
      RigPose(rig, driver, times[f], model);
    }
    if (out.glb && !rig.scape) {
      ModelToLocal(rig.skeleton, model, static_cast<int64_t>(f), out.clip);
    } else {
      size_t failed_mesh = 0;
      if (!rig.scape && !frontend::SkinAll(skinners, rig, model, positions, out.want_normals ? std::span<float>(normals) : std::span<float>(), failed_mesh)) {
        return Fail("skinning failed on mesh " + std::to_string(failed_mesh), kExitBadInput);
      }
      if (!output_change.is_identity()) ChangeStreams(output_change, positions, normals);
      if (!WriteSkinnedFrame(out, positions, normals)) {
        PrintDiagnostics(out.d);
        return ExitCodeFor(out.d);
      }
    }
    progress.Update(static_cast<int64_t>(f + 1));
  }
  progress.Finish();
  FinishSkinOutput(args, rig, out);
  PrintDiagnostics(out.d);
  if (out.d.HasErrors()) return ExitCodeFor(out.d);
  if (!QuietOutput()) {
    std::fprintf(stderr, "mocap skin: wrote %zu frames x %u vertices (%s) to %s\n", times.size(), out.vertex_count,
                 rig.scape ? "SCAPE" : skin::SkinningMethodName(method), args.out.c_str());
  }
  if (!skinners.empty() && !(out.glb && !rig.scape)) {
    bool over_bound = false;
    const std::string summary = frontend::PrecisionSummary(skinners, over_bound);
    if (over_bound) {
      std::fprintf(stderr, "mocap skin: warning: %s\n", summary.c_str());
    } else if (!QuietOutput()) {
      std::fprintf(stderr, "mocap skin: note: precision %s: %s\n", args.precision.c_str(), summary.c_str());
    }
  }
  if (CacheNeedsRestMesh(args, out.ext) && !QuietOutput()) {
    std::fprintf(stderr, "mocap skin: wrote the rest mesh it applies to (same vertex order) to %s\n", RestMeshPath(args.out).c_str());
  }
  return kExitOk;
}

void SetupSkin(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<SkinArgs>();
  CLI::App* cmd = app.add_subcommand("skin", "Skin a mesh with a motion and write per-frame vertices");
  cmd->add_option("MOTION", args->motion, "Motion file (joints matched to the mesh skeleton by name)")->required();
  cmd->add_option("--mesh", args->mesh,
                  "MakeHuman folder (base.obj + default.mhskel + default_weights.mhw) or .mhskel, an OBJ "
                  "(automatic weights on the motion's skeleton), a skinned .glb/.gltf, or a skinned .fbx/.dae (through "
                  "Assimp); omit when MOTION is a skinned glTF");
  auto* scape = cmd->add_option("--scape", args->scape,
                                "A SCAPE body model (.scape, from mocap scape train) instead of --mesh: MOTION is "
                                "retargeted onto its skeleton; glTF output is a mesh sequence");
  cmd->add_option("--shape", args->shape, "--scape: shape coefficients COEFFS.json {\"shape\": [...]} (default the mean body)")
      ->needs(scape);
  cmd->add_option("-o,--output", args->out,
                  "Output: .pc2, .mdd, .exr (VAT + .json sidecar), .glb/.gltf/.fbx (skin + animation), or .obj = "
                  "OBJ sequence (a run of # in the name is the zero-padded frame number, else _#### is inserted "
                  "before .obj)")
      ->required();
  cmd->add_option("--method", args->method, "rigid | lbs | dqs | blend (default lbs)");
  cmd->add_option("--blend-amount", args->blend_amount, "blend: 0 = LBS .. 1 = DQS (default 0.5)");
  cmd->add_option("--influences", args->influences, "Influences per vertex kept, 1..8 (default 8)");
  cmd->add_option("--fps", args->fps_text, "Resample the motion at this rate (e.g. 30, 30000/1001)");
  cmd->add_option("--times", args->times_text, "Comma-separated sample times in seconds");
  cmd->add_option("--auto-weights", args->auto_weights, "OBJ meshes: rigid | smooth (default smooth)");
  cmd->add_option("--auto-influences", args->auto_influences, "OBJ smooth weights: bones per vertex (default 4)");
  cmd->add_option("--threads", args->threads, "Skinning threads (default 0 = all cores; the caches do not depend on it)");
  cmd->add_option("--precision", args->precision,
                  "auto (default: the fast multi-threaded float kernels on every frame whose error bound is "
                  "within 1e-5 of the mesh's extent, double on the others), float, or double (lbs/rigid; "
                  "dqs/blend always use the float kernels)");
  cmd->add_flag("--include-helpers", args->include_helpers, "MakeHuman: keep the helper geometry");
  cmd->add_flag("--vat-half", args->vat_half, "EXR: half-float texels (default float, exact)");
  cmd->add_flag("--vat-offsets", args->vat_offsets, "EXR: store offsets from the rest mesh");
  cmd->add_flag("--vat-normals", args->vat_normals, "EXR: also write <stem>_normals.exr");
  cmd->add_flag("--no-rest-mesh", args->no_rest_mesh,
                ".pc2/.mdd/.exr: do not write the rest mesh <stem>_rest.obj the cache applies to");
  cmd->add_option("--vat-width", args->vat_width, "EXR: maximum texture width (vertices wrap; default 4096)");
  args->budget.Register(*cmd);
  args->input.Register(*cmd, /*with_fps=*/false);
  args->output.Register(*cmd, "the written vertices (default: the mesh's; glTF output is always metres, +y up)");
  cmd->callback([args, &exit_code] { exit_code = RunSkin(*args); });
}

MOCAP_REGISTER_COMMAND(60, SetupSkin);

}  // namespace
}  // namespace mocap::cli
