// SPDX-License-Identifier: MIT
// glTF evaluation at arbitrary times (spec sampler semantics), skinning of primitives, the
// canonical mapping into Skeleton + Clip + skinned meshes, and LoadGltfFile.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "mocap/formats/gltf.h"
#include "mocap/skin/skinner.h"
#include "mocap/skin/skinning_jobs.h"

namespace mocap::formats {
namespace {

struct NodeTrs {
  Transform trs;
  bool use_matrix = false;
};

// Index k of the segment [times[k], times[k+1]) containing t, and the local parameter u.
// Returns false when t clamps to a single key (then k is that key).
bool Segment(const std::vector<double>& times, double t, size_t& k, double& u, double& dt) {
  const size_t n = times.size();
  if (n == 1 || t <= times.front()) {
    k = 0;
    return false;
  }
  if (t >= times.back()) {
    k = n - 1;
    return false;
  }
  k = static_cast<size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
  dt = times[k + 1] - times[k];
  u = (t - times[k]) / dt;
  return true;
}

Quat NormalizedQuat(const double* v) {
  Quat q = QuatFromXYZW(v[0], v[1], v[2], v[3]);
  const double n = q.norm();
  return n > 0 ? Quat(q.coeffs() / n) : QuatIdentity();
}

// Evaluates `track` at t into `out` (track.components values; rotations normalized).
void EvaluateTrack(const GltfTrack& track, double t, double* out) {
  const size_t c = static_cast<size_t>(track.components);
  const bool cubic = track.interpolation == GltfInterpolation::kCubicSpline;
  const size_t stride = cubic ? 3 * c : c;
  const size_t value_offset = cubic ? c : 0;
  size_t k = 0;
  double u = 0;
  double dt = 0;
  const bool between = Segment(track.times, t, k, u, dt);
  const double* a = track.values.data() + k * stride + value_offset;
  if (!between || track.interpolation == GltfInterpolation::kStep) {
    for (size_t i = 0; i < c; ++i) out[i] = a[i];
  } else if (!cubic) {
    const double* b = track.values.data() + (k + 1) * stride;
    if (track.path == GltfPath::kRotation) {
      const Quat q = NormalizedQuat(a).slerp(u, NormalizedQuat(b));
      for (size_t i = 0; i < 4; ++i) out[i] = q.coeffs()[static_cast<Eigen::Index>(i)];
      return;
    }
    for (size_t i = 0; i < c; ++i) out[i] = a[i] + (b[i] - a[i]) * u;
  } else {
    const double* out_tangent = track.values.data() + k * stride + 2 * c;
    const double* b = track.values.data() + (k + 1) * stride + c;
    const double* in_tangent = track.values.data() + (k + 1) * stride;
    const double u2 = u * u;
    const double u3 = u2 * u;
    const double h00 = 2 * u3 - 3 * u2 + 1;
    const double h10 = u3 - 2 * u2 + u;
    const double h01 = -2 * u3 + 3 * u2;
    const double h11 = u3 - u2;
    for (size_t i = 0; i < c; ++i) {
      out[i] = h00 * a[i] + h10 * dt * out_tangent[i] + h01 * b[i] + h11 * dt * in_tangent[i];
    }
  }
  if (track.path == GltfPath::kRotation) {
    const Quat q = NormalizedQuat(out);
    for (size_t i = 0; i < 4; ++i) out[i] = q.coeffs()[static_cast<Eigen::Index>(i)];
  }
}

// Rest weights of node n's mesh instance: node weights, else the first primitive's defaults.
std::vector<double> RestWeights(const GltfAsset& asset, const GltfNode& node) {
  if (!node.weights.empty()) return node.weights;
  for (const auto& p : asset.primitives) {
    if (p.mesh == node.mesh) return {p.geometry.morph_default_weights.begin(), p.geometry.morph_default_weights.end()};
  }
  return {};
}

// t, or the key of `times` nearest to t when it lies within `snap_s` (float32 key times that
// a double grid time misses by a rounding).
double SnapToKey(const std::vector<double>& times, double t, double snap_s) {
  if (snap_s <= 0 || times.empty()) return t;
  const auto after = std::lower_bound(times.begin(), times.end(), t);
  double best = t;
  double best_distance = snap_s;
  if (after != times.end() && *after - t <= best_distance) {
    best = *after;
    best_distance = *after - t;
  }
  if (after != times.begin() && t - *(after - 1) <= best_distance) best = *(after - 1);
  return best;
}

// Rest TRS of every node with animation `animation` applied at t (each track at its key when
// t lies within `snap_s` of one).
void SampleTrs(const GltfAsset& asset, int32_t animation, double t, std::vector<NodeTrs>& trs,
               std::vector<std::vector<double>>* weights, double snap_s = 0) {
  const size_t n = asset.nodes.size();
  trs.resize(n);
  for (size_t i = 0; i < n; ++i) {
    trs[i].trs = asset.nodes[i].rest;
    trs[i].use_matrix = asset.nodes[i].has_matrix;
  }
  if (weights) {
    weights->assign(n, {});
    for (size_t i = 0; i < n; ++i) {
      if (asset.nodes[i].mesh >= 0) (*weights)[i] = RestWeights(asset, asset.nodes[i]);
    }
  }
  if (animation < 0 || static_cast<size_t>(animation) >= asset.animations.size()) return;
  std::vector<double> value;
  for (const GltfTrack& track : asset.animations[static_cast<size_t>(animation)].tracks) {
    value.resize(static_cast<size_t>(track.components));
    EvaluateTrack(track, SnapToKey(track.times, t, snap_s), value.data());
    Transform& x = trs[static_cast<size_t>(track.node)].trs;
    switch (track.path) {
      case GltfPath::kTranslation: x.translation = Vec3(value[0], value[1], value[2]); break;
      case GltfPath::kRotation: x.rotation = QuatFromXYZW(value[0], value[1], value[2], value[3]); break;
      case GltfPath::kScale: x.scale = Vec3(value[0], value[1], value[2]); break;
      case GltfPath::kWeights:
        if (weights) (*weights)[static_cast<size_t>(track.node)] = value;
        break;
    }
  }
}

// world_from_node for every node. Not LocalToModelJob: glTF nodes come in any order (parents
// need not precede children, hence the topological order) and a `matrix` node may shear, so
// the locals are matrices, not TRS. SampleNodeWorld and SkinPrimitiveVertices both pose here.
void WorldFromLocal(const GltfAsset& asset, const std::vector<Mat4>& local, Mat4* world) {
  for (int32_t n : asset.topological_order) {
    const int32_t p = asset.nodes[static_cast<size_t>(n)].parent;
    world[n] = p < 0 ? local[static_cast<size_t>(n)] : Mat4(world[p] * local[static_cast<size_t>(n)]);
  }
}

std::vector<int32_t> DepthFirstOrder(const GltfAsset& asset) {
  std::vector<int32_t> order;
  order.reserve(asset.nodes.size());
  std::vector<int32_t> stack;
  for (size_t r = 0; r < asset.nodes.size(); ++r) {
    if (asset.nodes[r].parent >= 0) continue;
    stack.push_back(static_cast<int32_t>(r));
    while (!stack.empty()) {
      const int32_t n = stack.back();
      stack.pop_back();
      order.push_back(n);
      const auto& children = asset.nodes[static_cast<size_t>(n)].children;
      for (auto it = children.rbegin(); it != children.rend(); ++it) stack.push_back(*it);
    }
  }
  return order;
}

}  // namespace

void SampleNodeLocal(const GltfAsset& asset, int32_t animation, double t, std::vector<Mat4>& local,
                     std::vector<std::vector<double>>* morph_weights) {
  std::vector<NodeTrs> trs;
  SampleTrs(asset, animation, t, trs, morph_weights);
  local.resize(trs.size());
  for (size_t i = 0; i < trs.size(); ++i) {
    local[i] = trs[i].use_matrix ? asset.nodes[i].matrix : trs[i].trs.ToMatrix();
  }
}

std::vector<Mat4> SampleNodeWorld(const GltfAsset& asset, int32_t animation, std::span<const double> times) {
  const size_t n = asset.nodes.size();
  std::vector<Mat4> out(times.size() * n);
  std::vector<Mat4> local;
  for (size_t i = 0; i < times.size(); ++i) {
    SampleNodeLocal(asset, animation, times[i], local);
    WorldFromLocal(asset, local, out.data() + i * n);
  }
  return out;
}

std::optional<Quat> WorldRotation(const Mat4& world_from_node) {
  // No orthogonalization (an infinite tolerance), as three.js: a sheared world matrix gives the
  // rotation of its normalized columns, which is what the oracles hold.
  Transform trs;
  if (DecomposeTrs(world_from_node, std::numeric_limits<double>::infinity(), trs) == TrsFit::kZeroScale) {
    return std::nullopt;
  }
  return trs.rotation;
}

namespace {

// The primitive `primitive_index` of the mesh of `node`; nullptr if there is none.
const GltfPrimitive* PrimitiveOf(const GltfAsset& asset, const GltfNode& node, int32_t primitive_index) {
  const GltfPrimitive* found = nullptr;
  for (const auto& p : asset.primitives) {
    if (p.mesh == node.mesh && p.primitive == primitive_index) found = &p;
  }
  return found;
}

// The requested vertices of `prim` as a mesh of their own (positions with the morph targets
// applied), bound to `skin` with skin joints = node indices. False if a vertex is out of range.
bool SelectVertices(const GltfPrimitive& prim, const GltfSkin& skin, const std::vector<double>& morph,
                    std::span<const int32_t> vertices, skin::SkinnedMesh& out) {
  const skin::Mesh& geometry = prim.geometry;
  const skin::VariableInfluences& inf = prim.influences;
  out.binding.joints = skin.joints;
  out.binding.inverse_bind = skin.inverse_bind;
  out.binding.influences.offsets.assign(1, 0);
  for (int32_t v : vertices) {
    if (v < 0 || static_cast<size_t>(v) >= geometry.vertex_count()) return false;
    const size_t vi = static_cast<size_t>(v);
    Vec3 p(geometry.positions[vi * 3], geometry.positions[vi * 3 + 1], geometry.positions[vi * 3 + 2]);
    for (size_t m = 0; m < geometry.morph_position_deltas.size() && m < morph.size(); ++m) {
      const auto& d = geometry.morph_position_deltas[m];
      p += morph[m] * Vec3(d[vi * 3], d[vi * 3 + 1], d[vi * 3 + 2]);
    }
    for (int c = 0; c < 3; ++c) out.mesh.positions.push_back(static_cast<float>(p[c]));
    for (uint32_t i = inf.offsets[vi]; i < inf.offsets[vi + 1]; ++i) {
      out.binding.influences.joints.push_back(inf.joints[i]);
      out.binding.influences.weights.push_back(inf.weights[i]);
    }
    out.binding.influences.offsets.push_back(static_cast<uint32_t>(out.binding.influences.joints.size()));
  }
  return true;
}

}  // namespace

bool SkinPrimitiveVertices(const GltfAsset& asset, int32_t animation, double t, int32_t skin_node,
                           int32_t primitive_index, std::span<const int32_t> vertices, std::vector<Vec3>& out) {
  if (skin_node < 0 || static_cast<size_t>(skin_node) >= asset.nodes.size()) return false;
  const GltfNode& node = asset.nodes[static_cast<size_t>(skin_node)];
  if (node.skin < 0 || node.mesh < 0) return false;
  const GltfPrimitive* prim = PrimitiveOf(asset, node, primitive_index);
  if (!prim || prim->influence_sets == 0) return false;
  std::vector<Mat4> local;
  std::vector<std::vector<double>> weights;
  SampleNodeLocal(asset, animation, t, local, &weights);
  std::vector<Mat4> world(asset.nodes.size());
  WorldFromLocal(asset, local, world.data());
  skin::SkinnedMesh selected;
  if (!SelectVertices(*prim, asset.skins[static_cast<size_t>(node.skin)], weights[static_cast<size_t>(skin_node)],
                      vertices, selected)) {
    return false;
  }
  // The skin library's linear blend in double; its limit of 8 influences per vertex (the
  // largest kept, renormalized) is the two JOINTS_n/WEIGHTS_n sets writers produce.
  skin::SkinnerOptions options;
  options.max_influences = skin::kMaxInfluences;
  options.precision = skin::SkinPrecision::kDouble;
  skin::Skinner skinner;
  skin::WeightReport report;
  std::string error;
  std::vector<float> positions(selected.mesh.positions.size());
  if (!skinner.Init(selected, options, report, error) || !skinner.Run(world, positions, {})) return false;
  out.clear();
  for (size_t v = 0; v < vertices.size(); ++v) out.emplace_back(positions[v * 3], positions[v * 3 + 1], positions[v * 3 + 2]);
  return true;
}

GltfSampleGrid DefaultGltfSampleGrid(const GltfAsset& asset, int32_t animation) {
  GltfSampleGrid fallback;
  fallback.rate = FrameRate::Rational(30, 1);
  fallback.frame_time_s = fallback.rate.frame_time_s();
  if (animation < 0 || static_cast<size_t>(animation) >= asset.animations.size()) return fallback;
  std::vector<double> times;
  for (const auto& track : asset.animations[static_cast<size_t>(animation)].tracks) {
    times.insert(times.end(), track.times.begin(), track.times.end());
  }
  // Sampler inputs are float32 (glTF 2.0, animation.sampler.input): half an ulp is 2^-24 relative.
  const std::optional<KeyGrid> grid = DetectKeyGrid(std::move(times), 0x1p-24);
  if (!grid || grid->rate.fps() > 1000) return fallback;
  GltfSampleGrid out;
  out.frame_time_s = grid->step_s;
  out.rate = grid->rate;
  out.key_tolerance_s = grid->tolerance_s;
  out.start_s = grid->origin_s;
  return out;
}

namespace {

// End-site candidates: flagged leaves that nothing animates or skins.
std::vector<uint8_t> EndSiteNodes(const GltfAsset& asset) {
  std::vector<uint8_t> is_site(asset.nodes.size(), 0);
  for (size_t i = 0; i < asset.nodes.size(); ++i) {
    const GltfNode& node = asset.nodes[i];
    is_site[i] = node.end_site_hint && node.children.empty() && node.mesh < 0 && node.parent >= 0;
  }
  for (const auto& skin : asset.skins) {
    for (int32_t j : skin.joints) is_site[static_cast<size_t>(j)] = 0;
  }
  for (const auto& anim : asset.animations) {
    for (const auto& track : anim.tracks) is_site[static_cast<size_t>(track.node)] = 0;
  }
  return is_site;
}

// The units node WriteGltf's keep_units_node puts above the skeleton, or -1: a root with
// extras.mocap_units_node that no mesh, skin or animation uses, whose rotation and uniform scale
// are exactly the change its extras describe (anything else stays an ordinary joint).
int32_t UnitsNode(const GltfAsset& asset) {
  for (size_t i = 0; i < asset.nodes.size(); ++i) {
    const GltfNode& node = asset.nodes[i];
    if (!node.units_hint || node.parent >= 0 || node.mesh >= 0 || node.skin >= 0) continue;
    bool used = false;
    for (const auto& skin : asset.skins) used = used || std::count(skin.joints.begin(), skin.joints.end(), static_cast<int32_t>(i));
    for (const auto& anim : asset.animations) {
      for (const auto& track : anim.tracks) used = used || track.node == static_cast<int32_t>(i);
    }
    const CoordinateChange change = ChangeBetween(*node.units_hint, CoordinateSystem::Gltf());
    const Mat3 expected = change.scale * change.axes;
    const Mat3 actual = node.matrix.topLeftCorner<3, 3>();
    if (!used && node.matrix.topRightCorner<3, 1>().isZero() && (actual - expected).cwiseAbs().maxCoeff() <= 1e-9 * change.scale) {
      return static_cast<int32_t>(i);
    }
  }
  return -1;
}

// Every node that is not an end site (nor the units node) becomes a joint (depth-first order);
// empty or duplicate names are replaced by "node_<index>" (a warning each). Then the end sites.
void AddJointsAndEndSites(const GltfAsset& asset, const std::vector<uint8_t>& is_site, GltfCanonical& out,
                          Diagnostics& diag) {
  const int32_t units_node = UnitsNode(asset);
  std::vector<int32_t> order;
  for (int32_t node : DepthFirstOrder(asset)) {
    if (!is_site[static_cast<size_t>(node)] && node != units_node) order.push_back(node);
  }
  out.joint_of_node.assign(asset.nodes.size(), -1);
  out.node_of_joint = order;
  std::set<std::string> used;
  for (const auto& node : asset.nodes) {
    if (!node.name.empty()) used.insert(node.name);
  }
  std::map<std::string, int> seen;
  for (size_t j = 0; j < order.size(); ++j) {
    const size_t node_index = static_cast<size_t>(order[j]);
    const GltfNode& node = asset.nodes[node_index];
    out.joint_of_node[node_index] = static_cast<int32_t>(j);
    std::string name = node.name;
    const bool duplicate = !name.empty() && seen[name]++ > 0;
    if (name.empty() || duplicate) {
      std::string fresh = "node_" + std::to_string(node_index);
      while (used.count(fresh)) fresh += "_";
      used.insert(fresh);
      diag.Warning(DiagCode::kGltfNodeGraph,
                   SourceLocation::Json(asset.file, "/nodes/" + std::to_string(node_index) + "/name"),
                   std::string(name.empty() ? "unnamed node" : "duplicate node name '" + name + "'") + " renamed '" +
                       fresh + "'");
      name = fresh;
    }
    const int32_t parent = node.parent < 0 ? -1 : out.joint_of_node[static_cast<size_t>(node.parent)];
    out.skeleton.AddJoint(name, parent, node.rest);
  }
  // Below a units node the values are in its unit and axes.
  out.skeleton.coords = units_node >= 0 ? *asset.nodes[static_cast<size_t>(units_node)].units_hint : CoordinateSystem::Gltf();
  for (size_t i = 0; i < asset.nodes.size(); ++i) {
    if (!is_site[i]) continue;
    EndSite site;
    site.parent = out.joint_of_node[static_cast<size_t>(asset.nodes[i].parent)];
    site.offset = asset.nodes[i].rest.translation;
    site.name = asset.nodes[i].name;
    out.skeleton.end_sites.push_back(site);
  }
}

// Animation `a` sampled uniformly onto the canonical skeleton; nullopt (with an error) when it
// does not exist or is too large. `any_rest_scale`: some node has a rest scale, so every clip
// keeps scales.
std::optional<Clip> SampleClip(const GltfAsset& asset, int32_t a, const GltfCanonicalOptions& options,
                               const GltfCanonical& model, bool any_rest_scale, Diagnostics& diag) {
  if (a < 0 || static_cast<size_t>(a) >= asset.animations.size()) {
    diag.Error(DiagCode::kInvalidArgument, SourceLocation{asset.file, 0, 0, 0, false, "/animations"},
               "animation " + std::to_string(a) + " does not exist");
    return std::nullopt;
  }
  const int32_t joints = model.skeleton.joint_count();
  const GltfAnimation& anim = asset.animations[static_cast<size_t>(a)];
  GltfSampleGrid grid = DefaultGltfSampleGrid(asset, a);
  if (options.sample_rate) grid = GltfSampleGrid{0.0, options.sample_rate->frame_time_s(), *options.sample_rate};
  // Frames up to the first grid time >= duration; a duration within 1e-2 frames of the grid
  // ends exactly on it.
  const double span = (anim.duration_s - grid.start_s) / grid.frame_time_s;
  const double nearest = std::round(span);
  const int64_t frames = static_cast<int64_t>(std::abs(span - nearest) < 1e-2 ? nearest : std::ceil(span)) + 1;
  if (!std::isfinite(span) || frames < 1 || static_cast<uint64_t>(frames) * static_cast<uint64_t>(joints) > (1ull << 28)) {
    diag.Error(DiagCode::kLimitExceeded, SourceLocation{asset.file, 0, 0, 0, false, "/animations/" + std::to_string(a)},
               "sampled animation too large");
    return std::nullopt;
  }
  Clip clip = Clip::AtRest(model.skeleton, frames, grid.frame_time_s);
  clip.rate = grid.rate;
  clip.start_time_s = grid.start_s;
  clip.name = anim.name.empty() ? "animation_" + std::to_string(a) : anim.name;
  bool has_scale = any_rest_scale;
  for (const auto& track : anim.tracks) {
    const int32_t j = model.joint_of_node[static_cast<size_t>(track.node)];
    if (track.path == GltfPath::kTranslation) clip.translation_animated[static_cast<size_t>(j)] = 1;
    if (track.path == GltfPath::kScale) has_scale = true;
  }
  if (has_scale) clip.scales.assign(clip.rotations.size(), Vec3::Ones());
  std::vector<NodeTrs> trs;
  for (int64_t f = 0; f < frames; ++f) {
    const double t = grid.start_s + static_cast<double>(f) * grid.frame_time_s;
    SampleTrs(asset, a, std::min(t, anim.duration_s), trs, nullptr, grid.key_tolerance_s);
    for (int32_t j = 0; j < joints; ++j) {
      const Transform& x = trs[static_cast<size_t>(model.node_of_joint[static_cast<size_t>(j)])].trs;
      const size_t i = clip.index(f, j);
      clip.rotations[i] = x.rotation;
      clip.translation_key(f, j) = x.translation;
      if (has_scale) clip.scales[i] = x.scale;
    }
  }
  clip.MakeHemisphereContinuous();
  return clip;
}

// Every primitive of every node with mesh + skin, bound to the canonical joints.
void AddSkinnedPrimitives(const GltfAsset& asset, GltfCanonical& out) {
  for (size_t i = 0; i < asset.nodes.size(); ++i) {
    const GltfNode& node = asset.nodes[i];
    if (node.mesh < 0 || node.skin < 0) continue;
    const GltfSkin& skin = asset.skins[static_cast<size_t>(node.skin)];
    for (const auto& prim : asset.primitives) {
      if (prim.mesh != node.mesh) continue;
      GltfSkinnedPrimitive sp;
      sp.mesh_index = prim.mesh;
      sp.node_index = static_cast<int32_t>(i);
      sp.primitive_index = prim.primitive;
      sp.skinned.mesh = prim.geometry;
      for (int32_t joint_node : skin.joints) sp.skinned.binding.joints.push_back(out.joint_of_node[static_cast<size_t>(joint_node)]);
      sp.skinned.binding.inverse_bind = skin.inverse_bind;
      sp.skinned.binding.influences = prim.influences;
      if (!node.weights.empty()) {
        sp.skinned.mesh.morph_default_weights.assign(node.weights.begin(), node.weights.end());
      }
      out.skinned.push_back(std::move(sp));
    }
  }
}

}  // namespace

ParseResult<GltfCanonical> ToCanonical(const GltfAsset& asset, const GltfCanonicalOptions& options) {
  ParseResult<GltfCanonical> result;
  Diagnostics& diag = result.diagnostics;
  GltfCanonical out;
  AddJointsAndEndSites(asset, EndSiteNodes(asset), out, diag);
  std::vector<int32_t> animations = options.animations;
  if (animations.empty()) {
    for (size_t a = 0; a < asset.animations.size(); ++a) animations.push_back(static_cast<int32_t>(a));
  }
  bool any_rest_scale = false;
  for (size_t n = 0; n < asset.nodes.size(); ++n) {
    if (out.joint_of_node[n] < 0) continue;  // end sites and the units node carry no joint scale
    any_rest_scale = any_rest_scale || (asset.nodes[n].rest.scale - Vec3::Ones()).norm() > 0;
  }
  for (int32_t a : animations) {
    std::optional<Clip> clip = SampleClip(asset, a, options, out, any_rest_scale, diag);
    if (!clip) return result;
    out.clips.push_back(std::move(*clip));
  }
  AddSkinnedPrimitives(asset, out);
  if (!diag.HasErrors()) result.value = std::move(out);
  return result;
}

ParseResult<LoadedMotion> LoadGltfFile(const std::string& path, const LoadOptions& options) {
  ParseResult<LoadedMotion> result;
  GltfReadOptions read_options;
  read_options.strict = options.strict;
  read_options.limits = options.limits;
  std::string sha256;
  auto asset = ReadGltfFile(path, read_options, options.hash_source ? &sha256 : nullptr);
  result.diagnostics.Append(asset.diagnostics);
  if (!asset.value) return result;
  const auto animation = FindGltfAnimation(*asset.value, options.animation);
  if (!animation) {
    result.diagnostics.Error(DiagCode::kInvalidArgument, SourceLocation::Json(path, "/animations"),
                             "animation '" + options.animation + "' not found (" +
                                 std::to_string(asset.value->animations.size()) + " animations)");
    return result;
  }
  GltfCanonicalOptions canonical_options;
  canonical_options.sample_rate = options.sample_rate;
  if (*animation >= 0) canonical_options.animations = {*animation};
  auto canonical = ToCanonical(*asset.value, canonical_options);
  result.diagnostics.Append(canonical.diagnostics);
  if (!canonical.value) return result;
  LoadedMotion loaded;
  auto nodes = std::make_shared<GltfMotionSource>();
  nodes->node_of_joint = canonical.value->node_of_joint;
  loaded.source.format_source = std::move(nodes);
  loaded.motion.skeleton = std::move(canonical.value->skeleton);
  if (*animation >= 0) {
    loaded.motion.clip = std::move(canonical.value->clips.front());
  } else {
    loaded.motion.clip = Clip::AtRest(loaded.motion.skeleton, 1, 1.0 / 30.0);
    loaded.motion.clip.name = "rest";
  }
  loaded.source.format = FormatFromPath(path);
  loaded.source.sha256 = std::move(sha256);
  loaded.source.units = "m (glTF)";
  for (size_t a = 0; a < asset.value->animations.size(); ++a) {
    const auto& name = asset.value->animations[a].name;
    loaded.source.animations.push_back(name.empty() ? std::to_string(a) : name);
  }
  if (options.strict) result.diagnostics.PromoteWarnings();
  if (!result.diagnostics.HasErrors()) result.value = std::move(loaded);
  return result;
}

}  // namespace mocap::formats
