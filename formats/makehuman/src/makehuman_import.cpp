// SPDX-License-Identifier: MIT
// MakeHuman base mesh + .mhskel + .mhw -> Skeleton + SkinnedMesh.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "mocap/formats/makehuman.h"
#include "mocap/base/file_io.h"
#include "mocap/formats/vertex_cache.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skin/mesh_normals.h"

namespace mocap::formats {
namespace {

using Json = nlohmann::ordered_json;

SourceLocation JsonLoc(const std::string& file, const std::string& pointer) {
  SourceLocation w;
  w.file = file;
  w.json_pointer = pointer;
  return w;
}
SourceLocation FileLoc(const std::string& file) {
  SourceLocation w;
  w.file = file;
  return w;
}

// "~" and "/" are escaped in JSON pointers (RFC 6901).
std::string PointerToken(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

std::optional<Json> ReadJson(const std::string& path, uint64_t max_bytes, Diagnostics& d) {
  auto text = ReadFileBytes(path, max_bytes, d);
  if (!text) return std::nullopt;
  Json j = Json::parse(*text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    d.Error(DiagCode::kCacheFormat, FileLoc(path), "not a JSON object");
    return std::nullopt;
  }
  return j;
}

bool IsHelperGroup(const std::string& g) { return g.rfind("helper-", 0) == 0 || g.rfind("joint-", 0) == 0; }

}  // namespace

MakeHumanPaths MakeHumanFolderPaths(const std::string& folder) {
  const std::filesystem::path dir(folder);
  return {(dir / "base.obj").string(), (dir / "default.mhskel").string(), ""};
}

ParseResult<MakeHumanBody> LoadMakeHuman(const MakeHumanPaths& paths, const MakeHumanOptions& options) {
  ParseResult<MakeHumanBody> r;
  auto& d = r.diagnostics;
  auto obj = ReadObj(paths.obj, options.max_bytes);
  d.Append(obj.diagnostics);
  if (!obj.ok()) return r;
  const skin::Mesh& src = obj.value->mesh;
  const size_t nv = src.vertex_count();
  const auto skel_json = ReadJson(paths.skeleton, options.max_bytes, d);
  if (!skel_json) return r;
  const Json& sj = *skel_json;
  std::string weights_path = paths.weights;
  if (weights_path.empty()) {
    std::string name = "default_weights.mhw";
    if (sj.contains("weights_file") && sj["weights_file"].is_string()) name = sj["weights_file"].get<std::string>();
    if (name.find('/') != std::string::npos || name.find('\\') != std::string::npos || name == "..") {
      d.Error(DiagCode::kInvalidArgument, JsonLoc(paths.skeleton, "/weights_file"), "weights_file must be a plain file name");
      return r;
    }
    weights_path = (std::filesystem::path(paths.skeleton).parent_path() / name).string();
  }
  const auto weights_json = ReadJson(weights_path, options.max_bytes, d);
  if (!weights_json) return r;

  // ---- joints: mean of their vertices ----
  if (!sj.contains("bones") || !sj["bones"].is_object() || !sj.contains("joints") || !sj["joints"].is_object()) {
    d.Error(DiagCode::kCacheFormat, JsonLoc(paths.skeleton, ""), "skeleton needs 'bones' and 'joints' objects");
    return r;
  }
  std::map<std::string, Vec3> joint_pos;
  for (const auto& [name, list] : sj["joints"].items()) {
    const std::string ptr = "/joints/" + PointerToken(name);
    if (!list.is_array() || list.empty()) {
      d.Error(DiagCode::kCacheFormat, JsonLoc(paths.skeleton, ptr), "joint '" + name + "' needs a non-empty vertex list");
      return r;
    }
    Vec3 sum = Vec3::Zero();
    for (size_t i = 0; i < list.size(); ++i) {
      if (!list[i].is_number_integer() || list[i].get<int64_t>() < 0 || list[i].get<int64_t>() >= static_cast<int64_t>(nv)) {
        d.Error(DiagCode::kCacheFormat, JsonLoc(paths.skeleton, ptr + "/" + std::to_string(i)),
                "joint '" + name + "': vertex index out of range (" + std::to_string(nv) + " vertices)");
        return r;
      }
      const size_t v = list[i].get<size_t>();
      sum += Vec3(src.positions[3 * v], src.positions[3 * v + 1], src.positions[3 * v + 2]);
    }
    joint_pos[name] = sum / static_cast<double>(list.size());
  }

  // ---- bones: depth-first order from the roots ----
  struct Bone {
    std::string name, parent;
    Vec3 head, tail;
  };
  std::vector<Bone> bones;
  std::map<std::string, size_t> bone_index;
  for (const auto& [name, b] : sj["bones"].items()) {
    const std::string ptr = "/bones/" + PointerToken(name);
    if (!b.is_object() || !b.contains("head") || !b["head"].is_string() || !b.contains("tail") || !b["tail"].is_string()) {
      d.Error(DiagCode::kCacheFormat, JsonLoc(paths.skeleton, ptr), "bone '" + name + "' needs head and tail joints");
      return r;
    }
    Bone bone;
    bone.name = name;
    if (b.contains("parent") && b["parent"].is_string()) bone.parent = b["parent"].get<std::string>();
    for (const char* end : {"head", "tail"}) {
      const std::string jn = b[end].get<std::string>();
      auto it = joint_pos.find(jn);
      if (it == joint_pos.end()) {
        d.Error(DiagCode::kCacheFormat, JsonLoc(paths.skeleton, ptr + "/" + end), "unknown joint '" + jn + "'");
        return r;
      }
      (std::string(end) == "head" ? bone.head : bone.tail) = it->second;
    }
    if (bone_index.count(name)) {
      d.Error(DiagCode::kCacheFormat, JsonLoc(paths.skeleton, ptr), "duplicate bone '" + name + "'");
      return r;
    }
    bone_index[name] = bones.size();
    bones.push_back(bone);
  }
  std::vector<std::vector<size_t>> children(bones.size());
  std::vector<size_t> roots;
  for (size_t i = 0; i < bones.size(); ++i) {
    if (bones[i].parent.empty()) {
      roots.push_back(i);
      continue;
    }
    auto it = bone_index.find(bones[i].parent);
    if (it == bone_index.end()) {
      d.Error(DiagCode::kCacheFormat, JsonLoc(paths.skeleton, "/bones/" + PointerToken(bones[i].name) + "/parent"),
              "unknown parent bone '" + bones[i].parent + "'");
      return r;
    }
    children[it->second].push_back(i);
  }
  MakeHumanBody body;
  Skeleton& sk = body.skeleton;
  sk.unit = LengthUnit::kDecimeter;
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
    d.Error(DiagCode::kCacheFormat, JsonLoc(paths.skeleton, "/bones"), "bone hierarchy has a cycle");
    return r;
  }
  if (const std::string e = sk.Validate(); !e.empty()) {
    d.Error(DiagCode::kCacheFormat, JsonLoc(paths.skeleton, "/bones"), e);
    return r;
  }

  // ---- mesh: body faces (or everything), referenced vertices in order ----
  const ObjMesh& om = *obj.value;
  std::vector<uint8_t> keep(nv, options.include_helpers ? 1 : 0);
  std::vector<uint32_t> tris;
  for (size_t t = 0; t < om.triangle_group.size(); ++t) {
    if (!options.include_helpers && IsHelperGroup(om.groups[om.triangle_group[t]])) continue;
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = src.triangles[3 * t + static_cast<size_t>(c)];
      keep[v] = 1;
      tris.push_back(v);
    }
  }
  std::vector<int64_t> new_index(nv, -1);
  skin::Mesh& mesh = body.skinned.mesh;
  mesh.name = "makehuman";
  for (size_t v = 0; v < nv; ++v) {
    if (!keep[v]) continue;
    new_index[v] = static_cast<int64_t>(body.source_vertex.size());
    body.source_vertex.push_back(static_cast<uint32_t>(v));
    mesh.positions.insert(mesh.positions.end(), src.positions.begin() + static_cast<std::ptrdiff_t>(3 * v),
                          src.positions.begin() + static_cast<std::ptrdiff_t>(3 * v + 3));
    if (!src.normals.empty()) {
      mesh.normals.insert(mesh.normals.end(), src.normals.begin() + static_cast<std::ptrdiff_t>(3 * v),
                          src.normals.begin() + static_cast<std::ptrdiff_t>(3 * v + 3));
    }
    if (!src.uvs.empty()) {
      mesh.uvs.insert(mesh.uvs.end(), src.uvs.begin() + static_cast<std::ptrdiff_t>(2 * v),
                      src.uvs.begin() + static_cast<std::ptrdiff_t>(2 * v + 2));
    }
  }
  for (uint32_t v : tris) mesh.triangles.push_back(static_cast<uint32_t>(new_index[v]));
  if (mesh.normals.empty() && options.compute_normals) skin::ComputeVertexNormals(mesh);
  body.obj_vertex_count = nv;

  // ---- weights ----
  const Json& wj = *weights_json;
  if (!wj.contains("weights") || !wj["weights"].is_object()) {
    d.Error(DiagCode::kSkinWeights, JsonLoc(weights_path, "/weights"), "weights file needs a 'weights' object");
    return r;
  }
  const size_t kept = body.source_vertex.size();
  std::vector<std::vector<std::pair<uint16_t, float>>> per_vertex(kept);
  std::vector<uint8_t> bone_weighted(static_cast<size_t>(sk.joint_count()), 0);
  for (const auto& [bone, list] : wj["weights"].items()) {
    const std::string ptr = "/weights/" + PointerToken(bone);
    const auto j = sk.FindJoint(bone);
    if (!j) {
      d.Warning(DiagCode::kSkinWeights, JsonLoc(weights_path, ptr), "weights for unknown bone '" + bone + "' ignored");
      continue;
    }
    bone_weighted[static_cast<size_t>(*j)] = 1;
    if (!list.is_array()) {
      d.Error(DiagCode::kSkinWeights, JsonLoc(weights_path, ptr), "bone weights must be an array");
      return r;
    }
    for (size_t i = 0; i < list.size(); ++i) {
      const Json& e = list[i];
      if (!e.is_array() || e.size() != 2 || !e[0].is_number_integer() || !e[1].is_number()) {
        d.Error(DiagCode::kSkinWeights, JsonLoc(weights_path, ptr + "/" + std::to_string(i)), "expected [vertex, weight]");
        return r;
      }
      const int64_t v = e[0].get<int64_t>();
      if (v < 0 || v >= static_cast<int64_t>(nv)) {
        d.Error(DiagCode::kSkinWeights, JsonLoc(weights_path, ptr + "/" + std::to_string(i) + "/0"),
                "vertex " + std::to_string(v) + " out of range (" + std::to_string(nv) + " vertices)");
        return r;
      }
      const int64_t nvx = new_index[static_cast<size_t>(v)];
      if (nvx < 0) continue;  // helper vertex not kept
      per_vertex[static_cast<size_t>(nvx)].emplace_back(static_cast<uint16_t>(*j), e[1].get<float>());
    }
  }
  for (int32_t j = 0; j < sk.joint_count(); ++j) {
    if (!bone_weighted[static_cast<size_t>(j)]) body.bones_without_weights.push_back(sk.names[static_cast<size_t>(j)]);
  }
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
    d.Warning(DiagCode::kSkinWeights, JsonLoc(weights_path, "/weights"),
              std::to_string(body.weight_report.vertices_without_weights) + " kept vertices have no weights");
  }
  r.value = std::move(body);
  return r;
}

}  // namespace mocap::formats
