// SPDX-License-Identifier: MIT
// glTF writer: Skeleton + clips (+ skinned meshes) -> validator-clean .glb or .gltf + .bin.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <span>
#include <string_view>
#include <vector>
#include <nlohmann/json.hpp>

#include "mocap/base/atomic_output.h"
#include "mocap/base/file_io.h"
#include "mocap/base/huge_pages.h"
#include "mocap/formats/gltf.h"
#include "mocap/formats/writer_coordinates.h"
#include "mocap/base/number_text.h"

#include "mocap/skeleton/local_to_model_job.h"

namespace mocap::formats {
namespace {

using json = nlohmann::ordered_json;

constexpr int kFloat = 5126;
constexpr int kUShort = 5123;
constexpr int kUInt = 5125;
constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;

bool Finite(const Vec3& v) { return v.allFinite(); }

// The binary chunk as it is built: bytes built at once, and float tracks computed from the clip
// only as the chunk is written, a window at a time (a track's values would otherwise sit in
// memory beside the clip they come from: 36 MB for a 74 000-frame, 31-joint clip).
class BinBuffer {
 public:
  // Writes floats [first, first + out.size()) of a deferred piece; called with `first` rising
  // from 0 across the piece (each call goes on where the one before stopped, or starts at 0).
  using Fill = std::function<void(size_t first, std::span<float> out)>;

  size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  // Room for `bytes` more built at once, so that appending never moves what is built (a reserved
  // page costs nothing until written), in huge pages: the buffer is written once.
  void Reserve(size_t bytes) {
    std::string& tail = Tail();
    tail.reserve(tail.size() + bytes);
    AdviseHugePages(tail.data(), tail.capacity());
  }
  void Pad4() {
    if (size_ % 4 == 0) return;
    Tail().append(4 - size_ % 4, '\0');
    size_ += 4 - size_ % 4;
  }
  void Append(const void* data, size_t bytes) {
    Tail().append(static_cast<const char*>(data), bytes);
    size_ += bytes;
  }
  void AppendDeferred(size_t floats, Fill fill) {
    pieces_.push_back({{}, floats, std::move(fill)});
    size_ += floats * sizeof(float);
  }
  // Hands the bytes in order to sink(std::string_view), which returns false to stop; false then.
  template <class Sink>
  bool Emit(Sink&& sink) const {
    std::vector<float> window;
    for (const Piece& piece : pieces_) {
      if (!piece.fill) {
        if (!piece.bytes.empty() && !sink(std::string_view(piece.bytes))) return false;
        continue;
      }
      window.resize(std::min(piece.floats, kWindowFloats));
      for (size_t first = 0; first < piece.floats; first += kWindowFloats) {
        const std::span<float> out(window.data(), std::min(kWindowFloats, piece.floats - first));
        piece.fill(first, out);
        if (!sink(std::string_view(reinterpret_cast<const char*>(out.data()), out.size_bytes()))) return false;
      }
    }
    return true;
  }
  std::string Bytes() const {
    std::string out;
    out.reserve(size_);
    Emit([&](std::string_view bytes) {
      out += bytes;
      return true;
    });
    return out;
  }

 private:
  static constexpr size_t kWindowFloats = size_t{12} << 14;  // 768 KiB, whole VEC3s and VEC4s
  struct Piece {
    std::string bytes;  // built at once, when `fill` is empty
    size_t floats = 0;  // else computed by `fill` as written
    Fill fill;
  };
  std::string& Tail() {
    if (pieces_.empty() || pieces_.back().fill) pieces_.emplace_back();
    return pieces_.back().bytes;
  }
  std::vector<Piece> pieces_;
  size_t size_ = 0;
};

struct Builder {
  BinBuffer bin;
  json views = json::array();
  json accessors = json::array();

  int AddView(const void* data, size_t bytes, int target) {
    const int view = NewView(bytes, target);
    bin.Append(data, bytes);
    return view;
  }
  // The view of the next `bytes` of the buffer (from a 4-byte boundary).
  int NewView(size_t bytes, int target) {
    bin.Pad4();
    json view = {{"buffer", 0}, {"byteOffset", static_cast<uint64_t>(bin.size())}, {"byteLength", static_cast<uint64_t>(bytes)}};
    if (target) view["target"] = target;
    views.push_back(std::move(view));
    return static_cast<int>(views.size()) - 1;
  }
  // A float accessor of `count` elements whose values `fill` computes as the buffer is written
  // (no min/max: animation outputs need none).
  int AddDeferredFloats(size_t count, int components, const char* type, BinBuffer::Fill fill) {
    const size_t floats = count * static_cast<size_t>(components);
    const int view = NewView(floats * sizeof(float), 0);
    bin.AppendDeferred(floats, std::move(fill));
    accessors.push_back({{"bufferView", view}, {"componentType", kFloat}, {"count", count}, {"type", type}});
    return static_cast<int>(accessors.size()) - 1;
  }
  // Float accessor with `components` per element; min/max when asked.
  int AddFloats(std::span<const float> values, int components, const char* type, int target, bool min_max) {
    const int view = AddView(values.data(), values.size() * sizeof(float), target);
    const size_t count = values.size() / static_cast<size_t>(components);
    json acc = {{"bufferView", view}, {"componentType", kFloat}, {"count", count}, {"type", type}};
    if (min_max) {
      std::vector<float> lo(static_cast<size_t>(components), INFINITY), hi(static_cast<size_t>(components), -INFINITY);
      for (size_t i = 0; i < values.size(); ++i) {
        const size_t c = i % static_cast<size_t>(components);
        lo[c] = std::min(lo[c], values[i]);
        hi[c] = std::max(hi[c], values[i]);
      }
      json jlo = json::array(), jhi = json::array();
      for (size_t c = 0; c < lo.size(); ++c) {
        jlo.push_back(static_cast<double>(lo[c]));
        jhi.push_back(static_cast<double>(hi[c]));
      }
      acc["min"] = jlo;
      acc["max"] = jhi;
    }
    accessors.push_back(std::move(acc));
    return static_cast<int>(accessors.size()) - 1;
  }
  template <class T>
  int AddIntegers(const std::vector<T>& values, int component_type, const char* type, size_t count, int target) {
    const int view = AddView(values.data(), values.size() * sizeof(T), target);
    accessors.push_back({{"bufferView", view}, {"componentType", component_type}, {"count", count}, {"type", type}});
    return static_cast<int>(accessors.size()) - 1;
  }
  // Triangle indices, 16-bit when the vertices allow (65535 is the primitive restart value).
  int AddTriangleIndices(const std::vector<uint32_t>& triangles, size_t vertex_count) {
    if (vertex_count <= 65535) {
      const std::vector<uint16_t> idx(triangles.begin(), triangles.end());
      return AddIntegers(idx, kUShort, "SCALAR", idx.size(), kElementArrayBuffer);
    }
    return AddIntegers(triangles, kUInt, "SCALAR", triangles.size(), kElementArrayBuffer);
  }
};

std::string UriEncode(const std::string& name) {
  static const char* kHex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : name) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out.push_back(static_cast<char>(c));
    } else {
      out.push_back('%');
      out.push_back(kHex[c >> 4]);
      out.push_back(kHex[c & 15]);
    }
  }
  return out;
}

// Float32 weights that sum to 1 as exactly as float allows (largest weight absorbs the rest).
void RenormalizeFloat(float* w, int k) {
  double sum = 0;
  for (int i = 0; i < k; ++i) sum += w[i];
  if (sum <= 0) return;
  int largest = 0;
  for (int i = 0; i < k; ++i) {
    w[i] = static_cast<float>(w[i] / sum);
    if (w[i] > w[largest]) largest = i;
  }
  double others = 0;
  for (int i = 0; i < k; ++i) {
    if (i != largest) others += w[i];
  }
  w[largest] = static_cast<float>(1.0 - others);
}

struct Document {
  json doc;
  BinBuffer bin;
  // The rig in glTF's coordinates when converted into a copy: the deferred tracks of `bin` read it.
  std::optional<RigInCoordinates> converted;
};

// The parts of a document as they are built, and the whole document with provenance in
// asset.extras.
struct DocumentParts {
  Builder b;
  json nodes = json::array();
  json scene_nodes = json::array();
  json animations = json::array();
  json meshes = json::array();
  json skins = json::array();

  void Finish(const GltfWriteOptions& options, Document& out) {
    json& doc = out.doc;
    json extras = {{"mocapkit", {{"options", options.options_text}}}};
    if (!options.source_file.empty()) {
      extras["mocapkit"]["source"] = std::filesystem::path(options.source_file).filename().string();
      if (!options.source_sha256.empty()) extras["mocapkit"]["source_sha256"] = options.source_sha256;
    }
    doc["asset"] = {{"version", "2.0"}, {"generator", options.generator}, {"extras", extras}};
    doc["scene"] = 0;
    doc["scenes"] = json::array({json{{"nodes", scene_nodes}}});
    doc["nodes"] = nodes;
    if (!meshes.empty()) doc["meshes"] = meshes;
    if (!skins.empty()) doc["skins"] = skins;
    if (!animations.empty()) doc["animations"] = animations;
    b.bin.Pad4();
    if (!b.bin.empty()) {
      doc["accessors"] = b.accessors;
      doc["bufferViews"] = b.views;
      doc["buffers"] = json::array({json{{"byteLength", static_cast<uint64_t>(b.bin.size())}}});
    }
    out.bin = std::move(b.bin);
  }
};

// Builds the document of one skeleton: nodes first (joints, end sites), then one animation per
// clip, then the skinned meshes (a node each). Every Add* returns false after an error.
struct DocumentBuilder : DocumentParts {
  DocumentBuilder(const Skeleton& skeleton_in, const std::string& file_in, Diagnostics& diag_in)
      : skeleton(skeleton_in), file(file_in), diag(diag_in) {}

  const Skeleton& skeleton;
  const std::string& file;
  Diagnostics& diag;

  bool Fail(DiagCode code, const std::string& message) {
    diag.Error(code, SourceLocation::File(file), message);
    return false;
  }

  // One node per joint in skeleton order (rest TRS), then the end sites as flagged leaf nodes
  // (the reader turns them back into end sites).
  bool AddNodes() {
    const int32_t joints = skeleton.joint_count();
    std::vector<json> children(static_cast<size_t>(joints), json::array());
    for (int32_t j = 0; j < joints; ++j) {
      const Transform& rest = skeleton.rest_local[static_cast<size_t>(j)];
      if (!Finite(rest.translation) || !rest.rotation.coeffs().allFinite() || !Finite(rest.scale)) {
        return Fail(DiagCode::kInvalidArgument, "non-finite rest transform of joint '" + skeleton.names[static_cast<size_t>(j)] + "'");
      }
      json node = {{"name", skeleton.names[static_cast<size_t>(j)]}};
      if (rest.translation != Vec3::Zero()) node["translation"] = {rest.translation.x(), rest.translation.y(), rest.translation.z()};
      const Quat q = rest.rotation.normalized();
      if (q.coeffs() != QuatIdentity().coeffs()) node["rotation"] = {q.x(), q.y(), q.z(), q.w()};
      if (rest.scale != Vec3::Ones()) node["scale"] = {rest.scale.x(), rest.scale.y(), rest.scale.z()};
      nodes.push_back(std::move(node));
      const int32_t p = skeleton.parents[static_cast<size_t>(j)];
      if (p >= 0) children[static_cast<size_t>(p)].push_back(j);
    }
    for (size_t e = 0; e < skeleton.end_sites.size(); ++e) {
      const EndSite& site = skeleton.end_sites[e];
      if (site.parent < 0 || site.parent >= joints || !Finite(site.offset)) {
        return Fail(DiagCode::kInvalidArgument, "invalid end site " + std::to_string(e));
      }
      std::string name = site.name.empty() ? skeleton.names[static_cast<size_t>(site.parent)] + "_end" : site.name;
      json node = {{"name", name}, {"extras", {{"mocap_end_site", true}}}};
      if (site.offset != Vec3::Zero()) node["translation"] = {site.offset.x(), site.offset.y(), site.offset.z()};
      children[static_cast<size_t>(site.parent)].push_back(static_cast<int>(nodes.size()));
      nodes.push_back(std::move(node));
    }
    for (int32_t j = 0; j < joints; ++j) {
      if (!children[static_cast<size_t>(j)].empty()) nodes[static_cast<size_t>(j)]["children"] = children[static_cast<size_t>(j)];
    }
    for (int32_t j = 0; j < joints; ++j) {
      if (skeleton.parents[static_cast<size_t>(j)] < 0) scene_nodes.push_back(j);
    }
    return true;
  }

  // A root node above the skeleton's roots applying `change` (rotation and uniform scale; a
  // mirror as a rotation with a negative scale, which glTF allows).
  void AddUnitsNode(const CoordinateChange& change, const CoordinateSystem& coords) {
    const bool mirror = change.mirrors();
    const Quat q = Quat(Mat3(mirror ? Mat3(-change.axes) : change.axes)).normalized();
    const double s = mirror ? -change.scale : change.scale;
    json node = {{"name", "mocap_units"},
                 {"children", scene_nodes},
                 {"extras",
                  {{"mocap_units_node",
                    {{"meters_per_unit", coords.unit_known() ? json(coords.meters_per_unit) : json(nullptr)},
                     {"up", AxisName(coords.axes.up)},
                     {"forward", AxisName(coords.axes.forward)},
                     {"handedness", coords.axes.handedness == Handedness::kRight ? "right" : "left"}}}}}};
    if (q.coeffs() != QuatIdentity().coeffs()) node["rotation"] = {q.x(), q.y(), q.z(), q.w()};
    if (s != 1.0) node["scale"] = {s, s, s};
    scene_nodes = json::array({static_cast<int>(nodes.size())});
    nodes.push_back(std::move(node));
  }

  // Key times f * frame_time_s in float32; false unless strictly increasing.
  bool KeyTimes(const Clip& clip, std::vector<float>& times) {
    times.resize(static_cast<size_t>(clip.frame_count));
    for (int64_t f = 0; f < clip.frame_count; ++f) {
      times[static_cast<size_t>(f)] = static_cast<float>(static_cast<double>(f) * clip.frame_time_s);
      if (f > 0 && !(times[static_cast<size_t>(f)] > times[static_cast<size_t>(f - 1)])) {
        return Fail(DiagCode::kLimitExceeded, "clip '" + clip.name + "': key times are not strictly increasing in float32 at frame " +
                                                  std::to_string(f) + " (frame time " + std::to_string(clip.frame_time_s) + " s)");
      }
    }
    return true;
  }

  // Joint j's channels of `clip`: rotation unless at rest throughout (unit quaternions in one
  // hemisphere), translation where animated, scale where it leaves the rest scale.
  template <class AddChannel>
  void AddJointChannels(const Clip& clip, int32_t j, AddChannel& add_channel) {
    const size_t frames = static_cast<size_t>(clip.frame_count);
    const Transform& rest = skeleton.rest_local[static_cast<size_t>(j)];
    bool rotated = false;
    bool scaled = false;
    for (size_t f = 0; f < frames; ++f) {
      const size_t i = clip.index(static_cast<int64_t>(f), j);
      rotated = rotated || RotationAngle(clip.rotations[i], rest.rotation) > 0 ||
                clip.rotations[i].coeffs() != rest.rotation.coeffs();
      if (clip.has_scales()) scaled = scaled || clip.scales[i] != rest.scale;
    }
    if (rotated) add_channel(j, "rotation", b.AddDeferredFloats(frames, 4, "VEC4", RotationTrack{&clip, j}));
    if (clip.translation_animated[static_cast<size_t>(j)]) {
      add_channel(j, "translation", b.AddDeferredFloats(frames, 3, "VEC3", Vec3Track::Translations(clip, j)));
    }
    if (scaled) add_channel(j, "scale", b.AddDeferredFloats(frames, 3, "VEC3", Vec3Track::Scales(clip, j)));
  }

  // Joint j's rotations as float32 (x, y, z, w), normalized, each in the hemisphere of the one
  // before; the hemisphere chain goes on from the previous call, or starts again at frame 0
  // (BinBuffer::Fill's contract: a piece is written in order, from its start).
  struct RotationTrack {
    const Clip* clip;
    int32_t j;
    size_t next = 0;  // the frame after the last one written
    Quat previous = QuatIdentity();

    void operator()(size_t first, std::span<float> out) {
      if (first == 0) {  // the buffer emitted again: the chain starts over
        next = 0;
        previous = QuatIdentity();
      }
      for (size_t f = 0; f < out.size() / 4; ++f) {
        const Quat q = Advance();
        for (int k = 0; k < 4; ++k) out[f * 4 + static_cast<size_t>(k)] = static_cast<float>(q.coeffs()[k]);
      }
    }
    Quat Advance() {
      Quat q = clip->rotations[clip->index(static_cast<int64_t>(next), j)].normalized();
      if (next > 0) q = SameHemisphere(q, previous);
      previous = q;
      ++next;
      return q;
    }
  };

  // Joint j's values of a Vec3 track (translations, scales) as float32.
  struct Vec3Track {
    const Vec3* frame_0;  // the track's key at frame 0
    size_t stride;        // keys from one frame to the next

    static Vec3Track Translations(const Clip& clip, int32_t j) {  // j has a track
      return {clip.translation_keys.data() + clip.translation_track[static_cast<size_t>(j)],
              static_cast<size_t>(clip.translation_track_count)};
    }
    static Vec3Track Scales(const Clip& clip, int32_t j) { return {clip.scales.data() + j, static_cast<size_t>(clip.joint_count)}; }

    void operator()(size_t first, std::span<float> out) const {
      for (size_t i = 0; i < out.size(); i += 3) {
        const Vec3& v = frame_0[(first + i) / 3 * stride];
        for (int k = 0; k < 3; ++k) out[i + static_cast<size_t>(k)] = static_cast<float>(v[k]);
      }
    }
  };

  // Clip c as one animation (none for a clip without frames).
  bool AddAnimation(const Clip& clip, size_t c, const char* interpolation) {
    if (const std::string problem = clip.Validate(skeleton); !problem.empty()) {
      return Fail(DiagCode::kInvalidArgument, "clip " + std::to_string(c) + ": " + problem);
    }
    if (clip.frame_count < 1) return true;
    std::vector<float> times;
    if (!KeyTimes(clip, times)) return false;
    const int input = b.AddFloats(times, 1, "SCALAR", 0, true);
    json channels = json::array();
    json samplers = json::array();
    auto add_channel = [&](int32_t j, const char* path, int output) {
      samplers.push_back({{"input", input}, {"interpolation", interpolation}, {"output", output}});
      channels.push_back({{"sampler", static_cast<int>(samplers.size()) - 1}, {"target", {{"node", j}, {"path", path}}}});
    };
    for (int32_t j = 0; j < skeleton.joint_count(); ++j) AddJointChannels(clip, j, add_channel);
    if (channels.empty()) {
      // A motionless clip still needs one channel: the first root's rotation at rest.
      const size_t frames = static_cast<size_t>(clip.frame_count);
      std::vector<float> values(frames * 4);
      const Quat q = skeleton.rest_local[0].rotation.normalized();
      for (size_t f = 0; f < frames; ++f) {
        for (int k = 0; k < 4; ++k) values[f * 4 + static_cast<size_t>(k)] = static_cast<float>(q.coeffs()[k]);
      }
      add_channel(0, "rotation", b.AddFloats(values, 4, "VEC4", 0, false));
    }
    json anim = {{"channels", channels}, {"samplers", samplers}};
    if (!clip.name.empty()) anim = {{"name", clip.name}, {"channels", channels}, {"samplers", samplers}};
    animations.push_back(std::move(anim));
    return true;
  }

  // Influences per vertex to write (4, or 8 as two sets); false if the mesh cannot be written.
  bool CheckMesh(const skin::SkinnedMesh& sm, const std::string& mname, int& k) {
    if (const std::string problem = sm.mesh.Validate(); !problem.empty()) {
      return Fail(DiagCode::kInvalidArgument, mname + ": " + problem);
    }
    const size_t vcount = sm.mesh.vertex_count();
    const auto& binding = sm.binding;
    if (vcount == 0 || binding.joints.empty() || binding.influences.vertex_count() != vcount) {
      return Fail(DiagCode::kInvalidArgument, mname + ": needs vertices, joints and one influence row per vertex");
    }
    for (int32_t j : binding.joints) {
      if (j < 0 || j >= skeleton.joint_count()) {
        return Fail(DiagCode::kInvalidArgument, mname + ": skin joint " + std::to_string(j) + " out of range");
      }
    }
    size_t max_influences = 1;
    for (size_t v = 0; v < vcount; ++v) {
      max_influences = std::max<size_t>(max_influences, binding.influences.offsets[v + 1] - binding.influences.offsets[v]);
    }
    k = max_influences > 4 ? 8 : 4;
    if (max_influences > 8) {
      diag.Warning(DiagCode::kLossy, SourceLocation::File(file), mname + ": more than 8 influences per vertex; the smallest are dropped");
    }
    return true;
  }

  // POSITION and (when every normal survives bind_from_mesh) NORMAL, in bind space.
  void AddGeometry(const skin::SkinnedMesh& sm, const std::string& mname, json& attributes) {
    const size_t vcount = sm.mesh.vertex_count();
    const Eigen::Matrix4d& bind = sm.bind_from_mesh;
    const Eigen::Matrix3d normal_matrix = bind.block<3, 3>(0, 0).inverse().transpose();
    std::vector<float> positions(vcount * 3);
    std::vector<float> normals;
    bool normals_ok = !sm.mesh.normals.empty();
    if (normals_ok) normals.resize(vcount * 3);
    for (size_t v = 0; v < vcount; ++v) {
      const Vec3 p = (bind * Vec3(sm.mesh.positions[v * 3], sm.mesh.positions[v * 3 + 1], sm.mesh.positions[v * 3 + 2]).homogeneous()).head<3>();
      for (int c = 0; c < 3; ++c) positions[v * 3 + static_cast<size_t>(c)] = static_cast<float>(p[c]);
      if (normals_ok) {
        Vec3 n = normal_matrix * Vec3(sm.mesh.normals[v * 3], sm.mesh.normals[v * 3 + 1], sm.mesh.normals[v * 3 + 2]);
        if (!(n.norm() > 1e-12) || !n.allFinite()) {
          normals_ok = false;
          continue;
        }
        n.normalize();
        for (int c = 0; c < 3; ++c) normals[v * 3 + static_cast<size_t>(c)] = static_cast<float>(n[c]);
      }
    }
    if (!sm.mesh.normals.empty() && !normals_ok) {
      diag.Warning(DiagCode::kLossy, SourceLocation::File(file), mname + ": zero-length normals; normals not written");
    }
    attributes["POSITION"] = b.AddFloats(positions, 3, "VEC3", kArrayBuffer, true);
    if (normals_ok) attributes["NORMAL"] = b.AddFloats(normals, 3, "VEC3", kArrayBuffer, false);
  }

  // JOINTS_n/WEIGHTS_n (n < k / 4), weights renormalized in float32 across all k.
  void AddWeightSets(const skin::FixedInfluences& fixed, size_t vcount, int k, json& attributes) {
    const size_t sets = static_cast<size_t>(k / 4);
    std::vector<std::vector<uint16_t>> jv(sets, std::vector<uint16_t>(vcount * 4));
    std::vector<std::vector<float>> wv(sets, std::vector<float>(vcount * 4));
    for (size_t set = 0; set < sets; ++set) {
      for (size_t v = 0; v < vcount; ++v) {
        for (size_t c = 0; c < 4; ++c) {
          const size_t src = v * static_cast<size_t>(k) + set * 4 + c;
          jv[set][v * 4 + c] = fixed.weights[src] > 0 ? fixed.joints[src] : 0;
          wv[set][v * 4 + c] = fixed.weights[src];
        }
      }
    }
    for (size_t v = 0; v < vcount; ++v) {  // across all k of a vertex (both sets for 8)
      float w[8];
      for (size_t set = 0; set < sets; ++set) std::memcpy(w + set * 4, wv[set].data() + v * 4, 16);
      RenormalizeFloat(w, k);
      for (size_t set = 0; set < sets; ++set) std::memcpy(wv[set].data() + v * 4, w + set * 4, 16);
    }
    for (size_t set = 0; set < sets; ++set) {
      attributes["JOINTS_" + std::to_string(set)] = b.AddIntegers(jv[set], kUShort, "VEC4", vcount, kArrayBuffer);
      attributes["WEIGHTS_" + std::to_string(set)] = b.AddFloats(wv[set], 4, "VEC4", kArrayBuffer, false);
    }
  }

  // Triangle indices (16-bit when the vertices allow) and morph targets moved to bind space.
  void AddIndicesAndTargets(const skin::SkinnedMesh& sm, json& primitive) {
    if (!sm.mesh.triangles.empty()) primitive["indices"] = b.AddTriangleIndices(sm.mesh.triangles, sm.mesh.vertex_count());
    if (sm.mesh.morph_position_deltas.empty()) return;
    json targets = json::array();
    for (const auto& deltas : sm.mesh.morph_position_deltas) {
      std::vector<float> d(deltas.begin(), deltas.end());
      const Eigen::Matrix3d linear = sm.bind_from_mesh.block<3, 3>(0, 0);
      for (size_t v = 0; v < sm.mesh.vertex_count(); ++v) {
        const Vec3 x = linear * Vec3(deltas[v * 3], deltas[v * 3 + 1], deltas[v * 3 + 2]);
        for (int c = 0; c < 3; ++c) d[v * 3 + static_cast<size_t>(c)] = static_cast<float>(x[c]);
      }
      targets.push_back({{"POSITION", b.AddFloats(d, 3, "VEC3", kArrayBuffer, true)}});
    }
    primitive["targets"] = targets;
  }

  // The skin: inverse bind matrices from the binding, or from the rest pose when it has none.
  void AddSkin(const skin::SkinBinding& binding, const std::vector<Mat4>& rest_model) {
    std::vector<float> ibm(binding.joints.size() * 16);
    for (size_t j = 0; j < binding.joints.size(); ++j) {
      Mat4 inv = binding.inverse_bind.size() == binding.joints.size()
                     ? Mat4(binding.inverse_bind[j])
                     : Mat4(rest_model[static_cast<size_t>(binding.joints[j])].inverse());
      inv.row(3) << 0, 0, 0, 1;
      for (int c = 0; c < 4; ++c) {
        for (int r = 0; r < 4; ++r) ibm[j * 16 + static_cast<size_t>(c * 4 + r)] = static_cast<float>(inv(r, c));
      }
    }
    json skin_joints = json::array();
    for (int32_t j : binding.joints) skin_joints.push_back(j);
    skins.push_back({{"inverseBindMatrices", b.AddFloats(ibm, 16, "MAT4", 0, false)}, {"joints", skin_joints}});
  }

  // Skinned mesh m: its mesh, its skin and a scene node with both.
  bool AddSkinnedMesh(const skin::SkinnedMesh& sm, size_t m, const std::vector<Mat4>& rest_model) {
    const std::string mname = "mesh " + std::to_string(m);
    int k = 4;
    if (!CheckMesh(sm, mname, k)) return false;
    skin::WeightReport report;
    const skin::FixedInfluences fixed = skin::ToFixed(sm.binding.influences, k, sm.binding.joints.size(), report);
    if (!report.ok()) return Fail(DiagCode::kSkinWeights, mname + ": " + report.Summary());
    json attributes;
    AddGeometry(sm, mname, attributes);
    if (!sm.mesh.uvs.empty()) attributes["TEXCOORD_0"] = b.AddFloats(sm.mesh.uvs, 2, "VEC2", kArrayBuffer, false);
    AddWeightSets(fixed, sm.mesh.vertex_count(), k, attributes);
    json primitive = {{"attributes", attributes}, {"mode", 4}};
    AddIndicesAndTargets(sm, primitive);
    json gmesh = {{"name", sm.mesh.name.empty() ? mname : sm.mesh.name}, {"primitives", json::array({primitive})}};
    if (!sm.mesh.morph_position_deltas.empty()) {
      json weights = json::array();
      for (size_t t = 0; t < sm.mesh.morph_position_deltas.size(); ++t) {
        weights.push_back(t < sm.mesh.morph_default_weights.size() ? sm.mesh.morph_default_weights[t] : 0.0f);
      }
      gmesh["weights"] = weights;
    }
    meshes.push_back(std::move(gmesh));
    AddSkin(sm.binding, rest_model);
    scene_nodes.push_back(static_cast<int>(nodes.size()));
    nodes.push_back({{"name", sm.mesh.name.empty() ? mname : sm.mesh.name},
                     {"mesh", static_cast<int>(meshes.size()) - 1},
                     {"skin", static_cast<int>(skins.size()) - 1}});
    return true;
  }
};

// --keep-units-node: the change the node applies (nullopt when there is none to apply).
std::optional<CoordinateChange> UnitsNodeChange(const CoordinateSystem& from, const std::string& file, Diagnostics& diag) {
  WarnUnknownUnit(from, CoordinateSystem::Gltf(), "glTF", file, diag);
  const CoordinateChange change = ChangeBetween(from, CoordinateSystem::Gltf());
  if (change.is_identity()) return std::nullopt;
  diag.Note(DiagCode::kUnits, SourceLocation::File(file),
            "values kept in " + (from.unit_known() ? UnitName(from.meters_per_unit) : std::string("their unit")) + ", " +
                AxisSystemName(from.axes) + " under the root node 'mocap_units' (scale " + ShortestText(change.scale) +
                ") that turns them into glTF's metres, +y up");
  return change;
}

// Whether BuildDocument converts the rig to glTF's coordinates (into a copy, or under a units
// node), or the caller did already, in place (ToWriterCoordinatesInPlace, with its notes).
enum class Coordinates : uint8_t { kConvert, kConverted };

bool BuildDocument(const Skeleton& skeleton_in, std::span<const Clip> clips_in,
                   std::span<const skin::SkinnedMesh> meshes_in, const GltfWriteOptions& options,
                   const std::string& file, Document& out, Diagnostics& diag,
                   Coordinates coordinates = Coordinates::kConvert) {
  // glTF is metres, +Y up, +Z forward: other coordinates are converted here, so every command
  // that writes glTF gets it right; or kept under a units node.
  std::optional<RigInCoordinates>& converted = out.converted;
  std::optional<CoordinateChange> units_node;
  if (options.keep_units_node) {
    units_node = UnitsNodeChange(skeleton_in.coords, file, diag);
  } else if (coordinates == Coordinates::kConvert) {
    converted = ToWriterCoordinates(skeleton_in, clips_in, meshes_in, CoordinateSystem::Gltf(), "glTF", file, diag);
  }
  const Skeleton& skeleton = converted ? converted->skeleton : skeleton_in;
  const std::span<const Clip> clips = converted ? std::span<const Clip>(converted->clips) : clips_in;
  const std::span<const skin::SkinnedMesh> meshes =
      converted ? std::span<const skin::SkinnedMesh>(converted->meshes) : meshes_in;
  if (const std::string problem = skeleton.Validate(); !problem.empty()) {
    diag.Error(DiagCode::kInvalidArgument, SourceLocation::File(file), "invalid skeleton: " + problem);
    return false;
  }
  DocumentBuilder builder(skeleton, file, diag);
  if (!builder.AddNodes()) return false;
  if (units_node) builder.AddUnitsNode(*units_node, skeleton.coords);
  const char* interpolation = options.step ? "STEP" : "LINEAR";
  for (size_t c = 0; c < clips.size(); ++c) {
    if (!builder.AddAnimation(clips[c], c, interpolation)) return false;
  }
  const std::vector<Mat4> rest_model = RestModelTransforms(skeleton);
  for (size_t m = 0; m < meshes.size(); ++m) {
    if (!builder.AddSkinnedMesh(meshes[m], m, rest_model)) return false;
  }
  if (meshes.empty() && options.skeleton_skin) {
    // One skin per root: a skin's joints must have a common root (glTF 2.0, 5.28).
    std::vector<skin::SkinBinding> trees;
    std::vector<size_t> tree_of(static_cast<size_t>(skeleton.joint_count()));
    for (int32_t j = 0; j < skeleton.joint_count(); ++j) {
      const int32_t parent = skeleton.parents[static_cast<size_t>(j)];
      if (parent < 0) trees.emplace_back();
      tree_of[static_cast<size_t>(j)] = parent < 0 ? trees.size() - 1 : tree_of[static_cast<size_t>(parent)];
      trees[tree_of[static_cast<size_t>(j)]].joints.push_back(j);
    }
    for (const skin::SkinBinding& tree : trees) builder.AddSkin(tree, rest_model);
  }
  builder.Finish(options, out);
  return true;
}

void PutU32(std::string& s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

// The GLB header and the JSON chunk's header, for a JSON text padded to 4 bytes and a binary
// chunk of `bin_bytes` (0: none).
std::string GlbHead(size_t padded_text_bytes, size_t bin_bytes) {
  std::string out;
  const uint64_t total = 12 + 8 + padded_text_bytes + (bin_bytes == 0 ? 0 : 8 + bin_bytes);
  PutU32(out, 0x46546C67);
  PutU32(out, 2);
  PutU32(out, static_cast<uint32_t>(total));
  PutU32(out, static_cast<uint32_t>(padded_text_bytes));
  PutU32(out, 0x4E4F534A);
  return out;
}

// The binary chunk's header.
std::string GlbBinHead(size_t bin_bytes) {
  std::string out;
  PutU32(out, static_cast<uint32_t>(bin_bytes));
  PutU32(out, 0x004E4942);
  return out;
}

void PadGlbText(std::string& text) {
  while (text.size() % 4 != 0) text.push_back(' ');
}

// The .glb of a document's JSON text and binary chunk.
std::string GlbBytes(std::string text, const BinBuffer& bin) {
  PadGlbText(text);
  std::string out = GlbHead(text.size(), bin.size());
  out.reserve(out.size() + text.size() + (bin.empty() ? 0 : 8 + bin.size()));
  out += text;
  if (!bin.empty()) {
    out += GlbBinHead(bin.size());
    bin.Emit([&](std::string_view bytes) {
      out += bytes;
      return true;
    });
  }
  return out;
}

// Writes the .glb of a document's JSON text and binary chunk to `file` piece by piece: the
// binary chunk goes to the file from where it was built (its deferred tracks a window at a time),
// not through a copy of the whole .glb.
bool WriteGlb(OutputFile& file, std::string text, const BinBuffer& bin, Diagnostics& diag) {
  PadGlbText(text);
  if (!file.Write(GlbHead(text.size(), bin.size()), diag) || !file.Write(text, diag)) return false;
  if (bin.empty()) return true;
  return file.Write(GlbBinHead(bin.size()), diag) && bin.Emit([&](std::string_view bytes) { return file.Write(bytes, diag); });
}

// Largest binary chunk: the GLB chunk length is 32 bits, and glTF buffers are written with
// byteLength below that.
constexpr uint64_t kMaxBinBytes = 0xFFFFFFF0ull;

// Writes a built document to `path`: .glb, or .gltf with its .bin beside it. Both appear together
// (the .bin first, so a .gltf never names a missing one); nothing is written after an error.
void WriteDocument(const std::string& path, Document& document, bool binary, Diagnostics& diag) {
  if (document.bin.size() > kMaxBinBytes) {
    diag.Error(DiagCode::kLimitExceeded, SourceLocation::File(path), "binary data larger than 4 GiB");
    return;
  }
  OutputGroup outputs;
  if (binary) {
    std::string text = document.doc.dump();
    // The GLB header's total length is 32 bits too (JSON and binary chunks, each padded to 4).
    if (12 + 8 + text.size() + 3 + 8 + document.bin.size() > 0xFFFFFFFFull) {
      diag.Error(DiagCode::kLimitExceeded, SourceLocation::File(path), "a .glb holds at most 4 GiB");
      return;
    }
    OutputFile* file = outputs.transaction().Open(path, diag);
    if (file && WriteGlb(*file, std::move(text), document.bin, diag) && file->Finish(diag)) outputs.Commit(diag);
    return;
  }
  if (!document.bin.empty()) {
    std::filesystem::path bin_path(path);
    bin_path.replace_extension(".bin");
    document.doc["buffers"][0]["uri"] = UriEncode(bin_path.filename().string());
    if (!WriteFileBytes(bin_path.string(), document.bin.Bytes(), diag)) return;
  }
  if (WriteFileBytes(path, document.doc.dump(1), diag)) outputs.Commit(diag);
}

// glTF-Validator's ACCESSOR_VECTOR3_NON_UNIT threshold on |length - 1| of a NORMAL.
constexpr double kUnitNormalTolerance = 0.00674;

// t (0 <= t <= FLT_MAX) in float32 rounded down: the float key at or before t.
float KeyAtOrBefore(double t) {
  float key = static_cast<float>(t);
  if (static_cast<double>(key) > t) key = std::nextafter(key, 0.0f);
  return key;
}

// The frames' key times (`keys`, see KeyAtOrBefore); false with an error when a time is not
// finite, negative, beyond float32 or not after the previous one (also once rounded).
bool SequenceKeys(const std::vector<double>& times, const std::string& file, std::vector<float>& keys, Diagnostics& diag) {
  keys.resize(times.size());
  for (size_t f = 0; f < times.size(); ++f) {
    const double t = times[f];
    const std::string at = "mesh sequence: frame " + std::to_string(f) + ": time " + ShortestText(t) + " s";
    if (!(t >= 0 && t <= std::numeric_limits<float>::max())) {
      diag.Error(DiagCode::kInvalidArgument, SourceLocation::File(file), at + " is not a finite time >= 0 that float32 holds");
      return false;
    }
    keys[f] = KeyAtOrBefore(t);
    if (f > 0 && !(t > times[f - 1])) {
      diag.Error(DiagCode::kInvalidArgument, SourceLocation::File(file),
                 at + " is not after the previous frame's " + ShortestText(times[f - 1]) + " s");
      return false;
    }
    if (f > 0 && !(keys[f] > keys[f - 1])) {
      diag.Error(DiagCode::kLimitExceeded, SourceLocation::File(file),
                 at + " is too close to the previous frame's for float32 key times");
      return false;
    }
  }
  return true;
}

// Every position finite, every normal finite and of unit length; false with an error naming
// the first frame and vertex that is not.
bool SequenceValues(const GltfMeshSequence& s, const std::string& file, Diagnostics& diag) {
  const size_t nv = s.vertex_count;
  const auto fail = [&](size_t i, const char* what) {
    diag.Error(DiagCode::kInvalidArgument, SourceLocation::File(file),
               "mesh sequence: frame " + std::to_string(i / nv) + ", vertex " + std::to_string(i % nv) + ": " + what);
    return false;
  };
  for (size_t i = 0; i < s.positions.size() / 3; ++i) {
    if (!Vec3(s.positions[3 * i], s.positions[3 * i + 1], s.positions[3 * i + 2]).allFinite()) {
      return fail(i, "position is not finite");
    }
  }
  for (size_t i = 0; i < s.normals.size() / 3; ++i) {
    const Vec3 n(s.normals[3 * i], s.normals[3 * i + 1], s.normals[3 * i + 2]);
    if (!(std::abs(n.norm() - 1.0) <= kUnitNormalTolerance)) return fail(i, "normal is not of unit length");
  }
  return true;
}

// The contract of WriteGltfMeshSequence; false with an error. `keys`: the frames' key times.
bool CheckSequence(const GltfMeshSequence& s, const std::string& file, std::vector<float>& keys, Diagnostics& diag) {
  const auto fail = [&](DiagCode code, const std::string& message) {
    diag.Error(code, SourceLocation::File(file), "mesh sequence: " + message);
    return false;
  };
  const size_t nv = s.vertex_count, frames = s.times_s.size();
  if (nv == 0 || frames == 0) return fail(DiagCode::kInvalidArgument, "needs at least one vertex and one frame");
  if (s.triangles.empty() || s.triangles.size() % 3 != 0) {
    return fail(DiagCode::kInvalidArgument,
                std::to_string(s.triangles.size()) + " triangle indices: expected a positive multiple of 3");
  }
  for (size_t i = 0; i < s.triangles.size(); ++i) {
    if (s.triangles[i] >= nv) {
      return fail(DiagCode::kInvalidArgument, "triangle index " + std::to_string(i) + " is " + std::to_string(s.triangles[i]) +
                                                  ", not below the vertex count " + std::to_string(nv));
    }
  }
  if (s.positions.size() % (3 * nv) != 0 || s.positions.size() / (3 * nv) != frames) {
    return fail(DiagCode::kInvalidArgument, std::to_string(s.positions.size()) + " position values for " +
                                                std::to_string(frames) + " frames of " + std::to_string(nv) + " vertices");
  }
  if (!s.normals.empty() && s.normals.size() != s.positions.size()) {
    return fail(DiagCode::kInvalidArgument, std::to_string(s.normals.size()) + " normal values for " +
                                                std::to_string(s.positions.size()) + " position values");
  }
  // Vertex data, indices and the animation's keys (3 per frame) and shared scales.
  const uint64_t bytes = 4 * (static_cast<uint64_t>(s.positions.size()) + s.normals.size() + s.triangles.size()) + 12 * frames + 96;
  if (bytes > kMaxBinBytes) return fail(DiagCode::kLimitExceeded, "binary data larger than 4 GiB");
  return SequenceKeys(s.times_s, file, keys, diag) && SequenceValues(s, file, diag);
}

// The document of a checked mesh sequence (the layout is in gltf.h).
struct SequenceBuilder : DocumentParts {
  SequenceBuilder(const GltfMeshSequence& sequence_in, const std::vector<float>& keys_in)
      : sequence(sequence_in), keys(keys_in), prefix(sequence_in.name.empty() ? "frame" : sequence_in.name) {}

  const GltfMeshSequence& sequence;
  const std::vector<float>& keys;  // one per frame
  const std::string prefix;

  // "<prefix>_<f>", f zero-padded to the width of the last frame's number.
  std::string Name(size_t f) const {
    const std::string number = std::to_string(f);
    const size_t width = std::to_string(keys.size() - 1).size();
    return prefix + "_" + std::string(width - number.size(), '0') + number;
  }

  // One node and mesh per frame over the shared indices; every node but frame 0 at scale 0.
  void AddFrames() {
    b.bin.Reserve(4 * (sequence.positions.size() + sequence.normals.size() + sequence.triangles.size()) + 12 * keys.size() + 96);
    const int indices = b.AddTriangleIndices(sequence.triangles, sequence.vertex_count);
    const size_t n = 3 * static_cast<size_t>(sequence.vertex_count);
    const std::span<const float> positions(sequence.positions), normals(sequence.normals);
    for (size_t f = 0; f < keys.size(); ++f) {
      json attributes = {{"POSITION", b.AddFloats(positions.subspan(f * n, n), 3, "VEC3", kArrayBuffer, true)}};
      if (!normals.empty()) attributes["NORMAL"] = b.AddFloats(normals.subspan(f * n, n), 3, "VEC3", kArrayBuffer, false);
      const json primitive = {{"attributes", attributes}, {"indices", indices}, {"mode", 4}};
      meshes.push_back({{"name", Name(f)}, {"primitives", json::array({primitive})}});
      json node = {{"name", Name(f)}, {"mesh", f}};
      if (f > 0) node["scale"] = {0.0, 0.0, 0.0};
      scene_nodes.push_back(f);
      nodes.push_back(std::move(node));
    }
  }

  // A STEP scale channel per frame: 1 from its key until the next frame's, else 0 (frame 0 also
  // before the first key, the last frame after the last). None for a single frame.
  void AddAnimation() {
    const size_t frames = keys.size();
    if (frames < 2) return;
    const int first = b.AddFloats(std::vector<float>{1, 1, 1, 0, 0, 0}, 3, "VEC3", 0, false);
    const int last = b.AddFloats(std::vector<float>{0, 0, 0, 1, 1, 1}, 3, "VEC3", 0, false);
    const int middle = frames > 2 ? b.AddFloats(std::vector<float>{0, 0, 0, 1, 1, 1, 0, 0, 0}, 3, "VEC3", 0, false) : -1;
    json channels = json::array();
    json samplers = json::array();
    for (size_t f = 0; f < frames; ++f) {
      const size_t from = f == 0 ? 0 : f - 1;
      const size_t to = f + 1 == frames ? f : f + 1;
      const int input = b.AddFloats(std::span<const float>(keys).subspan(from, to - from + 1), 1, "SCALAR", 0, true);
      const int output = f == 0 ? first : f + 1 == frames ? last : middle;
      samplers.push_back({{"input", input}, {"interpolation", "STEP"}, {"output", output}});
      channels.push_back({{"sampler", f}, {"target", {{"node", f}, {"path", "scale"}}}});
    }
    animations.push_back({{"name", prefix}, {"channels", channels}, {"samplers", samplers}});
  }
};

}  // namespace

std::string WriteGlbBytes(const Skeleton& skeleton, std::span<const Clip> clips,
                          std::span<const skin::SkinnedMesh> skinned_meshes, const GltfWriteOptions& options,
                          Diagnostics& diagnostics) {
  Document document;
  if (!BuildDocument(skeleton, clips, skinned_meshes, options, "<memory>", document, diagnostics)) return {};
  return GlbBytes(document.doc.dump(), document.bin);
}

Diagnostics WriteGltf(const std::string& path, const Skeleton& skeleton, std::span<const Clip> clips,
                      std::span<const skin::SkinnedMesh> skinned_meshes, const GltfWriteOptions& options) {
  Diagnostics diag;
  Document document;
  if (BuildDocument(skeleton, clips, skinned_meshes, options, path, document, diag)) WriteDocument(path, document, options.binary, diag);
  return diag;
}

Diagnostics WriteGltfMeshSequence(const std::string& path, const GltfMeshSequence& sequence, const GltfWriteOptions& options) {
  Diagnostics diag;
  std::vector<float> keys;
  if (!CheckSequence(sequence, path, keys, diag)) return diag;
  SequenceBuilder builder(sequence, keys);
  builder.AddFrames();
  builder.AddAnimation();
  Document document;
  builder.Finish(options, document);
  WriteDocument(path, document, options.binary, diag);
  return diag;
}


namespace {

GltfWriteOptions WriteOptionsFor(const std::string& path, const SaveOptions& options) {
  GltfWriteOptions write_options;
  write_options.binary = FormatFromPath(path) == FileFormat::kGlb;
  write_options.source_file = options.source_path;
  if (options.source) write_options.source_sha256 = options.source->sha256;
  write_options.options_text = options.options_text;
  write_options.keep_units_node = options.keep_units_node;
  write_options.skeleton_skin = options.gltf_skin;
  return write_options;
}

}  // namespace

Diagnostics SaveGltfFile(const std::string& path, const Motion& motion, const SaveOptions& options) {
  Diagnostics diagnostics = WriteGltf(path, motion.skeleton, std::span<const Clip>(&motion.clip, 1), {}, WriteOptionsFor(path, options));
  if (options.strict) diagnostics.PromoteWarningsIfLossy();
  return diagnostics;
}

Diagnostics SaveGltfFileInPlace(const std::string& path, Motion& motion, const SaveOptions& options) {
  if (options.keep_units_node) return SaveGltfFile(path, motion, options);
  const GltfWriteOptions write_options = WriteOptionsFor(path, options);
  Diagnostics diagnostics;
  const std::span<Clip> clips(&motion.clip, 1);
  ToWriterCoordinatesInPlace(motion.skeleton, clips, CoordinateSystem::Gltf(), "glTF", path, diagnostics);
  Document document;
  if (BuildDocument(motion.skeleton, clips, {}, write_options, path, document, diagnostics, Coordinates::kConverted)) {
    WriteDocument(path, document, write_options.binary, diagnostics);
  }
  if (options.strict) diagnostics.PromoteWarningsIfLossy();
  return diagnostics;
}

}  // namespace mocap::formats
