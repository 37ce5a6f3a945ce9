// SPDX-License-Identifier: MIT
#include "mocap/frontend/mesh_rig.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <utility>

#include "mocap/formats/makehuman.h"
#include "mocap/formats/motion_file.h"
#include "mocap/formats/vertex_cache.h"
#include "mocap/frontend/exit_codes.h"
#include "mocap/skeleton/coordinate_system.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skin/auto_weights.h"
#include "mocap/skin/mesh_normals.h"
#ifdef MOCAP_HAVE_ASSIMP
#include "mocap/formats/assimp_io.h"
#endif

namespace mocap::frontend {

size_t MeshRig::vertex_count() const {
  size_t n = 0;
  for (const skin::SkinnedMesh& m : meshes) n += m.mesh.vertex_count();
  return n;
}

skin::Mesh MeshRig::Combined() const {
  skin::Mesh m;
  m.name = "rest";
  bool uvs = true, normals = true;
  for (const auto& sm : meshes) {
    uvs = uvs && !sm.mesh.uvs.empty();
    normals = normals && !sm.mesh.normals.empty();
  }
  for (const auto& sm : meshes) {
    const auto base = static_cast<uint32_t>(m.vertex_count());
    m.positions.insert(m.positions.end(), sm.mesh.positions.begin(), sm.mesh.positions.end());
    if (uvs) m.uvs.insert(m.uvs.end(), sm.mesh.uvs.begin(), sm.mesh.uvs.end());
    if (normals) m.normals.insert(m.normals.end(), sm.mesh.normals.begin(), sm.mesh.normals.end());
    for (uint32_t i : sm.mesh.triangles) m.triangles.push_back(base + i);
  }
  return m;
}

int LoadGltfRig(const std::string& path, const MeshRigOptions& options, MeshRig& rig, GltfOwnAnimation* own,
                const std::string& animation_name, Diagnostics& diagnostics, std::string& error) {
  formats::GltfReadOptions ro;
  ro.strict = options.strict;
  ro.limits = options.limits;
  auto asset = formats::ReadGltfFile(path, ro);
  diagnostics.Append(asset.diagnostics);
  if (!asset.ok()) return ExitCodeFor(diagnostics);
  formats::GltfCanonicalOptions co;
  int32_t animation = -1;
  if (own && !asset.value->animations.empty()) {
    const auto a = formats::FindGltfAnimation(*asset.value, animation_name);
    if (!a) {
      error = "animation '" + animation_name + "' not found in " + path;
      return kExitUsage;
    }
    animation = *a;
    co.animations = {animation};
  } else {
    co.animations = {};
    if (!asset.value->animations.empty()) co.animations = {0};
  }
  auto canon = formats::ToCanonical(*asset.value, co);
  diagnostics.Append(canon.diagnostics);
  if (!canon.ok()) return ExitCodeFor(diagnostics);
  if (canon.value->skinned.empty()) {
    error = path + ": no skinned mesh";
    return kExitBadInput;
  }
  rig.skeleton = canon.value->skeleton;
  for (const auto& p : canon.value->skinned) rig.meshes.push_back(p.skinned);
  rig.description = "glTF " + std::to_string(rig.meshes.size()) + " skinned primitive(s)";
  if (own) {
    own->node_of_joint = canon.value->node_of_joint;
    own->animation = animation;
    own->asset = std::move(*asset.value);
    if (animation < 0 || canon.value->clips.empty()) {
      own->motion = Motion{rig.skeleton, Clip::AtRest(rig.skeleton, 1, 1.0 / 30.0)};
    } else {
      own->motion = Motion{rig.skeleton, canon.value->clips[0]};
    }
  }
  return kExitOk;
}

namespace {

int LoadMakeHumanRig(const std::string& path, const MeshRigOptions& options, MeshRig& rig, Diagnostics& diagnostics) {
  namespace fs = std::filesystem;
  formats::MakeHumanPaths paths;
  if (formats::LowerExtension(path) == ".mhskel") {
    paths.skeleton = path;
    paths.obj = (fs::path(path).parent_path() / "base.obj").string();
  } else {
    paths = formats::MakeHumanFolderPaths(path);
  }
  formats::MakeHumanOptions mo;
  mo.include_helpers = options.include_helpers;
  mo.max_bytes = options.limits.max_bytes;
  auto body = formats::LoadMakeHuman(paths, mo);
  diagnostics.Append(body.diagnostics);
  if (!body.ok()) return ExitCodeFor(diagnostics);
  rig.skeleton = body.value->skeleton;
  rig.meshes.push_back(body.value->skinned);
  rig.corner_uvs = body.value->corner_uvs;
  rig.description = "MakeHuman body, " + std::to_string(body.value->skinned.mesh.vertex_count()) + " vertices";
  return kExitOk;
}

int LoadObjRig(const std::string& path, const MeshRigOptions& options, const Skeleton& skeleton, MeshRig& rig,
               Diagnostics& diagnostics) {
  auto obj = formats::ReadObj(path, options.limits.max_bytes);
  diagnostics.Append(obj.diagnostics);
  if (!obj.ok()) return ExitCodeFor(diagnostics);
  skin::SkinnedMesh sm;
  sm.mesh = obj.value->mesh;
  if (sm.mesh.normals.empty()) skin::ComputeVertexNormals(sm.mesh);
  rig.skeleton = skeleton;
  const std::vector<Mat4> rest = RestModelTransforms(rig.skeleton);
  const auto segments = skin::BoneSegments(rig.skeleton, rest);
  skin::FixedInfluences w;
  if (options.auto_weights == "rigid") {
    w = skin::AutoRigidWeights(sm.mesh, segments);
  } else {
    skin::AutoWeightOptions ao;
    ao.influences = options.auto_influences;
    ao.thread_count = options.threads;
    w = skin::AutoSmoothWeights(sm.mesh, segments, ao);
  }
  sm.binding = skin::BindToSkeleton(rig.skeleton, rest, w);
  rig.meshes.push_back(std::move(sm));
  rig.description = "OBJ with automatic " + options.auto_weights + " weights on the motion's skeleton";
  return kExitOk;
}

}  // namespace

int LoadMeshRig(const std::string& path, const MeshRigOptions& options, const Skeleton* motion_skeleton, MeshRig& rig,
                Diagnostics& diagnostics, std::string& error) {
  std::error_code ec;
  const std::string ext = formats::LowerExtension(path);
  if (std::filesystem::is_directory(path, ec) || ext == ".mhskel") return LoadMakeHumanRig(path, options, rig, diagnostics);
  if (ext == ".obj") {
    if (!motion_skeleton) {
      error = path + ": an OBJ has no skeleton: its weights are computed on the motion's skeleton when it is skinned";
      return kExitUsage;
    }
    return LoadObjRig(path, options, *motion_skeleton, rig, diagnostics);
  }
  if (ext == ".glb" || ext == ".gltf") return LoadGltfRig(path, options, rig, nullptr, {}, diagnostics, error);
  if (ext == ".fbx" || ext == ".dae") {
#ifndef MOCAP_HAVE_ASSIMP
    error = "this build has no Assimp interchange for .fbx/.dae (MOCAP_WITH_ASSIMP=OFF)";
    return kExitUsage;
#else
    formats::AssimpImportOptions ao;
    ao.limits = options.limits;
    ao.strict = options.strict;
    auto scene = formats::ImportWithAssimp(path, ao);
    diagnostics.Append(scene.diagnostics);
    if (!scene.ok()) return ExitCodeFor(diagnostics);
    if (scene.value->skinned_meshes.empty()) {
      error = path + ": no skinned mesh (no mesh with bones)";
      return kExitBadInput;
    }
    rig.skeleton = std::move(scene.value->skeleton);
    rig.meshes = std::move(scene.value->skinned_meshes);
    rig.description = "Assimp " + ext.substr(1) + ", " + std::to_string(rig.meshes.size()) + " skinned mesh(es), " +
                      std::to_string(rig.vertex_count()) + " vertices";
    return kExitOk;
#endif
  }
  error = "unsupported mesh '" + path + "' (MakeHuman folder or .mhskel, .obj, .glb, .gltf, .fbx, .dae)";
  return kExitUsage;
}

std::string AlignMotionToRig(const std::string& motion_name, const MeshRig& rig, Motion& motion) {
  const CoordinateSystem from = motion.skeleton.coords;
  CoordinateSystem to = rig.skeleton.coords;
  if (!to.unit_known()) {
    to.meters_per_unit = from.meters_per_unit;
    to.unit_origin = from.unit_origin;
  }
  const CoordinateChange change = ChangeCoordinates(motion, to);
  if (!from.unit_known() && to.unit_known()) {
    return motion_name + " declares no unit: taken as the mesh's " + UnitName(to.meters_per_unit) +
           " (give --units otherwise)";
  }
  if (change.scale != 1.0 || !(from.axes == to.axes)) {
    return "motion converted to the mesh's coordinates: " + UnitName(from.meters_per_unit) + " -> " +
           UnitName(to.meters_per_unit) + ", " + AxisSystemName(to.axes);
  }
  return {};
}

int MakeSkinners(const MeshRig& rig, const skin::SkinnerOptions& options, bool strict, std::vector<skin::Skinner>& skinners,
                 bool& with_normals, std::vector<std::string>& notes, std::string& error) {
  skinners.resize(rig.meshes.size());
  with_normals = true;
  for (size_t m = 0; m < rig.meshes.size(); ++m) {
    skin::WeightReport report;
    Diagnostics d;
    if (!skinners[m].Init(rig.meshes[m], options, report, d)) {
      for (const Diagnostic& item : d.items()) {
        if (item.severity == Severity::kError) error += (error.empty() ? "" : "; ") + item.message;
      }
      return kExitBadInput;
    }
    if (!report.ok()) {
      error = "mesh " + std::to_string(m) + " weights: " + report.Summary();
      return kExitBadInput;
    }
    if (report.vertices_truncated || report.vertices_renormalized) {
      // Dropping influences approximates the mesh: under --strict that fails before anything
      // is written (renormalizing alone changes nothing a reader could see).
      if (strict && report.vertices_truncated) {
        error = "--strict: mesh " + std::to_string(m) + " weights: " + report.Summary() +
                " (raise --influences, at most 8, to keep more)";
        return kExitBadInput;
      }
      notes.push_back("mesh " + std::to_string(m) + " weights: " + report.Summary());
    }
    with_normals = with_normals && skinners[m].has_normals();
  }
  return kExitOk;
}

std::vector<double> SkinSampleTimes(const Clip& clip, double fps) {
  std::vector<double> times;
  if (fps > 0) {
    const auto n = static_cast<int64_t>(std::floor(clip.duration_s() * fps + 1e-9)) + 1;
    for (int64_t f = 0; f < n; ++f) times.push_back(clip.start_time_s + static_cast<double>(f) / fps);
    return times;
  }
  for (int64_t f = 0; f < std::max<int64_t>(clip.frame_count, 1); ++f) {
    times.push_back(clip.start_time_s + static_cast<double>(f) * clip.frame_time_s);
  }
  return times;
}

bool SkinAll(std::vector<skin::Skinner>& skinners, const MeshRig& rig, std::span<const Mat4> model,
             std::span<float> positions, std::span<float> normals, size_t& failed_mesh) {
  size_t offset = 0;
  for (size_t m = 0; m < skinners.size(); ++m) {
    const size_t n = rig.meshes[m].mesh.vertex_count() * 3;
    std::span<float> pn = normals.empty() ? std::span<float>() : normals.subspan(offset, n);
    if (!skinners[m].Run(model, positions.subspan(offset, n), pn)) {
      failed_mesh = m;
      return false;
    }
    offset += n;
  }
  return true;
}

std::string PrecisionSummary(const std::vector<skin::Skinner>& skinners, bool& over_bound) {
  skin::SkinPrecisionStats all;
  for (const skin::Skinner& s : skinners) {
    const skin::SkinPrecisionStats& one = s.precision_stats();
    // Every mesh skins every frame: the frame counts are the largest mesh's, the bound the worst.
    all.float_frames = std::max(all.float_frames, one.float_frames);
    all.double_frames = std::max(all.double_frames, one.double_frames);
    all.over_bound_frames = std::max(all.over_bound_frames, one.over_bound_frames);
    if (one.max_float_bound >= all.max_float_bound) {
      all.max_float_bound = one.max_float_bound;
      all.rest_extent = one.rest_extent;
    }
  }
  over_bound = all.over_bound_frames > 0;
  char text[256];
  if (all.float_frames > 0) {
    std::snprintf(text, sizeof text, "%lld frames in float, error bound %.2g (%.2g of the extent %.3g); %lld in double",
                  static_cast<long long>(all.float_frames), all.max_float_bound,
                  all.rest_extent > 0 ? all.max_float_bound / all.rest_extent : 0.0, all.rest_extent,
                  static_cast<long long>(all.double_frames));
  } else {
    std::snprintf(text, sizeof text, "%lld frames in double", static_cast<long long>(all.double_frames));
  }
  std::string line = text;
  if (over_bound) {
    line += "; " + std::to_string(all.over_bound_frames) +
            " dqs/blend frames over the float tolerance (no double kernel for them)";
  }
  return line;
}

}  // namespace mocap::frontend
