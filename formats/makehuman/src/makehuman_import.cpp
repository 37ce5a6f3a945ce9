// SPDX-License-Identifier: MIT
// MakeHuman base mesh + .mhskel + .mhw -> Skeleton + SkinnedMesh.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>

#include "mocap/formats/makehuman.h"
#include "mocap/base/file_io.h"
#include "mocap/base/json_document.h"
#include "mocap/formats/vertex_cache.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skin/mesh_normals.h"

namespace mocap::formats {
namespace {

using Json = JsonDocument;

bool IsHelperGroup(const std::string& g) { return g.rfind("helper-", 0) == 0 || g.rfind("joint-", 0) == 0; }

// The weights file: as given, else the skeleton's "weights_file" (a plain name) beside it.
std::optional<std::string> WeightsPath(const MakeHumanPaths& paths, const Json& sj, Diagnostics& d) {
  if (!paths.weights.empty()) return paths.weights;
  std::string name = "default_weights.mhw";
  if (sj.contains("weights_file") && sj["weights_file"].is_string()) name = sj["weights_file"].get<std::string>();
  if (name.find('/') != std::string::npos || name.find('\\') != std::string::npos || name == "..") {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::Json(paths.skeleton, "/weights_file"), "weights_file must be a plain file name");
    return std::nullopt;
  }
  return (std::filesystem::path(paths.skeleton).parent_path() / name).string();
}

// Joint positions: the mean of their vertices.
bool JointPositions(const Json& sj, const std::string& skel_path, const skin::Mesh& src, std::map<std::string, Vec3>& joint_pos,
                    Diagnostics& d) {
  const size_t nv = src.vertex_count();
  for (const auto& [name, list] : sj["joints"].items()) {
    const std::string ptr = JsonPointerAppend("/joints", name);
    if (!list.is_array() || list.empty()) {
      d.Error(DiagCode::kMakeHumanSkeleton, SourceLocation::Json(skel_path, ptr), "joint '" + name + "' needs a non-empty vertex list");
      return false;
    }
    Vec3 sum = Vec3::Zero();
    for (size_t i = 0; i < list.size(); ++i) {
      if (!list[i].is_number_integer() || list[i].get<int64_t>() < 0 || list[i].get<int64_t>() >= static_cast<int64_t>(nv)) {
        d.Error(DiagCode::kMakeHumanSkeleton, SourceLocation::Json(skel_path, ptr + "/" + std::to_string(i)),
                "joint '" + name + "': vertex index out of range (" + std::to_string(nv) + " vertices)");
        return false;
      }
      const size_t v = list[i].get<size_t>();
      sum += Vec3(src.positions[3 * v], src.positions[3 * v + 1], src.positions[3 * v + 2]);
    }
    joint_pos[name] = sum / static_cast<double>(list.size());
  }
  return true;
}

struct MhBone {
  std::string name, parent;
  Vec3 head, tail;
};

// The bones in file order, with head and tail at their joints.
bool ReadBones(const Json& sj, const std::string& skel_path, const std::map<std::string, Vec3>& joint_pos,
               std::vector<MhBone>& bones, std::map<std::string, size_t>& bone_index, Diagnostics& d) {
  for (const auto& [name, b] : sj["bones"].items()) {
    const std::string ptr = JsonPointerAppend("/bones", name);
    if (!b.is_object() || !b.contains("head") || !b["head"].is_string() || !b.contains("tail") || !b["tail"].is_string()) {
      d.Error(DiagCode::kMakeHumanSkeleton, SourceLocation::Json(skel_path, ptr), "bone '" + name + "' needs head and tail joints");
      return false;
    }
    MhBone bone;
    bone.name = name;
    if (b.contains("parent") && b["parent"].is_string()) bone.parent = b["parent"].get<std::string>();
    for (const char* end : {"head", "tail"}) {
      const std::string jn = b[end].get<std::string>();
      auto it = joint_pos.find(jn);
      if (it == joint_pos.end()) {
        d.Error(DiagCode::kMakeHumanSkeleton, SourceLocation::Json(skel_path, ptr + "/" + end), "unknown joint '" + jn + "'");
        return false;
      }
      (std::string(end) == "head" ? bone.head : bone.tail) = it->second;
    }
    if (bone_index.count(name)) {
      d.Error(DiagCode::kMakeHumanSkeleton, SourceLocation::Json(skel_path, ptr), "duplicate bone '" + name + "'");
      return false;
    }
    bone_index[name] = bones.size();
    bones.push_back(bone);
  }
  return true;
}

// The skeleton in depth-first order from the roots; a leaf bone's tail becomes an end site.
bool BuildSkeleton(const std::vector<MhBone>& bones, const std::map<std::string, size_t>& bone_index,
                   const std::string& skel_path, Skeleton& sk, Diagnostics& d) {
  std::vector<std::vector<size_t>> children(bones.size());
  std::vector<size_t> roots;
  for (size_t i = 0; i < bones.size(); ++i) {
    if (bones[i].parent.empty()) {
      roots.push_back(i);
      continue;
    }
    auto it = bone_index.find(bones[i].parent);
    if (it == bone_index.end()) {
      d.Error(DiagCode::kMakeHumanSkeleton, SourceLocation::Json(skel_path, JsonPointerAppend("/bones", bones[i].name) + "/parent"),
              "unknown parent bone '" + bones[i].parent + "'");
      return false;
    }
    children[it->second].push_back(i);
  }
  // MakeHuman: 1 unit = 1 decimetre, +Y up, the figure facing +Z.
  sk.coords.meters_per_unit = 0.1;
  sk.coords.unit_origin = Origin::kDeclared;
  sk.coords.axes = kGltfAxes;
  sk.coords.axes_origin = Origin::kDeclared;
  std::vector<int32_t> joint_of_bone(bones.size(), -1);
  std::vector<std::pair<size_t, int32_t>> stack;  // (bone, parent joint)
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, -1);
  while (!stack.empty()) {
    const auto [b, parent] = stack.back();
    stack.pop_back();
    if (joint_of_bone[b] >= 0) continue;
    Transform rest;
    rest.translation = parent < 0 ? bones[b].head : Vec3(bones[b].head - bones[static_cast<size_t>(
                                                                 std::find(joint_of_bone.begin(), joint_of_bone.end(), parent) -
                                                                 joint_of_bone.begin())].head);
    joint_of_bone[b] = sk.AddJoint(bones[b].name, parent, rest);
    if (children[b].empty()) sk.end_sites.push_back({joint_of_bone[b], bones[b].tail - bones[b].head, ""});
    for (auto c = children[b].rbegin(); c != children[b].rend(); ++c) stack.emplace_back(*c, joint_of_bone[b]);
  }
  if (static_cast<size_t>(sk.joint_count()) != bones.size()) {
    // Bones not reached from a root descend from a cycle: name the first of them, at its parent.
    const size_t b = static_cast<size_t>(std::find(joint_of_bone.begin(), joint_of_bone.end(), -1) - joint_of_bone.begin());
    d.Error(DiagCode::kMakeHumanSkeleton, SourceLocation::Json(skel_path, JsonPointerAppend("/bones", bones[b].name) + "/parent"),
            "bone hierarchy has a cycle through bone '" + bones[b].name + "' (parent '" + bones[b].parent + "')");
    return false;
  }
  if (const std::string e = sk.Validate(); !e.empty()) {
    d.Error(DiagCode::kMakeHumanSkeleton, SourceLocation::Json(skel_path, "/bones"), e);
    return false;
  }
  return true;
}

// The mesh: body faces (or everything), referenced vertices in order. Returns each OBJ
// vertex's index in the kept mesh (-1: dropped).
std::vector<int64_t> KeepMesh(const ObjMesh& om, const MakeHumanOptions& options, MakeHumanBody& body) {
  const skin::Mesh& src = om.mesh;
  const size_t nv = src.vertex_count();
  std::vector<uint8_t> keep(nv, options.include_helpers ? 1 : 0);
  std::vector<uint32_t> tris;
  for (size_t t = 0; t < om.triangle_group.size(); ++t) {
    if (!options.include_helpers && IsHelperGroup(om.groups[om.triangle_group[t]])) continue;
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = src.triangles[3 * t + static_cast<size_t>(c)];
      keep[v] = 1;
      tris.push_back(v);
    }
    if (!om.corner_uvs.empty()) {
      const auto first = om.corner_uvs.begin() + static_cast<std::ptrdiff_t>(6 * t);
      body.corner_uvs.insert(body.corner_uvs.end(), first, first + 6);
    }
  }
  std::vector<int64_t> new_index(nv, -1);
  skin::Mesh& mesh = body.skinned.mesh;
  mesh.name = "makehuman";
  auto append = [](std::vector<float>& to, const std::vector<float>& from, size_t v, size_t width) {
    to.insert(to.end(), from.begin() + static_cast<std::ptrdiff_t>(width * v),
              from.begin() + static_cast<std::ptrdiff_t>(width * v + width));
  };
  for (size_t v = 0; v < nv; ++v) {
    if (!keep[v]) continue;
    new_index[v] = static_cast<int64_t>(body.source_vertex.size());
    body.source_vertex.push_back(static_cast<uint32_t>(v));
    append(mesh.positions, src.positions, v, 3);
    if (!src.normals.empty()) append(mesh.normals, src.normals, v, 3);
    if (!src.uvs.empty()) append(mesh.uvs, src.uvs, v, 2);
  }
  for (uint32_t v : tris) mesh.triangles.push_back(static_cast<uint32_t>(new_index[v]));
  if (mesh.normals.empty() && options.compute_normals) skin::ComputeVertexNormals(mesh);
  body.obj_vertex_count = nv;
  return new_index;
}

using VertexWeights = std::vector<std::vector<std::pair<uint16_t, float>>>;  // per kept vertex: (joint, weight)

// The .mhw weights of the kept vertices; bones without any weights are listed in `body`.
bool ReadWeights(const Json& wj, const std::string& weights_path, const std::vector<int64_t>& new_index,
                 MakeHumanBody& body, VertexWeights& per_vertex, Diagnostics& d) {
  const Skeleton& sk = body.skeleton;
  const size_t nv = new_index.size();
  if (!wj.contains("weights") || !wj["weights"].is_object()) {
    d.Error(DiagCode::kSkinWeights, SourceLocation::Json(weights_path, "/weights"), "weights file needs a 'weights' object");
    return false;
  }
  per_vertex.assign(body.source_vertex.size(), {});
  // A vertex listed only with weight 0 cannot be normalized: it is refused at its first entry.
  std::vector<uint8_t> has_weight(body.source_vertex.size(), 0);
  std::vector<std::string> first_entry(body.source_vertex.size());
  std::vector<uint8_t> bone_weighted(static_cast<size_t>(sk.joint_count()), 0);
  for (const auto& [bone, list] : wj["weights"].items()) {
    const std::string ptr = JsonPointerAppend("/weights", bone);
    const auto j = sk.FindJoint(bone);
    if (!j) {
      d.Warning(DiagCode::kSkinWeights, SourceLocation::Json(weights_path, ptr), "weights for unknown bone '" + bone + "' ignored");
      continue;
    }
    bone_weighted[static_cast<size_t>(*j)] = 1;
    if (!list.is_array()) {
      d.Error(DiagCode::kSkinWeights, SourceLocation::Json(weights_path, ptr), "bone weights must be an array");
      return false;
    }
    for (size_t i = 0; i < list.size(); ++i) {
      const Json& e = list[i];
      if (!e.is_array() || e.size() != 2 || !e[0].is_number_integer() || !e[1].is_number()) {
        d.Error(DiagCode::kSkinWeights, SourceLocation::Json(weights_path, ptr + "/" + std::to_string(i)), "expected [vertex, weight]");
        return false;
      }
      const int64_t v = e[0].get<int64_t>();
      if (v < 0 || v >= static_cast<int64_t>(nv)) {
        d.Error(DiagCode::kSkinWeights, SourceLocation::Json(weights_path, ptr + "/" + std::to_string(i) + "/0"),
                "vertex " + std::to_string(v) + " out of range (" + std::to_string(nv) + " vertices)");
        return false;
      }
      const double w = e[1].get<double>();
      if (!std::isfinite(w) || w < 0 || w > std::numeric_limits<float>::max()) {
        d.Error(DiagCode::kSkinWeights, SourceLocation::Json(weights_path, ptr + "/" + std::to_string(i) + "/1"),
                "weight must be a finite number >= 0");
        return false;
      }
      const int64_t nvx = new_index[static_cast<size_t>(v)];
      if (nvx < 0) continue;  // helper vertex not kept
      per_vertex[static_cast<size_t>(nvx)].emplace_back(static_cast<uint16_t>(*j), static_cast<float>(w));
      if (w > 0) has_weight[static_cast<size_t>(nvx)] = 1;
      if (first_entry[static_cast<size_t>(nvx)].empty()) first_entry[static_cast<size_t>(nvx)] = ptr + "/" + std::to_string(i);
    }
  }
  for (size_t v = 0; v < per_vertex.size(); ++v) {
    if (!per_vertex[v].empty() && !has_weight[v]) {
      d.Error(DiagCode::kSkinWeights, SourceLocation::Json(weights_path, first_entry[v]),
              "the weights of vertex " + std::to_string(body.source_vertex[v]) + " sum to zero");
      return false;
    }
  }
  for (int32_t j = 0; j < sk.joint_count(); ++j) {
    if (!bone_weighted[static_cast<size_t>(j)]) body.bones_without_weights.push_back(sk.names[static_cast<size_t>(j)]);
  }
  return true;
}

// The skin binding: every joint, its inverse bind matrix, and the weights as influences.
void Bind(const VertexWeights& per_vertex, const std::string& weights_path, MakeHumanBody& body, Diagnostics& d) {
  const Skeleton& sk = body.skeleton;
  skin::SkinBinding& b = body.skinned.binding;
  const std::vector<Mat4> rest = RestModelTransforms(sk);
  for (int32_t j = 0; j < sk.joint_count(); ++j) {
    b.joints.push_back(j);
    b.inverse_bind.push_back(rest[static_cast<size_t>(j)].inverse());
  }
  b.influences.offsets.push_back(0);
  for (const auto& row : per_vertex) {
    for (const auto& [j, w] : row) {
      b.influences.joints.push_back(j);
      b.influences.weights.push_back(w);
    }
    body.max_influences = std::max<uint32_t>(body.max_influences, static_cast<uint32_t>(row.size()));
    b.influences.offsets.push_back(static_cast<uint32_t>(b.influences.joints.size()));
  }
  // Report what the weights look like (no truncation: k = the largest count, capped at 8).
  const int k = static_cast<int>(std::clamp<uint32_t>(body.max_influences, 1, 8));
  skin::ToFixed(b.influences, k, b.joints.size(), body.weight_report);
  if (body.weight_report.vertices_without_weights > 0) {
    d.Warning(DiagCode::kSkinWeights, SourceLocation::Json(weights_path, "/weights"),
              std::to_string(body.weight_report.vertices_without_weights) + " kept vertices have no weights");
  }
}

}  // namespace

MakeHumanPaths MakeHumanFolderPaths(const std::string& folder) {
  const std::filesystem::path dir(folder);
  return {(dir / "base.obj").string(), (dir / "default.mhskel").string(), ""};
}

ParseResult<MakeHumanBody> ParseMakeHuman(const MakeHumanTexts& texts, const MakeHumanOptions& options) {
  ParseResult<MakeHumanBody> r;
  auto& d = r.diagnostics;
  auto obj = ParseObj(texts.obj, texts.obj_name);
  d.Append(obj.diagnostics);
  if (!obj.ok()) return r;
  const auto skel_json = ParseJsonObject(texts.skeleton, texts.skeleton_name, DiagCode::kMakeHumanSkeleton, d);
  if (!skel_json) return r;
  const Json& sj = *skel_json;
  const auto weights_json = ParseJsonObject(texts.weights, texts.weights_name, DiagCode::kSkinWeights, d);
  if (!weights_json) return r;
  const std::string& skel_path = texts.skeleton_name;
  for (const char* member : {"bones", "joints"}) {
    if (!sj.contains(member) || !sj[member].is_object()) {
      d.Error(DiagCode::kMakeHumanSkeleton, SourceLocation::Json(skel_path, std::string("/") + member),
              std::string("skeleton needs a '") + member + "' object");
      return r;
    }
  }
  std::map<std::string, Vec3> joint_pos;
  if (!JointPositions(sj, skel_path, obj.value->mesh, joint_pos, d)) return r;
  std::vector<MhBone> bones;
  std::map<std::string, size_t> bone_index;
  if (!ReadBones(sj, skel_path, joint_pos, bones, bone_index, d)) return r;
  MakeHumanBody body;
  if (!BuildSkeleton(bones, bone_index, skel_path, body.skeleton, d)) return r;
  const std::vector<int64_t> new_index = KeepMesh(*obj.value, options, body);
  VertexWeights per_vertex;
  if (!ReadWeights(*weights_json, texts.weights_name, new_index, body, per_vertex, d)) return r;
  Bind(per_vertex, texts.weights_name, body, d);
  r.value = std::move(body);
  return r;
}

ParseResult<MakeHumanBody> LoadMakeHuman(const MakeHumanPaths& paths, const MakeHumanOptions& options) {
  ParseResult<MakeHumanBody> r;
  auto& d = r.diagnostics;
  const auto obj = ReadFileBytes(paths.obj, options.max_bytes, d);
  if (!obj) return r;
  const auto skeleton = ReadFileBytes(paths.skeleton, options.max_bytes, d);
  if (!skeleton) return r;
  const auto sj = ParseJsonObject(*skeleton, paths.skeleton, DiagCode::kMakeHumanSkeleton, d);
  if (!sj) return r;
  const std::optional<std::string> weights_path = WeightsPath(paths, *sj, d);
  if (!weights_path) return r;
  const auto weights = ReadFileBytes(*weights_path, options.max_bytes, d);
  if (!weights) return r;
  ParseResult<MakeHumanBody> parsed = ParseMakeHuman({*obj, *skeleton, *weights, paths.obj, paths.skeleton, *weights_path}, options);
  d.Append(parsed.diagnostics);
  r.value = std::move(parsed.value);
  return r;
}

}  // namespace mocap::formats
