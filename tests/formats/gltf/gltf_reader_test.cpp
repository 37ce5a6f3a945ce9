// SPDX-License-Identifier: MIT
// glTF reader: decoding of every accessor form, sampler semantics, and hostile input (bad
// ranges, cycles, skins, GLB chunks, URIs, huge counts) -> diagnostics with a JSON pointer or
// byte offset, never a crash.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "base64.h"
#include "mocap/formats/gltf.h"
#include "test_data.h"
#include "test_math.h"

namespace mocap::formats {
namespace {

using nlohmann::json;

using test::Base64;

template <class T>
void Append(std::string& bin, std::initializer_list<T> values) {
  for (T v : values) bin.append(reinterpret_cast<const char*>(&v), sizeof v);
}

// A minimal valid document: two nodes (root + child), one animation on the child.
// Buffer layout: [0,8) times f32 x2, [8,40) rotations f32 vec4 x2.
json BaseDoc(std::string& bin) {
  bin.clear();
  Append<float>(bin, {0.0f, 1.0f});
  Append<float>(bin, {0, 0, 0, 1, 0, 0.70710678f, 0, 0.70710678f});
  json doc = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"name", "root"}, {"children", {1}}}, {{"name", "child"}, {"translation", {0, 1, 0}}}}},
      {"bufferViews", {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 8}}, {{"buffer", 0}, {"byteOffset", 8}, {"byteLength", 32}}}},
      {"accessors",
       {{{"bufferView", 0}, {"componentType", 5126}, {"count", 2}, {"type", "SCALAR"}, {"min", {0}}, {"max", {1}}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", 2}, {"type", "VEC4"}}}},
      {"animations",
       {{{"name", "turn"},
         {"channels", {{{"sampler", 0}, {"target", {{"node", 1}, {"path", "rotation"}}}}}},
         {"samplers", {{{"input", 0}, {"output", 1}, {"interpolation", "LINEAR"}}}}}}},
  };
  return doc;
}

void SetBuffer(json& doc, const std::string& bin) {
  doc["buffers"] = {{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + Base64(bin)}}};
}

ParseResult<GltfAsset> ParseText(const std::string& text, const std::string& base_dir = {}) {
  return ParseGltf(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()), "test.gltf",
                   base_dir, GltfReadOptions{});
}
ParseResult<GltfAsset> ParseDoc(const json& doc) { return ParseText(doc.dump()); }

// The first error's JSON pointer (or "" if none).
std::string FirstErrorPointer(const Diagnostics& d) {
  for (const auto& item : d.items()) {
    if (item.severity == Severity::kError) return item.where.json_pointer;
  }
  return "<no error>";
}
DiagCode FirstErrorCode(const Diagnostics& d) {
  for (const auto& item : d.items()) {
    if (item.severity == Severity::kError) return item.code;
  }
  return DiagCode::kIo;
}

TEST(GltfReader, ParsesMinimalDocumentAndSamplesSlerp) {
  std::string bin;
  json doc = BaseDoc(bin);
  SetBuffer(doc, bin);
  auto r = ParseDoc(doc);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  const GltfAsset& a = *r.value;
  ASSERT_EQ(a.nodes.size(), 2u);
  EXPECT_EQ(a.nodes[1].parent, 0);
  ASSERT_EQ(a.animations.size(), 1u);
  EXPECT_EQ(FindGltfAnimation(a, "turn"), 0);
  EXPECT_EQ(FindGltfAnimation(a, "0"), 0);
  EXPECT_FALSE(FindGltfAnimation(a, "1").has_value());
  const std::vector<double> times = {-1.0, 0.5, 2.0};
  const auto world = SampleNodeWorld(a, 0, times);
  const Quat half = QuatFromXYZW(0, std::sin(kPi / 8), 0, std::cos(kPi / 8));
  EXPECT_TRUE(test::QuatNear(*WorldRotation(world[1 * 2 + 1]), half, 1e-6));
  EXPECT_TRUE(test::QuatNear(*WorldRotation(world[0 * 2 + 1]), QuatIdentity(), 1e-7));      // clamped before
  EXPECT_TRUE(test::QuatNear(*WorldRotation(world[2 * 2 + 1]), QuatFromXYZW(0, 0.70710678, 0, 0.70710678), 1e-6));
  EXPECT_NEAR((world[1 * 2 + 1].topRightCorner<3, 1>() - Vec3(0, 1, 0)).norm(), 0, 1e-12);
}

TEST(GltfReader, DecodesNormalizedAndSparseAccessors) {
  std::string bin;
  json doc = BaseDoc(bin);
  // Rotation output as normalized int16 (allowed by the spec), and a sparse scale track.
  const size_t rot_offset = bin.size();
  Append<int16_t>(bin, {0, 0, 0, 32767, 0, 23170, 0, 23170});
  const size_t idx_offset = bin.size();
  Append<uint8_t>(bin, {1, 0, 0, 0});  // sparse index 1 (+ padding)
  const size_t val_offset = bin.size();
  Append<float>(bin, {2.0f, 3.0f, 4.0f});
  const size_t base_offset = bin.size();
  Append<float>(bin, {1, 1, 1, 1, 1, 1});
  doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", rot_offset}, {"byteLength", 16}});
  doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", idx_offset}, {"byteLength", 1}});
  doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", val_offset}, {"byteLength", 12}});
  doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", base_offset}, {"byteLength", 24}});
  doc["accessors"].push_back({{"bufferView", 2}, {"componentType", 5122}, {"normalized", true}, {"count", 2}, {"type", "VEC4"}});
  doc["accessors"].push_back({{"bufferView", 5},
                              {"componentType", 5126},
                              {"count", 2},
                              {"type", "VEC3"},
                              {"sparse",
                               {{"count", 1},
                                {"indices", {{"bufferView", 3}, {"componentType", 5121}}},
                                {"values", {{"bufferView", 4}}}}}});
  doc["animations"][0]["samplers"] = {{{"input", 0}, {"output", 2}, {"interpolation", "STEP"}},
                                      {{"input", 0}, {"output", 3}, {"interpolation", "LINEAR"}}};
  doc["animations"][0]["channels"] = {{{"sampler", 0}, {"target", {{"node", 1}, {"path", "rotation"}}}},
                                      {{"sampler", 1}, {"target", {{"node", 1}, {"path", "scale"}}}}};
  SetBuffer(doc, bin);
  auto r = ParseDoc(doc);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  const auto& tracks = r.value->animations[0].tracks;
  ASSERT_EQ(tracks.size(), 2u);
  EXPECT_DOUBLE_EQ(tracks[0].values[3], 1.0);
  EXPECT_DOUBLE_EQ(tracks[0].values[5], 23170.0 / 32767.0);
  EXPECT_EQ(tracks[1].values, (std::vector<double>{1, 1, 1, 2, 3, 4}));
  // STEP holds the first key until t reaches 1.
  std::vector<Mat4> local;
  SampleNodeLocal(*r.value, 0, 0.999, local);
  EXPECT_TRUE(test::QuatNear(*WorldRotation(local[1]), QuatIdentity(), 1e-12));
  SampleNodeLocal(*r.value, 0, 0.5, local);
  const double scale_x = local[1].block<3, 1>(0, 0).norm();
  EXPECT_NEAR(scale_x, 1.5, 1e-12);
}

TEST(GltfReader, CubicSplineScalesTangentsByKeyInterval) {
  std::string bin;
  json doc = BaseDoc(bin);
  // Translation, 2 keys at t=0 and t=2: (in, value, out) per key; out-tangent of key 0 = (1,0,0).
  const size_t time_offset = bin.size();
  Append<float>(bin, {0.0f, 2.0f});
  const size_t out_offset = bin.size();
  Append<float>(bin, {0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0});
  doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", time_offset}, {"byteLength", 8}});
  doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", out_offset}, {"byteLength", 72}});
  doc["accessors"].push_back({{"bufferView", 2}, {"componentType", 5126}, {"count", 2}, {"type", "SCALAR"}, {"min", {0}}, {"max", {2}}});
  doc["accessors"].push_back({{"bufferView", 3}, {"componentType", 5126}, {"count", 6}, {"type", "VEC3"}});
  doc["animations"][0]["samplers"].push_back({{"input", 2}, {"output", 3}, {"interpolation", "CUBICSPLINE"}});
  doc["animations"][0]["channels"].push_back({{"sampler", 1}, {"target", {{"node", 0}, {"path", "translation"}}}});
  SetBuffer(doc, bin);
  auto r = ParseDoc(doc);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  std::vector<Mat4> local;
  SampleNodeLocal(*r.value, 0, 1.0, local);
  // p(u=0.5) = dt * (u^3 - 2u^2 + u) * b0 = 2 * 0.125 = 0.25
  EXPECT_NEAR(local[0](0, 3), 0.25, 1e-12);
}

TEST(GltfReader, DecomposesMatrixNodes) {
  std::string bin;
  json doc = BaseDoc(bin);
  doc["nodes"][0]["matrix"] = {0, 0, -2, 0, 0, 2, 0, 0, 2, 0, 0, 0, 1, 2, 3, 1};  // Ry(90) * S(2), T(1,2,3)
  SetBuffer(doc, bin);
  auto r = ParseDoc(doc);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  const GltfNode& n = r.value->nodes[0];
  EXPECT_TRUE(n.has_matrix);
  EXPECT_NEAR((n.rest.translation - Vec3(1, 2, 3)).norm(), 0, 1e-12);
  EXPECT_NEAR((n.rest.scale - Vec3(2, 2, 2)).norm(), 0, 1e-12);
  EXPECT_TRUE(test::QuatNear(n.rest.rotation, QuatFromXYZW(0, std::sqrt(0.5), 0, std::sqrt(0.5)), 1e-12));
  EXPECT_NEAR((n.rest.ToMatrix() - n.matrix).norm(), 0, 1e-12);
}

struct HostileCase {
  const char* name;
  std::function<void(json&)> patch;
  DiagCode code;
  const char* pointer;
};

TEST(GltfReader, RejectsHostileDocumentsWithPointer) {
  const std::vector<HostileCase> cases = {
      {"accessor beyond view", [](json& d) { d["accessors"][1]["count"] = 3; }, DiagCode::kGltfAccessor, "/accessors/1"},
      {"accessor offset beyond view", [](json& d) { d["accessors"][1]["byteOffset"] = 4; }, DiagCode::kGltfAccessor, "/accessors/1"},
      {"huge count", [](json& d) { d["accessors"][1]["count"] = 4611686018427387904ull; }, DiagCode::kGltfLimit, "/accessors/1/count"},
      {"count overflowing stride math",
       [](json& d) {
         d["bufferViews"][1]["byteStride"] = 16;
         d["accessors"][1]["count"] = 1152921504606846977ull;
       },
       DiagCode::kGltfLimit, "/accessors/1/count"},
      {"view beyond buffer", [](json& d) { d["bufferViews"][1]["byteLength"] = 400; }, DiagCode::kGltfAccessor, "/bufferViews/1"},
      {"cycle", [](json& d) { d["nodes"][1]["children"] = {0}; d["scenes"][0]["nodes"] = json::array(); }, DiagCode::kGltfNodeGraph, "/nodes/0"},
      {"self child", [](json& d) { d["nodes"][1]["children"] = {1}; }, DiagCode::kGltfNodeGraph, "/nodes/1/children/0"},
      {"two parents",
       [](json& d) {
         d["nodes"].push_back({{"name", "other"}, {"children", {1}}});
       },
       DiagCode::kGltfNodeGraph, "/nodes/2/children/0"},
      {"child out of range", [](json& d) { d["nodes"][1]["children"] = {7}; }, DiagCode::kGltfNodeGraph, "/nodes/1/children/0"},
      {"scene root is a child", [](json& d) { d["scenes"][0]["nodes"] = {1}; }, DiagCode::kGltfNodeGraph, "/scenes/0/nodes/0"},
      {"matrix and TRS",
       [](json& d) {
         d["nodes"][0]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 5, 0, 0, 1};
         d["nodes"][0]["scale"] = {2, 2, 2};
       },
       DiagCode::kGltfNodeGraph, "/nodes/0"},
      {"animated matrix node",
       [](json& d) { d["nodes"][1].erase("translation"); d["nodes"][1]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; },
       DiagCode::kGltfAnimation, "/animations/0/channels/0/target/node"},
      {"decreasing times",
       [](json& d) {
         d["accessors"][0]["bufferView"] = 1;  // floats 1, 0 at byte 12 of the rotation data
         d["accessors"][0]["byteOffset"] = 12;
       },
       DiagCode::kGltfAnimation, "/animations/0/samplers/0/input"},
      {"sampler out of range", [](json& d) { d["animations"][0]["channels"][0]["sampler"] = 3; }, DiagCode::kGltfAnimation, "/animations/0/channels/0/sampler"},
      {"target node out of range", [](json& d) { d["animations"][0]["channels"][0]["target"]["node"] = 9; }, DiagCode::kGltfAnimation, "/animations/0/channels/0/target/node"},
      {"input is not float", [](json& d) { d["accessors"][0]["componentType"] = 5125; }, DiagCode::kGltfAnimation, "/animations/0/samplers/0/input"},
      {"bad component type", [](json& d) { d["accessors"][1]["componentType"] = 5130; }, DiagCode::kGltfJson, ""},
      {"skin joint out of range",
       [](json& d) { d["skins"] = {{{"joints", {0, 5}}}}; },
       DiagCode::kGltfSkin, "/skins/0/joints/1"},
      {"skin joint twice", [](json& d) { d["skins"] = {{{"joints", {1, 1}}}}; }, DiagCode::kGltfSkin, "/skins/0/joints/1"},
      {"required extension", [](json& d) { d["extensionsRequired"] = {"KHR_draco_mesh_compression"}; }, DiagCode::kGltfUnsupported, "/extensionsRequired/0"},
      {"version 1", [](json& d) { d["asset"]["version"] = "1.0"; }, DiagCode::kGltfUnsupported, "/asset/version"},
      {"zero byteLength", [](json& d) { d["buffers"][0]["byteLength"] = 0; }, DiagCode::kGltfLimit, "/buffers/0/byteLength"},
      {"huge byteLength", [](json& d) { d["buffers"][0]["byteLength"] = 9007199254740993ull; }, DiagCode::kGltfLimit, "/buffers/0/byteLength"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    std::string bin;
    json doc = BaseDoc(bin);
    SetBuffer(doc, bin);
    c.patch(doc);
    auto r = ParseDoc(doc);
    EXPECT_FALSE(r.value.has_value());
    ASSERT_TRUE(r.diagnostics.HasErrors());
    if (c.code != DiagCode::kGltfJson) {
      EXPECT_EQ(FirstErrorCode(r.diagnostics), c.code) << r.diagnostics.FormatAll();
      EXPECT_EQ(FirstErrorPointer(r.diagnostics), c.pointer) << r.diagnostics.FormatAll();
    }
  }
}

TEST(GltfReader, SkinJointOutsideTheSceneOrTreeIsAnError) {
  std::string bin;
  json doc = BaseDoc(bin);
  // Node 2 holds the skinned mesh in scene 0; the joint (node 3) is only in scene 1.
  const size_t pos_offset = bin.size();
  Append<float>(bin, {0, 0, 0, 1, 0, 0, 0, 1, 0});
  const size_t joint_offset = bin.size();
  Append<uint16_t>(bin, {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0});
  const size_t weight_offset = bin.size();
  Append<float>(bin, {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0});
  doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", pos_offset}, {"byteLength", 36}});
  doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", joint_offset}, {"byteLength", 24}});
  doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", weight_offset}, {"byteLength", 48}});
  doc["accessors"].push_back({{"bufferView", 2}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}, {"min", {0, 0, 0}}, {"max", {1, 1, 0}}});
  doc["accessors"].push_back({{"bufferView", 3}, {"componentType", 5123}, {"count", 3}, {"type", "VEC4"}});
  doc["accessors"].push_back({{"bufferView", 4}, {"componentType", 5126}, {"count", 3}, {"type", "VEC4"}});
  json attributes = json::object({{"POSITION", 2}, {"JOINTS_0", 3}, {"WEIGHTS_0", 4}});
  json primitive = json::object({{"attributes", attributes}});
  doc["meshes"] = json::array({json::object({{"primitives", json::array({primitive})}})});
  doc["nodes"].push_back({{"mesh", 0}, {"skin", 0}});
  doc["nodes"].push_back({{"name", "elsewhere"}});
  doc["skins"] = {{{"joints", {3}}}};
  doc["scenes"] = {{{"nodes", {0, 2}}}, {{"nodes", {3}}}};
  SetBuffer(doc, bin);
  auto r = ParseDoc(doc);
  ASSERT_FALSE(r.value.has_value());
  EXPECT_EQ(FirstErrorCode(r.diagnostics), DiagCode::kGltfSkin);
  EXPECT_EQ(FirstErrorPointer(r.diagnostics), "/skins/0/joints/0");
  // The same joint in no scene at all (glTF-Asset-Generator Animation_Skin_03) is a warning.
  doc["scenes"] = {{{"nodes", {0, 2}}}};
  auto ok = ParseDoc(doc);
  ASSERT_TRUE(ok.ok()) << ok.diagnostics.FormatAll();
  EXPECT_GE(ok.diagnostics.warning_count(), 1u);
  // Joints in two node trees (node 1 under scene root 0, node 3 detached): no common root.
  doc["skins"] = {{{"joints", {1, 3}}}};
  auto split = ParseDoc(doc);
  ASSERT_FALSE(split.value.has_value());
  EXPECT_EQ(FirstErrorCode(split.diagnostics), DiagCode::kGltfSkin);
  EXPECT_EQ(FirstErrorPointer(split.diagnostics), "/skins/0/joints/1");
  // A `skeleton` that is no ancestor of the joints: a warning (nothing uses it).
  doc["skins"] = {{{"joints", {3}}, {"skeleton", 0}}};
  auto hint = ParseDoc(doc);
  ASSERT_TRUE(hint.ok()) << hint.diagnostics.FormatAll();
  EXPECT_NE(hint.diagnostics.FormatAll().find("/skins/0/skeleton"), std::string::npos) << hint.diagnostics.FormatAll();
  doc["skins"] = {{{"joints", {3}}}};
  // A joint index beyond the skin's joints.
  bin.replace(joint_offset, 2, std::string("\x05\x00", 2));
  SetBuffer(doc, bin);
  auto bad = ParseDoc(doc);
  ASSERT_FALSE(bad.value.has_value());
  EXPECT_EQ(FirstErrorCode(bad.diagnostics), DiagCode::kGltfSkin);
}

TEST(GltfReader, RefusesUrisOutsideTheAssetFolder) {
  const auto dir = test::TempDir("gltf_uri");
  std::ofstream(dir / "inside.bin", std::ios::binary) << std::string(40, '\0');
  const std::vector<std::string> refused = {
      "../inside.bin", "sub/../../x.bin", "%2e%2e/inside.bin", "%2E%2E%2Finside.bin", "/etc/passwd",
      "file:///etc/passwd", "http://169.254.169.254/x", "C:\\Windows\\win.ini", "\\\\host\\share\\x", "~/.ssh/id_rsa",
      "$HOME/x.bin", "a.bin%00.png", "NUL.bin", "x.bin:stream", "%", "a//b.bin", "..%2finside.bin", "CON"};
  for (const std::string& uri : refused) {
    SCOPED_TRACE(uri);
    std::string bin;
    json doc = BaseDoc(bin);
    doc["buffers"] = {{{"byteLength", 40}, {"uri", uri}}};
    auto r = ParseText(doc.dump(), dir.string());
    ASSERT_FALSE(r.value.has_value());
    EXPECT_EQ(FirstErrorCode(r.diagnostics), DiagCode::kGltfUri) << r.diagnostics.FormatAll();
    EXPECT_EQ(FirstErrorPointer(r.diagnostics), "/buffers/0/uri");
  }
  // Allowed: a file inside the folder, also when percent-encoded; "A..B" is a legal name.
  std::ofstream(dir / "A..B.bin", std::ios::binary) << std::string(40, '\0');
  for (const std::string uri : {"inside.bin", "%69nside.bin", "A..B.bin", "./inside.bin"}) {
    SCOPED_TRACE(uri);
    std::string bin;
    json doc = BaseDoc(bin);
    doc["buffers"] = {{{"byteLength", 40}, {"uri", uri}}};
    auto r = ParseText(doc.dump(), dir.string());
    EXPECT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  }
  // A symbolic link inside the folder that points outside is refused at open time.
  ASSERT_EQ(::symlink("/etc/hostname", (dir / "link.bin").c_str()), 0);
  std::string bin;
  json doc = BaseDoc(bin);
  doc["buffers"] = {{{"byteLength", 40}, {"uri", "link.bin"}}};
  auto r = ParseText(doc.dump(), dir.string());
  EXPECT_FALSE(r.value.has_value());
  // No base folder: external files are refused entirely.
  doc["buffers"] = {{{"byteLength", 40}, {"uri", "inside.bin"}}};
  auto none = ParseText(doc.dump());
  EXPECT_FALSE(none.value.has_value());
  EXPECT_EQ(FirstErrorCode(none.diagnostics), DiagCode::kGltfUri);
  std::filesystem::remove_all(dir);
}

TEST(GltfReader, RefusesDeepJsonNesting) {
  std::string text = "{\"asset\":{\"version\":\"2.0\",\"extras\":";
  for (int i = 0; i < 100000; ++i) text += "[";
  for (int i = 0; i < 100000; ++i) text += "]";
  text += "}}";
  auto r = ParseText(text);
  ASSERT_FALSE(r.value.has_value());
  EXPECT_EQ(FirstErrorCode(r.diagnostics), DiagCode::kGltfLimit);
  EXPECT_TRUE(r.diagnostics.items()[0].where.has_byte_offset);
}

TEST(GltfReader, HandlesDeepNodeChainsWithoutRecursion) {
  json doc = {{"asset", {{"version", "2.0"}}}, {"nodes", json::array()}};
  const int depth = 200;
  for (int i = 0; i < depth; ++i) {
    json node = {{"translation", {0, 1, 0}}};
    if (i + 1 < depth) node["children"] = {i + 1};
    doc["nodes"].push_back(node);
  }
  doc["scenes"] = {{{"nodes", {0}}}};
  auto r = ParseDoc(doc);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  const double t0 = 0;
  const auto world = SampleNodeWorld(*r.value, -1, std::span<const double>(&t0, 1));
  EXPECT_NEAR(world.back()(1, 3), depth, 1e-9);
  GltfReadOptions shallow;
  shallow.limits.max_depth = 50;
  const std::string text = doc.dump();
  auto limited = ParseGltf(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()), "deep.gltf", {}, shallow);
  EXPECT_FALSE(limited.value.has_value());
  EXPECT_EQ(FirstErrorCode(limited.diagnostics), DiagCode::kGltfLimit);
}

std::string SmallGlb() {
  Skeleton skeleton;
  Transform t;
  skeleton.AddJoint("hips", -1, t);
  t.translation = Vec3(0, 1, 0);
  skeleton.AddJoint("spine", 0, t);
  Clip clip = Clip::AtRest(skeleton, 3, 1.0 / 30);
  for (int64_t f = 0; f < 3; ++f) clip.rotations[clip.index(f, 1)] = Quat(Eigen::AngleAxisd(0.1 * f, Vec3::UnitX()));
  Diagnostics diag;
  return WriteGlbBytes(skeleton, std::span<const Clip>(&clip, 1), {}, GltfWriteOptions{}, diag);
}

ParseResult<GltfAsset> ParseBytes(const std::string& bytes) {
  return ParseGltf(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()), "t.glb", {},
                   GltfReadOptions{});
}

TEST(GltfReader, RejectsBadGlbChunksWithByteOffset) {
  const std::string glb = SmallGlb();
  ASSERT_TRUE(ParseBytes(glb).ok()) << ParseBytes(glb).diagnostics.FormatAll();
  auto with_u32 = [&](size_t offset, uint32_t v) {
    std::string b = glb;
    std::memcpy(b.data() + offset, &v, 4);
    return b;
  };
  uint32_t json_len;
  std::memcpy(&json_len, glb.data() + 12, 4);
  const struct {
    std::string bytes;
    uint64_t offset;
  } cases[] = {
      {with_u32(12, 0x7ffffff0u), 12},              // JSON chunk longer than the file
      {with_u32(12, json_len + 1), 12},             // not a multiple of 4
      {with_u32(20 + json_len, 0xfffffff0u), 20 + json_len},  // BIN chunk too long
      {with_u32(8, static_cast<uint32_t>(glb.size() + 4)), 8},  // header length mismatch
      {with_u32(4, 1), 4},                          // version 1
      {with_u32(16, 0x004E4942), 16},               // first chunk not JSON
  };
  for (const auto& c : cases) {
    auto r = ParseBytes(c.bytes);
    ASSERT_FALSE(r.value.has_value());
    EXPECT_EQ(FirstErrorCode(r.diagnostics), DiagCode::kGltfGlb) << r.diagnostics.FormatAll();
    EXPECT_TRUE(r.diagnostics.items()[0].where.has_byte_offset);
    EXPECT_EQ(r.diagnostics.items()[0].where.byte_offset, c.offset);
  }
}

TEST(GltfReader, RejectsEveryTruncatedPrefix) {
  const std::string glb = SmallGlb();
  for (size_t n = 0; n < glb.size(); ++n) {
    auto r = ParseBytes(glb.substr(0, n));
    ASSERT_FALSE(r.value.has_value()) << "prefix " << n;
    ASSERT_TRUE(r.diagnostics.HasErrors());
  }
}

TEST(GltfReader, SurvivesEveryBytePatch) {
  const std::string glb = SmallGlb();
  size_t accepted = 0;
  for (size_t i = 0; i < glb.size(); ++i) {
    for (uint8_t v : {uint8_t(0x00), uint8_t(0xff), uint8_t(glb[i] + 1), uint8_t(glb[i] - 1)}) {
      std::string b = glb;
      b[i] = static_cast<char>(v);
      auto r = ParseBytes(b);
      if (r.value) {
        ++accepted;
        const double t = 0.05;
        (void)SampleNodeWorld(*r.value, r.value->animations.empty() ? -1 : 0, std::span<const double>(&t, 1));
      } else {
        ASSERT_TRUE(r.diagnostics.HasErrors());
      }
    }
  }
  EXPECT_GT(accepted, 0u);
}

TEST(GltfReader, ReadsSharedSamplesWithoutErrors) {
  MOCAP_REQUIRE_SHARED();
  size_t files = 0;
  for (const char* ext : {".gltf", ".glb"}) {
    for (const auto& path : test::FilesWithExtension(test::SharedData() / "gltf", ext)) {
      SCOPED_TRACE(path.string());
      auto r = ReadGltfFile(path.string(), GltfReadOptions{});
      EXPECT_TRUE(r.ok()) << r.diagnostics.FormatAll();
      ++files;
    }
  }
  EXPECT_GE(files, 13u);
}

}  // namespace
}  // namespace mocap::formats
