// SPDX-License-Identifier: MIT
// Skeleton + clips + skinned meshes -> the FBX node tree: which objects, properties and
// connections a reader needs (see mocap/formats/fbx.h for the list).
#include "fbx_scene.h"

#include <cmath>
#include <map>
#include <set>

#include "mocap/formats/fbx.h"
#include "mocap/skeleton/local_to_model_job.h"

namespace mocap::formats::fbx {
namespace {

constexpr double kRadToDeg = 180.0 / kPi;
// Key attributes as Blender's exporter writes them: linear interpolation (0x4) with the auto,
// generic time-independent and generic clamp progressive tangent flags (0x100, 0x2000, 0x4000),
// and the four KeyAttrDataFloat values it writes with them (tangent data it does not decode).
constexpr int32_t kKeyAttrFlagsLinear = 0x4 | 0x100 | 0x2000 | 0x4000;
constexpr float kKeyAttrData[4] = {0.0f, 0.0f, 9.419963346924634e-30f, 0.0f};
// A fixed creation time and file id: the pair Blender's exporter writes, because (its notes say)
// Autodesk's SDK checks the file id against the creation time.
constexpr char kCreationTime[] = "1970-01-01 10:00:00:000";
constexpr unsigned char kFileId[16] = {0x28, 0xb3, 0x2a, 0xeb, 0xb6, 0x24, 0xcc, 0xc2,
                                       0xbf, 0xc8, 0xb0, 0x2a, 0xa9, 0x2b, 0xfc, 0xf1};

std::vector<double> Matrix16(const Mat4& m) {
  std::vector<double> out(16);
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) out[static_cast<size_t>(c * 4 + r)] = m(r, c);  // column-major, as FBX
  }
  return out;
}

Vec3 Degrees(const Vec3& radians) { return radians * kRadToDeg; }

int64_t KTime(double seconds) { return std::llround(seconds * static_cast<double>(kFbxTicksPerSecond)); }

void AddVec3(Node& p, const Vec3& v) { p.Float64(v.x()).Float64(v.y()).Float64(v.z()); }

// Whether joint j's scale leaves its rest scale in some frame of `clip`.
bool ScaleAnimated(const Clip& clip, int32_t j, const Vec3& rest) {
  if (!clip.has_scales()) return false;
  for (int64_t f = 0; f < clip.frame_count; ++f) {
    if (clip.scales[clip.index(f, j)] != rest) return true;
  }
  return false;
}

// Builds the Objects and Connections of one scene; counts what Definitions lists.
class SceneBuilder {
 public:
  SceneBuilder(const SceneInput& input, Diagnostics& diagnostics)
      : in_(input), skeleton_(*input.skeleton), diag_(diagnostics) {}

  bool Build(std::vector<Node>& top);

 private:
  int64_t NewId() { return next_id_++; }
  void Connect(int64_t child, int64_t parent) { connections_.Child("C").String("OO").Int64(child).Int64(parent); }
  void ConnectProperty(int64_t child, int64_t parent, std::string_view property) {
    connections_.Child("C").String("OP").Int64(child).Int64(parent).String(property);
  }
  Node& Object(const char* type, int64_t id, std::string_view name, std::string_view cls, std::string_view sub) {
    ++counts_[type];
    return objects_.Child(type).Int64(id).String(NameClass(name, cls)).String(sub);
  }
  bool Fail(const std::string& message) {
    diag_.Error(DiagCode::kInvalidArgument, SourceLocation::File(in_.file), message);
    return false;
  }

  int64_t AddLimb(const std::string& name, const Transform& rest, EulerOrder order, int64_t parent, uint8_t animated,
                  const std::vector<std::string>* channels, bool end_site);
  void AddJoints();
  void AddEndSites();
  bool AddClip(const Clip& clip, size_t c);
  void AddCurveNode(const char* name, const std::vector<Vec3>& values, const std::vector<int64_t>& times, int64_t model,
                    const char* property, int64_t layer);
  int64_t AddCurve(const std::vector<float>& values, const std::vector<int64_t>& times, double default_value);
  bool AddMesh(const skin::SkinnedMesh& sm, size_t m, const std::vector<Mat4>& rest_model);
  void AddGeometry(const skin::SkinnedMesh& sm, int64_t id, const std::string& name);
  void AddSkin(const skin::SkinnedMesh& sm, int64_t geometry, int64_t mesh_model, const std::string& name,
               const std::vector<Mat4>& bind);
  Node HeaderExtension() const;
  Node GlobalSettings() const;
  Node Documents() const;
  Node Definitions() const;
  Node Takes() const;

  const SceneInput& in_;
  const Skeleton& skeleton_;
  Diagnostics& diag_;
  int64_t next_id_ = 1000000;
  Node objects_{"Objects"};
  Node connections_{"Connections"};
  std::map<std::string, int32_t> counts_;  // object type -> count, for Definitions
  std::vector<int64_t> joint_models_;
  std::vector<std::vector<int64_t>> clip_times_;  // per clip, the KTime of every frame
  std::set<std::string> model_names_;
};

// A LimbNode: its NodeAttribute and Model, connected below `parent` (0 = the scene).
// `animated`: bit 0 translation, bit 1 rotation, bit 2 scaling (their properties become "A+").
// User properties (flag "U"; readers keep them as custom properties, Assimp as node metadata):
// "mocap_channels", the joint's channel names, and "mocap_end_site" on End Sites, so that our
// reader can give a BVH written from the file the source's layout back.
int64_t SceneBuilder::AddLimb(const std::string& name, const Transform& rest, EulerOrder order, int64_t parent,
                              uint8_t animated, const std::vector<std::string>* channels, bool end_site) {
  const int64_t attribute = NewId();
  Object("NodeAttribute", attribute, name, "NodeAttribute", "LimbNode").Child("TypeFlags").String("Skeleton");
  const int64_t model = NewId();
  Node& node = Object("Model", model, name, "Model", "LimbNode");
  model_names_.insert(name);
  node.Child("Version").Int32(232);
  Node& props = node.Child("Properties70");
  if (FbxRotationOrder(order) != 0) AddP(props, "RotationOrder", "enum", "", "").Int32(FbxRotationOrder(order));
  AddP(props, "RotationActive", "bool", "", "").Int32(1);
  AddP(props, "InheritType", "enum", "", "").Int32(1);  // RSrs: parent scale applies before the child's rotation
  AddP(props, "DefaultAttributeIndex", "int", "Integer", "").Int32(0);
  const Vec3 euler = Degrees(EulerFromQuat(rest.rotation.normalized(), order));
  AddVec3(AddP(props, "Lcl Translation", "Lcl Translation", "", (animated & 1) ? "A+" : "A"), rest.translation);
  AddVec3(AddP(props, "Lcl Rotation", "Lcl Rotation", "", (animated & 2) ? "A+" : "A"), euler);
  AddVec3(AddP(props, "Lcl Scaling", "Lcl Scaling", "", (animated & 4) ? "A+" : "A"), rest.scale);
  if (channels && !channels->empty()) {
    std::string text;
    for (const std::string& c : *channels) text += (text.empty() ? "" : " ") + c;
    AddP(props, "mocap_channels", "KString", "", "U").String(text);
  }
  if (end_site) AddP(props, "mocap_end_site", "bool", "", "U").Int32(1);
  node.Child("MultiLayer").Int32(0);
  node.Child("MultiTake").Int32(0);
  node.Child("Shading").Bool(true);
  node.Child("Culling").String("CullingOff");
  Connect(attribute, model);
  Connect(model, parent);
  return model;
}

void SceneBuilder::AddJoints() {
  const int32_t joints = skeleton_.joint_count();
  for (int32_t j = 0; j < joints; ++j) {
    const size_t ju = static_cast<size_t>(j);
    uint8_t animated = in_.clips.empty() ? 0 : 2;
    for (const Clip& clip : in_.clips) {
      if (clip.translation_animated[ju]) animated |= 1;
      if (ScaleAnimated(clip, j, skeleton_.rest_local[ju].scale)) animated |= 4;
    }
    const int32_t parent = skeleton_.parents[ju];
    const std::vector<std::string>* channels = ju < in_.channels.size() ? &in_.channels[ju] : nullptr;
    joint_models_.push_back(AddLimb(skeleton_.names[ju], skeleton_.rest_local[ju], in_.orders[ju],
                                    parent < 0 ? 0 : joint_models_[static_cast<size_t>(parent)], animated, channels,
                                    false));
  }
}

// End sites as leaf LimbNodes with unique names (an ASF leaf bone's end carries the bone's name).
void SceneBuilder::AddEndSites() {
  for (const EndSite& site : skeleton_.end_sites) {
    std::string name = site.name.empty() ? skeleton_.names[static_cast<size_t>(site.parent)] + "_end" : site.name;
    while (model_names_.count(name)) name += "_end";
    Transform t;
    t.translation = site.offset;
    AddLimb(name, t, EulerOrder::kXYZ, joint_models_[static_cast<size_t>(site.parent)], 0, nullptr, true);
  }
}

int64_t SceneBuilder::AddCurve(const std::vector<float>& values, const std::vector<int64_t>& times,
                               double default_value) {
  const int64_t id = NewId();
  Node& curve = Object("AnimationCurve", id, "", "AnimCurve", "");
  bool constant = true;
  for (float v : values) constant = constant && v == values[0];
  const size_t keys = constant ? 1 : values.size();
  curve.Child("Default").Float64(default_value);
  curve.Child("KeyVer").Int32(4008);
  curve.Child("KeyTime").Int64s(std::span<const int64_t>(times.data(), keys));
  curve.Child("KeyValueFloat").Float32s(std::span<const float>(values.data(), keys));
  const int32_t flags[1] = {kKeyAttrFlagsLinear};
  curve.Child("KeyAttrFlags").Int32s(flags);
  curve.Child("KeyAttrDataFloat").Float32s(kKeyAttrData);
  const int32_t refcount[1] = {static_cast<int32_t>(keys)};
  curve.Child("KeyAttrRefCount").Int32s(refcount);
  return id;
}

// An AnimationCurveNode "T", "R" or "S" of `model` with its d|X, d|Y, d|Z curves.
void SceneBuilder::AddCurveNode(const char* name, const std::vector<Vec3>& values, const std::vector<int64_t>& times,
                                int64_t model, const char* property, int64_t layer) {
  const int64_t id = NewId();
  Node& node = Object("AnimationCurveNode", id, name, "AnimCurveNode", "");
  Node& props = node.Child("Properties70");
  static constexpr const char* kAxes[3] = {"d|X", "d|Y", "d|Z"};
  for (int a = 0; a < 3; ++a) AddP(props, kAxes[a], "Number", "", "A").Float64(values[0][a]);
  Connect(id, layer);
  ConnectProperty(id, model, property);
  for (int a = 0; a < 3; ++a) {
    std::vector<float> track(values.size());
    for (size_t f = 0; f < values.size(); ++f) track[f] = static_cast<float>(values[f][a]);
    ConnectProperty(AddCurve(track, times, values[0][a]), id, kAxes[a]);
  }
}

// Clip c: a stack, its layer and the curves of every joint (rotations in the joint's order,
// each frame's Euler triple the one nearest the previous frame's).
bool SceneBuilder::AddClip(const Clip& clip, size_t c) {
  if (const std::string problem = clip.Validate(skeleton_); !problem.empty()) {
    return Fail("clip " + std::to_string(c) + ": " + problem);
  }
  std::vector<int64_t>& times = clip_times_.emplace_back();
  for (int64_t f = 0; f < clip.frame_count; ++f) {
    times.push_back(KTime(clip.start_time_s + static_cast<double>(f) * clip.frame_time_s));
    if (f > 0 && times.back() <= times[times.size() - 2]) {
      return Fail("clip '" + clip.name + "': key times are not increasing in FBX ticks at frame " + std::to_string(f));
    }
  }
  if (clip.frame_count < 1) return true;
  const int64_t stack = NewId();
  Node& stack_node =
      Object("AnimationStack", stack, clip.name.empty() ? "Take " + std::to_string(c) : clip.name, "AnimStack", "");
  stack_node.always_null_record = true;
  Node& props = stack_node.Child("Properties70");
  for (const char* name : {"LocalStart", "ReferenceStart"}) AddP(props, name, "KTime", "Time", "").Int64(0);
  for (const char* name : {"LocalStop", "ReferenceStop"}) AddP(props, name, "KTime", "Time", "").Int64(times.back());
  const int64_t layer = NewId();
  Object("AnimationLayer", layer, "BaseLayer", "AnimLayer", "").always_null_record = true;
  Connect(layer, stack);
  const size_t frames = static_cast<size_t>(clip.frame_count);
  std::vector<Vec3> values(frames);
  for (int32_t j = 0; j < skeleton_.joint_count(); ++j) {
    const size_t ju = static_cast<size_t>(j);
    for (size_t f = 0; f < frames; ++f) {
      const Mat3 m = clip.rotations[clip.index(static_cast<int64_t>(f), j)].normalized().toRotationMatrix();
      values[f] = f == 0 ? EulerFromMatrix(m, in_.orders[ju]) : EulerFromMatrixNear(m, in_.orders[ju], values[f - 1]);
    }
    for (Vec3& v : values) v = Degrees(v);
    AddCurveNode("R", values, times, joint_models_[ju], "Lcl Rotation", layer);
    if (clip.translation_animated[ju]) {
      for (size_t f = 0; f < frames; ++f) values[f] = clip.translation(static_cast<int64_t>(f), j);
      AddCurveNode("T", values, times, joint_models_[ju], "Lcl Translation", layer);
    }
    if (ScaleAnimated(clip, j, skeleton_.rest_local[ju].scale)) {
      for (size_t f = 0; f < frames; ++f) values[f] = clip.scales[clip.index(static_cast<int64_t>(f), j)];
      AddCurveNode("S", values, times, joint_models_[ju], "Lcl Scaling", layer);
    }
  }
  return true;
}

// Vertices in bind space, triangles as polygons (the last index of each stored as ~index), and
// normals and UVs per vertex.
void SceneBuilder::AddGeometry(const skin::SkinnedMesh& sm, int64_t id, const std::string& name) {
  const skin::Mesh& mesh = sm.mesh;
  const size_t vcount = mesh.vertex_count();
  const Eigen::Matrix4d& bind = sm.bind_from_mesh;
  const Eigen::Matrix3d normal_matrix = bind.block<3, 3>(0, 0).inverse().transpose();
  std::vector<double> positions(vcount * 3), normals(mesh.normals.empty() ? 0 : vcount * 3);
  for (size_t v = 0; v < vcount; ++v) {
    const Vec3 p =
        (bind * Vec3(mesh.positions[v * 3], mesh.positions[v * 3 + 1], mesh.positions[v * 3 + 2]).homogeneous())
            .head<3>();
    for (int c = 0; c < 3; ++c) positions[v * 3 + static_cast<size_t>(c)] = p[c];
    if (normals.empty()) continue;
    const Vec3 n =
        (normal_matrix * Vec3(mesh.normals[v * 3], mesh.normals[v * 3 + 1], mesh.normals[v * 3 + 2])).normalized();
    for (int c = 0; c < 3; ++c) normals[v * 3 + static_cast<size_t>(c)] = n.allFinite() ? n[c] : 0.0;
  }
  std::vector<int32_t> polygons(mesh.triangles.begin(), mesh.triangles.end());
  for (size_t i = 2; i < polygons.size(); i += 3) polygons[i] = ~polygons[i];
  Node& geometry = Object("Geometry", id, name, "Geometry", "Mesh");
  geometry.Child("GeometryVersion").Int32(124);
  geometry.Child("Vertices").Float64s(positions);
  geometry.Child("PolygonVertexIndex").Int32s(polygons);
  const auto add_element = [&](const char* type, const char* data_name, const char* layer_name,
                               const std::vector<double>& data) {
    Node& element = geometry.Child(type).Int32(0);
    element.Child("Version").Int32(101);
    element.Child("Name").String(layer_name);
    element.Child("MappingInformationType").String("ByVertice");
    element.Child("ReferenceInformationType").String("Direct");
    element.Child(data_name).Float64s(data);
  };
  std::vector<std::string> elements;
  if (!normals.empty()) {
    add_element("LayerElementNormal", "Normals", "", normals);
    elements.push_back("LayerElementNormal");
  }
  if (!mesh.uvs.empty()) {
    add_element("LayerElementUV", "UV", "UVMap", std::vector<double>(mesh.uvs.begin(), mesh.uvs.end()));
    elements.push_back("LayerElementUV");
  }
  Node& layer = geometry.Child("Layer").Int32(0);  // layer 0 names the elements above
  layer.Child("Version").Int32(100);
  for (const std::string& type : elements) {
    Node& element = layer.Child("LayerElement");
    element.Child("Type").String(type);
    element.Child("TypedIndex").Int32(0);
  }
}

// The skin deformer of a geometry: one cluster per skin joint, and the bind pose.
void SceneBuilder::AddSkin(const skin::SkinnedMesh& sm, int64_t geometry, int64_t mesh_model, const std::string& name,
                           const std::vector<Mat4>& bind) {
  const skin::SkinBinding& binding = sm.binding;
  const int64_t skin_id = NewId();
  Node& skin = Object("Deformer", skin_id, name, "Deformer", "Skin");
  skin.Child("Version").Int32(101);
  skin.Child("Link_DeformAcuracy").Float64(50.0);
  Connect(skin_id, geometry);
  std::vector<std::vector<int32_t>> indexes(binding.joints.size());
  std::vector<std::vector<double>> weights(binding.joints.size());
  const auto& inf = binding.influences;
  for (size_t v = 0; v + 1 < inf.offsets.size(); ++v) {
    for (uint32_t i = inf.offsets[v]; i < inf.offsets[v + 1]; ++i) {
      if (!(inf.weights[i] > 0)) continue;
      indexes[inf.joints[i]].push_back(static_cast<int32_t>(v));
      weights[inf.joints[i]].push_back(inf.weights[i]);
    }
  }
  for (size_t k = 0; k < binding.joints.size(); ++k) {
    const size_t joint = static_cast<size_t>(binding.joints[k]);
    const int64_t cluster_id = NewId();
    Node& cluster = Object("Deformer", cluster_id, skeleton_.names[joint], "SubDeformer", "Cluster");
    cluster.Child("Version").Int32(100);
    cluster.Child("UserData").String("").String("");
    if (!indexes[k].empty()) {
      cluster.Child("Indexes").Int32s(indexes[k]);
      cluster.Child("Weights").Float64s(weights[k]);
    }
    cluster.Child("Transform").Float64s(Matrix16(bind[k].inverse()));  // mesh (at the origin) -> joint at bind
    cluster.Child("TransformLink").Float64s(Matrix16(bind[k]));        // the joint's bind matrix
    Connect(cluster_id, skin_id);
    Connect(joint_models_[joint], cluster_id);
  }
  const int64_t pose_id = NewId();
  Node& pose = Object("Pose", pose_id, name, "Pose", "BindPose");
  pose.Child("Type").String("BindPose");
  pose.Child("Version").Int32(100);
  pose.Child("NbPoseNodes").Int32(static_cast<int32_t>(binding.joints.size() + 1));
  const auto pose_node = [&](int64_t node, const Mat4& matrix) {
    Node& entry = pose.Child("PoseNode");
    entry.Child("Node").Int64(node);
    entry.Child("Matrix").Float64s(Matrix16(matrix));
  };
  pose_node(mesh_model, Mat4::Identity());
  for (size_t k = 0; k < binding.joints.size(); ++k)
    pose_node(joint_models_[static_cast<size_t>(binding.joints[k])], bind[k]);
}

bool SceneBuilder::AddMesh(const skin::SkinnedMesh& sm, size_t m, const std::vector<Mat4>& rest_model) {
  std::string name = sm.mesh.name.empty() ? "mesh_" + std::to_string(m) : sm.mesh.name;
  while (model_names_.count(name)) name += "_mesh";
  model_names_.insert(name);
  if (const std::string problem = sm.mesh.Validate(); !problem.empty()) return Fail(name + ": " + problem);
  const skin::SkinBinding& binding = sm.binding;
  if (binding.influences.vertex_count() != sm.mesh.vertex_count() || binding.joints.empty()) {
    return Fail(name + ": needs skin joints and one influence row per vertex");
  }
  if (sm.mesh.vertex_count() > static_cast<size_t>(INT32_MAX))
    return Fail(name + ": more vertices than FBX's 32-bit indices address");
  std::vector<Mat4> bind(binding.joints.size());
  for (size_t k = 0; k < binding.joints.size(); ++k) {
    const int32_t j = binding.joints[k];
    if (j < 0 || j >= skeleton_.joint_count())
      return Fail(name + ": skin joint " + std::to_string(j) + " out of range");
    bind[k] = binding.inverse_bind.size() == binding.joints.size() ? Mat4(binding.inverse_bind[k].inverse())
                                                                   : rest_model[static_cast<size_t>(j)];
  }
  if (!sm.mesh.morph_position_deltas.empty()) {
    diag_.Warning(
        DiagCode::kLossy, SourceLocation::File(in_.file),
        name + ": " + std::to_string(sm.mesh.morph_position_deltas.size()) + " morph targets not written to FBX");
  }
  const int64_t model = NewId();
  Node& node = Object("Model", model, name, "Model", "Mesh");
  node.Child("Version").Int32(232);
  Node& props = node.Child("Properties70");
  AddP(props, "InheritType", "enum", "", "").Int32(1);
  AddP(props, "DefaultAttributeIndex", "int", "Integer", "").Int32(0);
  node.Child("MultiLayer").Int32(0);
  node.Child("MultiTake").Int32(0);
  node.Child("Shading").Bool(true);
  node.Child("Culling").String("CullingOff");
  Connect(model, 0);
  const int64_t geometry = NewId();
  AddGeometry(sm, geometry, name);
  Connect(geometry, model);
  AddSkin(sm, geometry, model, name, bind);
  return true;
}

Node SceneBuilder::HeaderExtension() const {
  Node header("FBXHeaderExtension");
  header.Child("FBXHeaderVersion").Int32(1003);
  header.Child("FBXVersion").Int32(static_cast<int32_t>(in_.version));
  header.Child("EncryptionType").Int32(0);
  Node& stamp = header.Child("CreationTimeStamp");  // fixed: the output depends on the input only
  const std::pair<const char*, int32_t> fields[] = {{"Version", 1000}, {"Year", 1970},    {"Month", 1},
                                                    {"Day", 1},        {"Hour", 10},      {"Minute", 0},
                                                    {"Second", 0},     {"Millisecond", 0}};
  for (const auto& [name, value] : fields) stamp.Child(name).Int32(value);
  header.Child("Creator").String(in_.creator);
  Node& info = header.Child("SceneInfo").String(NameClass("GlobalInfo", "SceneInfo")).String("UserData");
  info.Child("Type").String("UserData");
  info.Child("Version").Int32(100);
  Node& meta = info.Child("MetaData");
  meta.Child("Version").Int32(100);
  for (const char* name : {"Title", "Subject", "Author", "Keywords", "Revision", "Comment"})
    meta.Child(name).String("");
  Node& props = info.Child("Properties70");
  AddP(props, "Original", "Compound", "", "");
  AddP(props, "Original|ApplicationVendor", "KString", "", "").String("mocapkit");
  AddP(props, "Original|ApplicationName", "KString", "", "").String(in_.creator);
  AddP(props, "Original|DateTime_GMT", "DateTime", "", "").String("01/01/1970 00:00:00.000");
  AddP(props, "LastSaved", "Compound", "", "");
  AddP(props, "LastSaved|ApplicationVendor", "KString", "", "").String("mocapkit");
  AddP(props, "LastSaved|ApplicationName", "KString", "", "").String(in_.creator);
  AddP(props, "LastSaved|DateTime_GMT", "DateTime", "", "").String("01/01/1970 00:00:00.000");
  return header;
}

// The FBX (axis index, sign) of a signed axis.
std::pair<int32_t, int32_t> AxisIndexSign(Axis axis) {
  return {static_cast<int32_t>(axis) / 2, static_cast<int32_t>(axis) % 2 ? -1 : 1};
}

Node SceneBuilder::GlobalSettings() const {
  const CoordinateSystem& coords = skeleton_.coords;
  const auto [up, up_sign] = AxisIndexSign(coords.axes.up);
  const auto [front, front_sign] = AxisIndexSign(coords.axes.forward);
  // Right-handed (the writer makes sure): coord x up = front, so coord = up x front.
  const Vec3 coord_vector = AxisVector(coords.axes.up).cross(AxisVector(coords.axes.forward));
  int32_t coord = 0;
  for (int a = 0; a < 3; ++a) coord = std::abs(coord_vector[a]) > 0.5 ? a : coord;
  const int32_t coord_sign = coord_vector[coord] < 0 ? -1 : 1;
  Node settings("GlobalSettings");
  settings.Child("Version").Int32(1000);
  Node& p = settings.Child("Properties70");
  const std::pair<const char*, int32_t> axes[] = {
      {"UpAxis", up},       {"UpAxisSign", up_sign},       {"FrontAxis", front},   {"FrontAxisSign", front_sign},
      {"CoordAxis", coord}, {"CoordAxisSign", coord_sign}, {"OriginalUpAxis", up}, {"OriginalUpAxisSign", up_sign}};
  for (const auto& [name, value] : axes) AddP(p, name, "int", "Integer", "").Int32(value);
  const double centimetres_per_unit = coords.meters_per_unit * 100.0;
  AddP(p, "UnitScaleFactor", "double", "Number", "").Float64(centimetres_per_unit);
  AddP(p, "OriginalUnitScaleFactor", "double", "Number", "").Float64(centimetres_per_unit);
  AddVec3(AddP(p, "AmbientColor", "ColorRGB", "Color", ""), Vec3::Zero());
  AddP(p, "DefaultCamera", "KString", "", "").String("Producer Perspective");
  const FrameRate rate = in_.clips.empty() ? FrameRate::Rational(30, 1) : in_.clips[0].rate;
  AddP(p, "TimeMode", "enum", "", "").Int32(FbxTimeMode(rate));
  AddP(p, "TimeSpanStart", "KTime", "Time", "").Int64(0);
  const bool keyed = !clip_times_.empty() && !clip_times_[0].empty();
  AddP(p, "TimeSpanStop", "KTime", "Time", "").Int64(keyed ? clip_times_[0].back() : kFbxTicksPerSecond);
  AddP(p, "CustomFrameRate", "double", "Number", "").Float64(rate.fps());
  return settings;
}

Node SceneBuilder::Documents() const {
  Node documents("Documents");
  documents.Child("Count").Int32(1);
  Node& document = documents.Child("Document").Int64(next_id_).String("Scene").String("Scene");
  Node& props = document.Child("Properties70");
  AddP(props, "SourceObject", "object", "", "");
  const std::string stack = in_.clips.empty() ? "" : (in_.clips[0].name.empty() ? "Take 0" : in_.clips[0].name);
  AddP(props, "ActiveAnimStackName", "KString", "", "").String(stack);
  document.Child("RootNode").Int64(0);
  return documents;
}

Node SceneBuilder::Definitions() const {
  Node definitions("Definitions");
  definitions.Child("Version").Int32(100);
  int32_t total = 1;
  for (const auto& [type, count] : counts_) total += count;
  definitions.Child("Count").Int32(total);
  definitions.Child("ObjectType").String("GlobalSettings").Child("Count").Int32(1);
  for (const auto& [type, count] : counts_) definitions.Child("ObjectType").String(type).Child("Count").Int32(count);
  return definitions;
}

Node SceneBuilder::Takes() const {
  Node takes("Takes");
  takes.Child("Current").String("");
  for (size_t c = 0; c < in_.clips.size(); ++c) {
    if (clip_times_[c].empty()) continue;
    const std::string name = in_.clips[c].name.empty() ? "Take " + std::to_string(c) : in_.clips[c].name;
    Node& take = takes.Child("Take").String(name);
    take.Child("FileName").String(name + ".tak");
    take.Child("LocalTime").Int64(0).Int64(clip_times_[c].back());
    take.Child("ReferenceTime").Int64(0).Int64(clip_times_[c].back());
  }
  return takes;
}

bool SceneBuilder::Build(std::vector<Node>& top) {
  if (in_.orders.size() != static_cast<size_t>(skeleton_.joint_count()))
    return Fail("one rotation order per joint expected");
  AddJoints();
  AddEndSites();
  const std::vector<Mat4> rest_model = RestModelTransforms(skeleton_);
  for (size_t m = 0; m < in_.meshes.size(); ++m) {
    if (!AddMesh(in_.meshes[m], m, rest_model)) return false;
  }
  for (size_t c = 0; c < in_.clips.size(); ++c) {
    if (!AddClip(in_.clips[c], c)) return false;
  }
  top.push_back(HeaderExtension());
  if (in_.binary)
    top.emplace_back("FileId").Raw(std::string_view(reinterpret_cast<const char*>(kFileId), sizeof kFileId));
  top.emplace_back("CreationTime").String(kCreationTime);
  top.emplace_back("Creator").String(in_.creator);
  top.push_back(GlobalSettings());
  top.push_back(Documents());
  top.emplace_back("References");
  top.push_back(Definitions());
  top.push_back(std::move(objects_));
  top.push_back(std::move(connections_));
  top.push_back(Takes());
  return true;
}

}  // namespace

bool BuildScene(const SceneInput& input, std::vector<Node>& top, Diagnostics& diagnostics) {
  SceneBuilder builder(input, diagnostics);
  return builder.Build(top);
}

}  // namespace mocap::formats::fbx
