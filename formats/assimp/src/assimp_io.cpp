// SPDX-License-Identifier: MIT
// Assimp interchange, the loadable module mocap_assimp.so (assimp_plugin.h): aiScene <->
// canonical model. What does not need Assimp (staging the output, LoadAssimpFile and
// SaveAssimpFile) is in assimp_host.cpp, in the program.
#include "assimp_plugin.h"
#include "mocap/formats/writer_coordinates.h"

#include <assimp/DefaultIOSystem.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "mocap/skeleton/local_to_model_job.h"

namespace mocap::formats {
namespace {

Mat4 ToMat4(const aiMatrix4x4& m) {
  Mat4 out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
  return out;
}

aiMatrix4x4 ToAi(const Mat4& m) {
  return aiMatrix4x4(static_cast<ai_real>(m(0, 0)), static_cast<ai_real>(m(0, 1)), static_cast<ai_real>(m(0, 2)),
                     static_cast<ai_real>(m(0, 3)), static_cast<ai_real>(m(1, 0)), static_cast<ai_real>(m(1, 1)),
                     static_cast<ai_real>(m(1, 2)), static_cast<ai_real>(m(1, 3)), static_cast<ai_real>(m(2, 0)),
                     static_cast<ai_real>(m(2, 1)), static_cast<ai_real>(m(2, 2)), static_cast<ai_real>(m(2, 3)),
                     static_cast<ai_real>(m(3, 0)), static_cast<ai_real>(m(3, 1)), static_cast<ai_real>(m(3, 2)),
                     static_cast<ai_real>(m(3, 3)));
}

Quat FromAi(const aiQuaternion& q) { return QuatFromWXYZ(q.w, q.x, q.y, q.z).normalized(); }

// Linear (slerp) interpolation of keys at tick t, clamped. A t within `snap` ticks of a key takes
// that key (float key times that a double grid time misses by a rounding).
template <class Key, class Value, class Lerp>
Value SampleKeys(const Key* keys, unsigned count, double t, Value fallback, Lerp lerp, double snap = 0) {
  if (count == 0) return fallback;
  if (t <= keys[0].mTime || count == 1) return lerp(keys[0].mValue, keys[0].mValue, 0.0);
  if (t >= keys[count - 1].mTime) return lerp(keys[count - 1].mValue, keys[count - 1].mValue, 0.0);
  unsigned k = 0;
  unsigned hi = count - 1;
  while (hi - k > 1) {
    const unsigned mid = (k + hi) / 2;
    if (keys[mid].mTime <= t) {
      k = mid;
    } else {
      hi = mid;
    }
  }
  if (t - keys[k].mTime <= snap) return lerp(keys[k].mValue, keys[k].mValue, 0.0);
  if (keys[k + 1].mTime - t <= snap) return lerp(keys[k + 1].mValue, keys[k + 1].mValue, 0.0);
  const double dt = keys[k + 1].mTime - keys[k].mTime;
  const double u = dt > 0 ? (t - keys[k].mTime) / dt : 0.0;
  return lerp(keys[k].mValue, keys[k + 1].mValue, u);
}

// Assimp's file access during an import, confined to the input file's folder (as glTF URIs
// are): importers open other files by name (OBJ's mtllib, Collada or X references), and a name
// with "..", an absolute path or a symbolic link must not reach the rest of the machine. Only
// reading is allowed. Refused names are kept for the diagnostics.
class FolderJail : public Assimp::DefaultIOSystem {
 public:
  explicit FolderJail(const std::filesystem::path& input) {
    std::error_code ec;
    const auto absolute = std::filesystem::absolute(input, ec);
    root_ = std::filesystem::weakly_canonical(absolute.parent_path(), ec);
    input_ = std::filesystem::weakly_canonical(absolute, ec);  // may be a link to elsewhere
  }
  bool Exists(const char* file) const override {
    if (Allowed(file)) return DefaultIOSystem::Exists(file);
    if (file) refused_.push_back(file);
    return false;
  }
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    const std::string m = mode ? mode : "rb";
    if (m.find_first_of("wa+") != std::string::npos || !Allowed(file)) {
      if (file) refused_.push_back(file);
      return nullptr;
    }
    return DefaultIOSystem::Open(file, mode);
  }
  // Each refused name once, in first-refused order.
  std::vector<std::string> refused() const {
    std::vector<std::string> unique;
    for (const auto& name : refused_) {
      if (std::find(unique.begin(), unique.end(), name) == unique.end()) unique.push_back(name);
    }
    return unique;
  }

 private:
  bool Allowed(const char* file) const {
    if (!file || root_.empty()) return false;
    std::error_code ec;
    const auto target = std::filesystem::weakly_canonical(std::filesystem::absolute(file, ec), ec);
    if (ec) return false;
    if (target == input_) return true;  // the input itself, even through a symbolic link
    // Component-wise prefix test: root_/x is inside, root_x is not.
    const auto [r, t] = std::mismatch(root_.begin(), root_.end(), target.begin(), target.end());
    return r == root_.end();
  }
  std::filesystem::path root_, input_;
  mutable std::vector<std::string> refused_;  // Exists() is const in Assimp's interface
};

// The scene of `path`, read by `importer` (which owns it) inside a FolderJail; nullptr after
// an error. Files the importer was refused are warnings.
const aiScene* ReadScene(Assimp::Importer& importer, const std::string& path, const Limits& limits, Diagnostics& diag) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) {
    diag.Error(DiagCode::kIo, SourceLocation::File(path), "cannot read file: " + ec.message());
    return nullptr;
  }
  if (size > limits.max_bytes) {
    diag.Error(DiagCode::kLimitExceeded, SourceLocation::File(path), "file larger than the configured limit");
    return nullptr;
  }
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS, false);
  // Collada node names from `name`, not `id`: ids must be XML NCNames, so Assimp's exporter
  // encodes characters like ':' ("mixamorig:Hips" gets id "mixamorigwHips") and only the name
  // keeps the joint's name.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_USE_COLLADA_NAMES, true);
  auto* jail = new FolderJail(path);  // owned by the importer from here on
  importer.SetIOHandler(jail);
  const auto report_refused = [&] {
    for (const std::string& name : jail->refused()) {
      diag.Warning(DiagCode::kAssimpImport, SourceLocation::File(path),
                   "refused to open '" + name + "': outside the input file's folder (or not for reading); not read");
    }
  };
  const aiScene* scene = nullptr;
  try {
    // Importers split vertices per face corner; joining identical ones restores the mesh's
    // shared vertices (and keeps bone weights with them).
    scene = importer.ReadFile(path, aiProcess_ValidateDataStructure | aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  } catch (const std::exception& e) {
    report_refused();
    diag.Error(DiagCode::kAssimpImport, SourceLocation::File(path), std::string("assimp: ") + e.what());
    return nullptr;
  }
  report_refused();
  if (!scene || !scene->mRootNode) {
    diag.Error(DiagCode::kAssimpImport, SourceLocation::File(path), std::string("assimp: ") + importer.GetErrorString());
    return nullptr;
  }
  return scene;
}

// A number of the scene's metadata (FBX GlobalSettings), whatever its stored type.
std::optional<double> MetadataNumber(const aiScene& scene, const char* key) {
  const aiMetadata* meta = scene.mMetaData;
  if (!meta) return std::nullopt;
  for (unsigned i = 0; i < meta->mNumProperties; ++i) {
    if (std::strcmp(meta->mKeys[i].C_Str(), key) != 0 || !meta->mValues[i].mData) continue;
    const void* v = meta->mValues[i].mData;
    switch (meta->mValues[i].mType) {
      case AI_INT32: return static_cast<double>(*static_cast<const int32_t*>(v));
      case AI_UINT64: return static_cast<double>(*static_cast<const uint64_t*>(v));
      case AI_FLOAT: return static_cast<double>(*static_cast<const float*>(v));
      case AI_DOUBLE: return *static_cast<const double*>(v);
      default: return std::nullopt;
    }
  }
  return std::nullopt;
}

// FBX axis `index` (0 x, 1 y, 2 z) with `sign` (+1/-1).
std::optional<Axis> FbxAxis(std::optional<double> index, std::optional<double> sign) {
  if (!index || *index < 0 || *index > 2) return std::nullopt;
  const bool negative = sign && *sign < 0;
  return static_cast<Axis>(static_cast<int>(*index) * 2 + (negative ? 1 : 0));
}

// What the file declares about its unit and axes. Collada: Assimp applies <unit meter> and
// <up_axis> to the root node, so the scene is metres, +Y up. FBX: GlobalSettings (Assimp
// keeps the file's values and reports them as metadata): UnitScaleFactor is centimetres per
// unit; UpAxis, FrontAxis and CoordAxis with their signs give up, forward and (from
// coord x up = front) the handedness. Other formats declare nothing Assimp reports.
CoordinateSystem SceneCoordinates(const aiScene& scene, const std::string& path) {
  CoordinateSystem c;
  const FileFormat format = FormatFromPath(path);
  if (format == FileFormat::kCollada) return CoordinateSystem::Gltf();
  if (format != FileFormat::kFbx) return c;
  if (const auto cm = MetadataNumber(scene, "UnitScaleFactor"); cm && *cm > 0 && std::isfinite(*cm)) {
    c.meters_per_unit = *cm * 0.01;
    c.unit_origin = Origin::kDeclared;
  }
  const auto up = FbxAxis(MetadataNumber(scene, "UpAxis"), MetadataNumber(scene, "UpAxisSign"));
  const auto front = FbxAxis(MetadataNumber(scene, "FrontAxis"), MetadataNumber(scene, "FrontAxisSign"));
  const auto coord = FbxAxis(MetadataNumber(scene, "CoordAxis"), MetadataNumber(scene, "CoordAxisSign"));
  if (up && front && coord) {
    AxisSystem axes{*up, *front, Handedness::kRight};
    const Vec3 handed = AxisVector(*coord).cross(AxisVector(*up));
    if (axes.valid() && handed.cwiseAbs() == AxisVector(*front).cwiseAbs()) {
      axes.handedness = handed == AxisVector(*front) ? Handedness::kRight : Handedness::kLeft;
      c.axes = axes;
      c.axes_origin = Origin::kDeclared;
    }
  }
  return c;
}

// What mocap's FBX writer records as user properties (Assimp keeps them as node metadata):
// "mocap_end_site" on End Sites, "mocap_channels" with a joint's channel names.
bool IsMarkedEndSite(const aiNode& node) {
  bool flag = false;
  return node.mNumChildren == 0 && node.mMetaData && node.mMetaData->Get("mocap_end_site", flag) && flag;
}

std::vector<std::string> RecordedChannels(const aiNode& node) {
  aiString text;
  std::vector<std::string> names;
  if (!node.mMetaData || !node.mMetaData->Get("mocap_channels", text)) return names;
  std::string word;
  for (const char* c = text.C_Str(); ; ++c) {
    if (*c == ' ' || *c == '\0') {
      if (!word.empty()) names.push_back(word);
      word.clear();
      if (*c == '\0') break;
    } else {
      word.push_back(*c);
    }
  }
  return names;
}

// Joints: every node, depth-first over the node tree (iterative), but leaves marked as End Sites
// (of a joint), which become End Sites. `by_name`: node name (as written) -> joint; `channels`:
// per joint, the recorded channel names. False after an error.
bool AddJoints(const aiScene& scene, const std::string& path, const Limits& limits, Skeleton& skeleton,
               std::map<std::string, int32_t>& by_name, std::vector<std::vector<std::string>>& channels,
               Diagnostics& diag) {
  std::set<std::string> used;
  std::vector<std::pair<const aiNode*, int32_t>> stack = {{scene.mRootNode, -1}};
  while (!stack.empty()) {
    const auto [node, parent] = stack.back();
    stack.pop_back();
    if (parent >= 0 && IsMarkedEndSite(*node)) {
      const aiMatrix4x4& m = node->mTransformation;
      skeleton.end_sites.push_back(EndSite{parent, Vec3(m.a4, m.b4, m.c4), node->mName.C_Str()});
      continue;
    }
    if (static_cast<uint32_t>(skeleton.joint_count()) >= limits.max_joints) {
      diag.Error(DiagCode::kLimitExceeded, SourceLocation::File(path), "more nodes than the joint limit");
      return false;
    }
    std::string name = node->mName.C_Str();
    if (name.empty() || used.count(name)) {
      std::string fresh = "node_" + std::to_string(skeleton.joint_count());
      while (used.count(fresh)) fresh += "_";
      diag.Warning(DiagCode::kAssimpImport, SourceLocation::File(path),
                   (name.empty() ? std::string("unnamed node") : "duplicate node name '" + name + "'") + " renamed '" + fresh + "'");
      name = fresh;
    }
    used.insert(name);
    Transform rest;
    // 1e-4, looser than the glTF reader's 1e-5: these are float32 products of Assimp's
    // importers (FBX pivot chains, Collada transform stacks), not values as written.
    if (DecomposeTrs(ToMat4(node->mTransformation), 1e-4, rest) != TrsFit::kExact) {
      diag.Warning(DiagCode::kLossy, SourceLocation::File(path), "node '" + name + "' transform has shear; nearest TRS kept");
    }
    const int32_t j = skeleton.AddJoint(name, parent, rest);
    by_name.emplace(node->mName.C_Str(), j);
    channels.push_back(RecordedChannels(*node));
    for (unsigned c = node->mNumChildren; c-- > 0;) stack.push_back({node->mChildren[c], j});
  }
  return true;
}

// Seconds to the last key of any channel (or mDuration, if later).
double DurationSeconds(const aiAnimation& anim, double ticks_per_second) {
  double duration_ticks = anim.mDuration;
  for (unsigned c = 0; c < anim.mNumChannels; ++c) {
    const aiNodeAnim* ch = anim.mChannels[c];
    if (ch->mNumPositionKeys) duration_ticks = std::max(duration_ticks, ch->mPositionKeys[ch->mNumPositionKeys - 1].mTime);
    if (ch->mNumRotationKeys) duration_ticks = std::max(duration_ticks, ch->mRotationKeys[ch->mNumRotationKeys - 1].mTime);
    if (ch->mNumScalingKeys) duration_ticks = std::max(duration_ticks, ch->mScalingKeys[ch->mNumScalingKeys - 1].mTime);
  }
  return std::max(0.0, duration_ticks / ticks_per_second);
}

// The uniform grid an animation is sampled on: its own key grid when every key of every
// channel lies on one (DetectKeyGrid), else `fallback` from 0 s.
struct SampleGrid {
  double start_s = 0, frame_time_s = 0, snap_s = 0;
  FrameRate rate;
};

SampleGrid GridOf(const aiAnimation& anim, double tps, const std::optional<FrameRate>& forced) {
  SampleGrid out;
  out.rate = forced ? *forced : FrameRate::Rational(30, 1);
  out.frame_time_s = out.rate.frame_time_s();
  if (forced) return out;
  std::vector<double> times;
  for (unsigned c = 0; c < anim.mNumChannels; ++c) {
    const aiNodeAnim* ch = anim.mChannels[c];
    for (unsigned k = 0; k < ch->mNumPositionKeys; ++k) times.push_back(ch->mPositionKeys[k].mTime / tps);
    for (unsigned k = 0; k < ch->mNumRotationKeys; ++k) times.push_back(ch->mRotationKeys[k].mTime / tps);
    for (unsigned k = 0; k < ch->mNumScalingKeys; ++k) times.push_back(ch->mScalingKeys[k].mTime / tps);
  }
  // Importers keep key times as float32 (Collada text parsed to ai_real) and may scale them to
  // ticks in float32 once more: two roundings of 2^-24 each.
  const std::optional<KeyGrid> grid = DetectKeyGrid(std::move(times), 0x1p-23);
  if (!grid || grid->rate.fps() > 1000) return out;
  out.rate = grid->rate;
  out.frame_time_s = grid->step_s;
  out.snap_s = grid->tolerance_s;
  out.start_s = grid->origin_s;
  return out;
}

// Channel `ch` sampled into joint j of `clip` (frame f at the grid time, clamped to the duration).
void SampleChannel(const aiNodeAnim& ch, int32_t j, const Transform& rest, const SampleGrid& grid, double duration_s,
                   double tps, Clip& clip) {
  if (ch.mNumPositionKeys) clip.translation_animated[static_cast<size_t>(j)] = 1;
  auto lerp3 = [](const aiVector3D& p, const aiVector3D& q, double u) {
    return Vec3(p.x + (q.x - p.x) * u, p.y + (q.y - p.y) * u, p.z + (q.z - p.z) * u);
  };
  auto slerp = [](const aiQuaternion& p, const aiQuaternion& q, double u) { return FromAi(p).slerp(u, FromAi(q)); };
  for (int64_t f = 0; f < clip.frame_count; ++f) {
    const double ticks = std::min(grid.start_s + static_cast<double>(f) * grid.frame_time_s, duration_s) * tps;
    const double snap = grid.snap_s * tps;
    const size_t i = clip.index(f, j);
    clip.translation_key(f, j) = SampleKeys(ch.mPositionKeys, ch.mNumPositionKeys, ticks, rest.translation, lerp3, snap);
    clip.rotations[i] = SampleKeys(ch.mRotationKeys, ch.mNumRotationKeys, ticks, rest.rotation, slerp, snap);
    if (clip.has_scales()) {
      clip.scales[i] = SampleKeys(ch.mScalingKeys, ch.mNumScalingKeys, ticks, rest.scale, lerp3, snap);
    }
  }
}

// Animation a sampled uniformly (GridOf); nullopt (with an error) when too long.
std::optional<Clip> SampleAnimation(const aiAnimation& anim, unsigned a, const std::optional<FrameRate>& rate,
                                    const Skeleton& skeleton, const std::map<std::string, int32_t>& by_name,
                                    const std::string& path, const Limits& limits, Diagnostics& diag) {
  const double tps = anim.mTicksPerSecond > 0 ? anim.mTicksPerSecond : 25.0;
  const SampleGrid grid = GridOf(anim, tps, rate);
  const double duration_s = DurationSeconds(anim, tps);
  const double span = (duration_s - grid.start_s) / grid.frame_time_s;
  const int64_t frames = static_cast<int64_t>(std::abs(span - std::round(span)) < 1e-2 ? std::round(span) : std::ceil(span)) + 1;
  if (!std::isfinite(span) || static_cast<uint64_t>(frames) * static_cast<uint64_t>(skeleton.joint_count()) > limits.max_values) {
    diag.Error(DiagCode::kLimitExceeded, SourceLocation::File(path), "animation too long to sample");
    return std::nullopt;
  }
  Clip clip = Clip::AtRest(skeleton, frames, grid.frame_time_s);
  clip.rate = grid.rate;
  clip.start_time_s = grid.start_s;
  clip.name = anim.mName.length ? anim.mName.C_Str() : "animation_" + std::to_string(a);
  bool scaled = false;
  for (const auto& rest : skeleton.rest_local) scaled = scaled || rest.scale != Vec3::Ones();
  for (unsigned c = 0; c < anim.mNumChannels; ++c) scaled = scaled || anim.mChannels[c]->mNumScalingKeys > 0;
  if (scaled) {
    clip.scales.resize(clip.rotations.size());
    for (int64_t f = 0; f < frames; ++f) {
      for (int32_t j = 0; j < clip.joint_count; ++j) clip.scales[clip.index(f, j)] = skeleton.rest_local[static_cast<size_t>(j)].scale;
    }
  }
  for (unsigned c = 0; c < anim.mNumChannels; ++c) {
    const aiNodeAnim* ch = anim.mChannels[c];
    const auto it = by_name.find(ch->mNodeName.C_Str());
    if (it == by_name.end()) {
      diag.Warning(DiagCode::kAssimpImport, SourceLocation::File(path), std::string("channel for unknown node '") + ch->mNodeName.C_Str() + "' ignored");
      continue;
    }
    SampleChannel(*ch, it->second, skeleton.rest_local[static_cast<size_t>(it->second)], grid, duration_s, tps, clip);
  }
  clip.MakeHemisphereContinuous();
  return clip;
}

// A mesh with bones as a SkinnedMesh; nullopt (with a warning) when a bone names no node.
std::optional<skin::SkinnedMesh> SkinnedMeshOf(const aiMesh& mesh, const std::map<std::string, int32_t>& by_name,
                                               const std::string& path, Diagnostics& diag) {
  skin::SkinnedMesh sm;
  sm.mesh.name = mesh.mName.C_Str();
  const unsigned v = mesh.mNumVertices;
  for (unsigned i = 0; i < v; ++i) {
    sm.mesh.positions.insert(sm.mesh.positions.end(), {static_cast<float>(mesh.mVertices[i].x), static_cast<float>(mesh.mVertices[i].y),
                                                       static_cast<float>(mesh.mVertices[i].z)});
    if (mesh.mNormals) {
      sm.mesh.normals.insert(sm.mesh.normals.end(), {static_cast<float>(mesh.mNormals[i].x), static_cast<float>(mesh.mNormals[i].y),
                                                     static_cast<float>(mesh.mNormals[i].z)});
    }
  }
  for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
    if (mesh.mFaces[f].mNumIndices != 3) continue;
    for (int k = 0; k < 3; ++k) sm.mesh.triangles.push_back(mesh.mFaces[f].mIndices[k]);
  }
  std::vector<std::vector<std::pair<uint16_t, float>>> per_vertex(v);
  for (unsigned b = 0; b < mesh.mNumBones; ++b) {
    const aiBone* bone = mesh.mBones[b];
    const auto it = by_name.find(bone->mName.C_Str());
    if (it == by_name.end() || b > 65535) {
      diag.Warning(DiagCode::kAssimpImport, SourceLocation::File(path), std::string("bone '") + bone->mName.C_Str() + "' has no node; mesh skipped");
      return std::nullopt;
    }
    sm.binding.joints.push_back(it->second);
    sm.binding.inverse_bind.push_back(ToMat4(bone->mOffsetMatrix));
    for (unsigned w = 0; w < bone->mNumWeights; ++w) {
      const aiVertexWeight& vw = bone->mWeights[w];
      if (vw.mVertexId < v && vw.mWeight > 0) per_vertex[vw.mVertexId].emplace_back(static_cast<uint16_t>(b), vw.mWeight);
    }
  }
  sm.binding.influences = skin::InfluencesFromLists(per_vertex);
  return sm;
}

}  // namespace

ParseResult<AssimpScene> ImportWithAssimp(const std::string& path, const AssimpImportOptions& options) {
  ParseResult<AssimpScene> result;
  Diagnostics& diag = result.diagnostics;
  Assimp::Importer importer;
  const aiScene* scene = ReadScene(importer, path, options.limits, diag);
  if (!scene) return result;
  AssimpScene out;
  std::map<std::string, int32_t> by_name;
  if (!AddJoints(*scene, path, options.limits, out.skeleton, by_name, out.channels, diag)) return result;
  out.skeleton.coords = SceneCoordinates(*scene, path);
  for (unsigned a = 0; a < scene->mNumAnimations; ++a) {
    std::optional<Clip> clip = SampleAnimation(*scene->mAnimations[a], a, options.sample_rate, out.skeleton, by_name,
                                               path, options.limits, diag);
    if (!clip) return result;
    out.animation_names.push_back(clip->name);
    out.clips.push_back(std::move(*clip));
  }
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    if (!scene->mMeshes[m]->HasBones()) continue;
    if (auto sm = SkinnedMeshOf(*scene->mMeshes[m], by_name, path, diag)) out.skinned_meshes.push_back(std::move(*sm));
  }
  if (options.strict) diag.PromoteWarnings();
  if (!diag.HasErrors()) result.value = std::move(out);
  return result;
}

namespace {

// One aiNode per joint (rest transform), end sites as leaf nodes, and the wrapper root
// "mocap_root" above the skeleton's roots and one node per mesh (mesh m at node m).
aiNode* BuildNodeTree(const Skeleton& skeleton, std::span<const skin::SkinnedMesh> skinned_meshes,
                      std::vector<aiNode*>& mesh_nodes) {
  const int32_t joints = skeleton.joint_count();
  std::vector<aiNode*> nodes(static_cast<size_t>(joints));
  for (int32_t j = 0; j < joints; ++j) {
    nodes[static_cast<size_t>(j)] = new aiNode(skeleton.names[static_cast<size_t>(j)]);
    nodes[static_cast<size_t>(j)]->mTransformation = ToAi(skeleton.rest_local[static_cast<size_t>(j)].ToMatrix());
  }
  std::vector<std::vector<aiNode*>> children(static_cast<size_t>(joints));
  std::vector<aiNode*> top;
  for (int32_t j = 0; j < joints; ++j) {
    const int32_t p = skeleton.parents[static_cast<size_t>(j)];
    if (p < 0) {
      top.push_back(nodes[static_cast<size_t>(j)]);
    } else {
      children[static_cast<size_t>(p)].push_back(nodes[static_cast<size_t>(j)]);
    }
  }
  // Node names stay unique (importers that go by name, Assimp's Collada reader among them, need
  // that): an end site named like a joint (an ASF bone's end carries the bone's name) gets "_end".
  std::set<std::string> used(skeleton.names.begin(), skeleton.names.end());
  used.insert("mocap_root");
  for (const EndSite& site : skeleton.end_sites) {
    std::string name = site.name.empty() ? skeleton.names[static_cast<size_t>(site.parent)] + "_end" : site.name;
    while (used.count(name)) name += "_end";
    used.insert(name);
    auto* leaf = new aiNode(name);
    Transform t;
    t.translation = site.offset;
    leaf->mTransformation = ToAi(t.ToMatrix());
    children[static_cast<size_t>(site.parent)].push_back(leaf);
  }
  auto attach = [](aiNode* parent, const std::vector<aiNode*>& kids) {
    if (kids.empty()) return;
    parent->mNumChildren = static_cast<unsigned>(kids.size());
    parent->mChildren = new aiNode*[kids.size()];
    for (size_t k = 0; k < kids.size(); ++k) {
      parent->mChildren[k] = kids[k];
      kids[k]->mParent = parent;
    }
  };
  for (int32_t j = 0; j < joints; ++j) attach(nodes[static_cast<size_t>(j)], children[static_cast<size_t>(j)]);
  // Mesh nodes hang under the scene root.
  for (size_t m = 0; m < skinned_meshes.size(); ++m) {
    auto* node = new aiNode(skinned_meshes[m].mesh.name.empty() ? "mesh_" + std::to_string(m) : skinned_meshes[m].mesh.name);
    node->mNumMeshes = 1;
    node->mMeshes = new unsigned[1]{static_cast<unsigned>(m)};
    mesh_nodes.push_back(node);
  }
  // Always a wrapper root: Assimp's Collada exporter drops the root node's own transform.
  aiNode* root = new aiNode("mocap_root");
  top.insert(top.end(), mesh_nodes.begin(), mesh_nodes.end());
  attach(root, top);
  return root;
}

// Bone k of `sm`: its joint's name, offset matrix and vertex weights.
aiBone* BoneOf(const skin::SkinnedMesh& sm, size_t k, const Skeleton& skeleton, const std::vector<Mat4>& rest) {
  const auto& b = sm.binding;
  auto* bone = new aiBone();
  bone->mName = aiString(skeleton.names[static_cast<size_t>(b.joints[k])]);
  bone->mOffsetMatrix = ToAi(b.inverse_bind.size() == b.joints.size() ? Mat4(b.inverse_bind[k])
                                                                    : Mat4(rest[static_cast<size_t>(b.joints[k])].inverse()));
  std::vector<aiVertexWeight> weights;
  for (size_t vi = 0; vi + 1 < b.influences.offsets.size(); ++vi) {
    for (uint32_t i = b.influences.offsets[vi]; i < b.influences.offsets[vi + 1]; ++i) {
      if (b.influences.joints[i] == k) weights.emplace_back(static_cast<unsigned>(vi), b.influences.weights[i]);
    }
  }
  bone->mNumWeights = static_cast<unsigned>(weights.size());
  bone->mWeights = new aiVertexWeight[weights.size() ? weights.size() : 1];
  std::copy(weights.begin(), weights.end(), bone->mWeights);
  return bone;
}

aiMesh* MeshOf(const skin::SkinnedMesh& sm, const aiString& name, const Skeleton& skeleton) {
  auto* mesh = new aiMesh();
  mesh->mName = name;
  mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  const unsigned v = static_cast<unsigned>(sm.mesh.vertex_count());
  mesh->mNumVertices = v;
  mesh->mVertices = new aiVector3D[v];
  for (unsigned i = 0; i < v; ++i) mesh->mVertices[i] = aiVector3D(sm.mesh.positions[i * 3], sm.mesh.positions[i * 3 + 1], sm.mesh.positions[i * 3 + 2]);
  if (!sm.mesh.normals.empty()) {
    mesh->mNormals = new aiVector3D[v];
    for (unsigned i = 0; i < v; ++i) mesh->mNormals[i] = aiVector3D(sm.mesh.normals[i * 3], sm.mesh.normals[i * 3 + 1], sm.mesh.normals[i * 3 + 2]);
  }
  const unsigned faces = static_cast<unsigned>(sm.mesh.triangle_count());
  mesh->mNumFaces = faces;
  mesh->mFaces = new aiFace[faces];
  for (unsigned f = 0; f < faces; ++f) {
    mesh->mFaces[f].mNumIndices = 3;
    mesh->mFaces[f].mIndices = new unsigned[3]{sm.mesh.triangles[f * 3], sm.mesh.triangles[f * 3 + 1], sm.mesh.triangles[f * 3 + 2]};
  }
  const auto rest = RestModelTransforms(skeleton);
  mesh->mNumBones = static_cast<unsigned>(sm.binding.joints.size());
  mesh->mBones = new aiBone*[sm.binding.joints.size()];
  for (size_t k = 0; k < sm.binding.joints.size(); ++k) mesh->mBones[k] = BoneOf(sm, k, skeleton, rest);
  return mesh;
}

// Clip c as an animation: every joint keyed at every frame, times in seconds.
aiAnimation* AnimationOf(const Clip& clip, size_t c, const Skeleton& skeleton) {
  const int32_t joints = skeleton.joint_count();
  auto* anim = new aiAnimation();
  anim->mName = aiString(clip.name.empty() ? "clip_" + std::to_string(c) : clip.name);
  // Key times in seconds with 1 tick per second: Assimp's Collada exporter writes mTime as
  // seconds whatever mTicksPerSecond says, so this is the one unit every exporter agrees on.
  anim->mTicksPerSecond = 1.0;
  anim->mDuration = static_cast<double>(std::max<int64_t>(clip.frame_count - 1, 0)) * clip.frame_time_s;
  anim->mNumChannels = static_cast<unsigned>(joints);
  anim->mChannels = new aiNodeAnim*[static_cast<size_t>(joints)];
  const unsigned frames = static_cast<unsigned>(clip.frame_count);
  for (int32_t j = 0; j < joints; ++j) {
    auto* ch = new aiNodeAnim();
    anim->mChannels[j] = ch;
    ch->mNodeName = aiString(skeleton.names[static_cast<size_t>(j)]);
    ch->mNumPositionKeys = ch->mNumRotationKeys = ch->mNumScalingKeys = frames;
    ch->mPositionKeys = new aiVectorKey[frames];
    ch->mRotationKeys = new aiQuatKey[frames];
    ch->mScalingKeys = new aiVectorKey[frames];
    for (unsigned f = 0; f < frames; ++f) {
      const Transform t = clip.Local(f, j);
      const double time_s = static_cast<double>(f) * clip.frame_time_s;
      ch->mPositionKeys[f] = aiVectorKey(time_s, aiVector3D(static_cast<ai_real>(t.translation.x()), static_cast<ai_real>(t.translation.y()),
                                                      static_cast<ai_real>(t.translation.z())));
      const Quat q = t.rotation.normalized();
      ch->mRotationKeys[f] = aiQuatKey(time_s, aiQuaternion(static_cast<ai_real>(q.w()), static_cast<ai_real>(q.x()),
                                                     static_cast<ai_real>(q.y()), static_cast<ai_real>(q.z())));
      ch->mScalingKeys[f] = aiVectorKey(time_s, aiVector3D(static_cast<ai_real>(t.scale.x()), static_cast<ai_real>(t.scale.y()),
                                                     static_cast<ai_real>(t.scale.z())));
    }
  }
  return anim;
}

}  // namespace

Diagnostics ExportToStagedPath(const std::string& path, const std::string& temporary, const std::string& format_id,
                               const Skeleton& skeleton_in, std::span<const Clip> clips_in,
                               std::span<const skin::SkinnedMesh> skinned_meshes_in) {
  Diagnostics diag;
  // Written in what Assimp's exporters declare for an untransformed root: Collada <unit
  // meter="1"> and Y_UP; FBX UnitScaleFactor 1 (centimetres), Y up, Z front, X coord. Other
  // coordinates are converted first.
  CoordinateSystem declared = CoordinateSystem::Gltf();
  if (format_id == "fbx" || format_id == "fbxa") declared.meters_per_unit = 0.01;
  const std::optional<RigInCoordinates> converted =
      ToWriterCoordinates(skeleton_in, clips_in, skinned_meshes_in, declared, format_id.c_str(), path, diag);
  const Skeleton& skeleton = converted ? converted->skeleton : skeleton_in;
  const std::span<const Clip> clips = converted ? std::span<const Clip>(converted->clips) : clips_in;
  const std::span<const skin::SkinnedMesh> skinned_meshes =
      converted ? std::span<const skin::SkinnedMesh>(converted->meshes) : skinned_meshes_in;
  if (const std::string problem = skeleton.Validate(); !problem.empty() || skeleton.joint_count() == 0) {
    diag.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "invalid skeleton: " + (problem.empty() ? "no joints" : problem));
    return diag;
  }
  auto scene = std::make_unique<aiScene>();
  std::vector<aiNode*> mesh_nodes;
  scene->mRootNode = BuildNodeTree(skeleton, skinned_meshes, mesh_nodes);
  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial*[1]{new aiMaterial()};
  if (!skinned_meshes.empty()) {
    scene->mNumMeshes = static_cast<unsigned>(skinned_meshes.size());
    scene->mMeshes = new aiMesh*[skinned_meshes.size()];
    for (size_t m = 0; m < skinned_meshes.size(); ++m) scene->mMeshes[m] = MeshOf(skinned_meshes[m], mesh_nodes[m]->mName, skeleton);
  }
  if (!clips.empty()) {
    scene->mNumAnimations = static_cast<unsigned>(clips.size());
    scene->mAnimations = new aiAnimation*[clips.size()];
    for (size_t c = 0; c < clips.size(); ++c) scene->mAnimations[c] = AnimationOf(clips[c], c, skeleton);
  }
  Assimp::Exporter exporter;
  aiReturn status = aiReturn_FAILURE;
  try {
    status = exporter.Export(scene.get(), format_id, temporary);
  } catch (const std::exception& e) {
    diag.Error(DiagCode::kAssimpExport, SourceLocation::File(path), std::string("assimp: ") + e.what());
    return diag;
  }
  if (status != aiReturn_SUCCESS) {
    diag.Error(DiagCode::kAssimpExport, SourceLocation::File(path), std::string("assimp export '") + format_id + "': " + exporter.GetErrorString());
    return diag;
  }
  return diag;
}

namespace {

constexpr AssimpPluginTable kTable{{kAssimpPluginAbi, MOCAP_PLUGIN_VERSION}, &ImportWithAssimp, &ExportToStagedPath};

}  // namespace
}  // namespace mocap::formats

MOCAP_PLUGIN_ENTRY(assimp) { return &mocap::formats::kTable; }

