// SPDX-License-Identifier: MIT
// The FBX writer's bytes, decoded by the strict test decoder (fbx_decode_util.h): record layout
// of 7400 and 7500, the footer, compressed arrays, the 4 GiB limit of 32-bit offsets, the
// GlobalSettings, the RotationOrder enum and its composition, determinism and refusals.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>

#include "fbx_decode_util.h"
#include "fbx_node.h"
#include "mocap/demo/demo_motion.h"
#include "mocap/formats/fbx.h"
#include "mocap/formats/motion_io.h"
#include "test_data.h"

namespace mocap::test {
namespace {

using formats::FbxWriteOptions;

Motion Walk() {
  Diagnostics d;
  return *demo::GenerateDemoWalk({}, d);
}

std::string Bytes(const Motion& m, const FbxWriteOptions& options, Diagnostics& d) {
  return formats::WriteFbxBytes(m.skeleton, std::span<const Clip>(&m.clip, 1), {}, options, d);
}

// The value of P: "name" in a Properties70 record (its fifth value onwards).
const FbxValue* Prop(const FbxRecord& props, const std::string& name, size_t k = 0) {
  for (const FbxRecord* p : props.All("P")) {
    if (p->values.size() > 4 + k && p->values[0].bytes == name) return &p->values[4 + k];
  }
  return nullptr;
}

std::vector<const FbxRecord*> Models(const FbxFile& file, const std::string& type) {
  std::vector<const FbxRecord*> out;
  for (const FbxRecord& r : file.top) {
    if (r.name != "Objects") continue;
    for (const FbxRecord* m : r.All("Model")) {
      if (m->values.size() == 3 && m->values[2].bytes == type) out.push_back(m);
    }
  }
  return out;
}

const FbxRecord* Top(const FbxFile& file, const std::string& name) {
  for (const FbxRecord& r : file.top) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

TEST(FbxBinary, BothVersionsDecodeStrictly) {
  const Motion walk = Walk();
  for (uint32_t version : {7400u, 7500u}) {
    FbxWriteOptions options;
    options.version = version;
    Diagnostics d;
    const std::string bytes = Bytes(walk, options, d);
    ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
    const FbxFile file = DecodeFbx(bytes);
    ASSERT_TRUE(file.ok) << version;
    EXPECT_EQ(file.version, version);
    const FbxRecord* header = Top(file, "FBXHeaderExtension");
    ASSERT_TRUE(header && header->Find("FBXVersion"));
    EXPECT_EQ(header->Find("FBXVersion")->values[0].integer, version);
    for (const char* name :
         {"GlobalSettings", "Documents", "References", "Definitions", "Objects", "Connections", "Takes"}) {
      EXPECT_TRUE(Top(file, name)) << name;
    }
    // One LimbNode per joint and End Site, each named "Name\0\1Model".
    const auto limbs = Models(file, "LimbNode");
    ASSERT_EQ(limbs.size(), walk.skeleton.names.size() + walk.skeleton.end_sites.size());
    EXPECT_EQ(limbs[0]->values[1].bytes, std::string("Hips\0\1Model", 11));
  }
}

TEST(FbxBinary, LargeArraysAreCompressedAndInflateToTheirValues) {
  const Motion walk = Walk();
  Diagnostics d;
  const std::string bytes = Bytes(walk, FbxWriteOptions{}, d);
  // The decoder inflates every array and checks its length; look for a 61-key time array with the
  // frame times in KTime, which is 488 bytes raw and so compressed.
  const FbxFile file = DecodeFbx(bytes);
  ASSERT_TRUE(file.ok);
  size_t curves = 0;
  for (const FbxRecord* curve : Top(file, "Objects")->All("AnimationCurve")) {
    const FbxValue& times = curve->Find("KeyTime")->values[0];
    if (times.integers.size() != 61) continue;
    ++curves;
    for (size_t f = 0; f < 61; ++f) {
      ASSERT_EQ(times.integers[f], std::llround(static_cast<double>(f) * walk.clip.frame_time_s * 46186158000.0));
    }
  }
  EXPECT_GT(curves, 0u);
}

// A record that ends past 4 GiB cannot be written with 7400's 32-bit offsets; 7500 writes it with
// 64-bit ones. The layout is shifted to start 20 bytes below 4 GiB instead of writing 4 GiB.
TEST(FbxBinary, RecordOffsetsPast4GiBNeed7500) {
  std::vector<formats::fbx::Node> top;
  formats::fbx::Node& big = top.emplace_back("Big");
  std::vector<double> values(1000, 0.5);  // compresses: the record stays small, its offset does not
  big.Child("Values").Float64s(values);
  big.Child("Name").String("past the limit");
  const uint64_t base = (uint64_t{1} << 32) - 20;  // the record starts below 4 GiB and ends past it
  std::string out, error;
  const formats::fbx::Sink sink = [&](std::string_view b) {
    out.append(b);
    return true;
  };
  EXPECT_FALSE(formats::fbx::EncodeBinary(top, 7400, sink, error, base));
  EXPECT_NE(error.find("32 bits"), std::string::npos) << error;
  EXPECT_NE(error.find("7500"), std::string::npos) << error;
  out.clear();
  error.clear();
  ASSERT_TRUE(formats::fbx::EncodeBinary(top, 7500, sink, error, base)) << error;
  uint64_t end = 0;
  std::memcpy(&end, out.data(), 8);  // the first record's 64-bit end offset
  EXPECT_GT(end, uint64_t{1} << 32);
  EXPECT_EQ(end, base + top[0].encoded_size);
}

TEST(FbxBinary, OutputDependsOnlyOnTheInput) {
  const Motion walk = Walk();
  Diagnostics d1, d2;
  EXPECT_EQ(Bytes(walk, FbxWriteOptions{}, d1), Bytes(walk, FbxWriteOptions{}, d2));
}

TEST(FbxWriter, RefusesVersionsItDoesNotWrite) {
  FbxWriteOptions options;
  options.version = 7300;
  Diagnostics d;
  EXPECT_TRUE(Bytes(Walk(), options, d).empty());
  EXPECT_TRUE(d.HasErrors());
  EXPECT_NE(d.FormatAll().find("7300"), std::string::npos);
}

TEST(FbxWriter, RefusesInvalidInputWithAMessage) {
  Motion nan = Walk();
  nan.skeleton.rest_local[3].translation.x() = std::nan("");
  Diagnostics d;
  EXPECT_TRUE(Bytes(nan, FbxWriteOptions{}, d).empty());
  EXPECT_NE(d.FormatAll().find("invalid skeleton"), std::string::npos) << d.FormatAll();
  Motion still = Walk();
  still.clip.frame_time_s = 1e-12;  // frames closer than a KTime tick: no increasing key times
  Diagnostics d2;
  EXPECT_TRUE(Bytes(still, FbxWriteOptions{}, d2).empty());
  EXPECT_NE(d2.FormatAll().find("not increasing"), std::string::npos) << d2.FormatAll();
}

// GlobalSettings: centimetres per unit and the axes as Blender's exporter writes its own system
// (Z up, character facing -Y: UpAxis 2 +1, FrontAxis 1 -1, CoordAxis 0 +1) and FBX's default
// (Y up, facing +Z: 1 +1, 2 +1, 0 +1).
TEST(FbxWriter, GlobalSettingsDeclareUnitAxesAndRate) {
  struct Case {
    Axis up, forward;
    double mpu;
    int up_axis, up_sign, front, front_sign, coord, coord_sign;
    double cm;
  };
  for (const Case& c : {Case{Axis::kPosY, Axis::kPosZ, 0, 1, 1, 2, 1, 0, 1, 1.0},
                        Case{Axis::kPosZ, Axis::kNegY, 1.0, 2, 1, 1, -1, 0, 1, 100.0},
                        Case{Axis::kPosY, Axis::kPosZ, 0.0254, 1, 1, 2, 1, 0, 1, 2.54}}) {
    Motion m = Walk();
    m.skeleton.coords.axes = {c.up, c.forward, Handedness::kRight};
    m.skeleton.coords.meters_per_unit = c.mpu;
    Diagnostics d;
    const FbxFile file = DecodeFbx(Bytes(m, FbxWriteOptions{}, d));
    ASSERT_TRUE(file.ok);
    EXPECT_EQ(d.warning_count() > 0, c.mpu == 0) << d.FormatAll();  // an unknown unit: written as cm, with a warning
    const FbxRecord& p = *Top(file, "GlobalSettings")->Find("Properties70");
    EXPECT_EQ(Prop(p, "UpAxis")->integer, c.up_axis);
    EXPECT_EQ(Prop(p, "UpAxisSign")->integer, c.up_sign);
    EXPECT_EQ(Prop(p, "FrontAxis")->integer, c.front);
    EXPECT_EQ(Prop(p, "FrontAxisSign")->integer, c.front_sign);
    EXPECT_EQ(Prop(p, "CoordAxis")->integer, c.coord);
    EXPECT_EQ(Prop(p, "CoordAxisSign")->integer, c.coord_sign);
    EXPECT_DOUBLE_EQ(Prop(p, "UnitScaleFactor")->real, c.cm);
    EXPECT_EQ(Prop(p, "TimeMode")->integer, 6);  // eFrames30
    EXPECT_DOUBLE_EQ(Prop(p, "CustomFrameRate")->real, 30.0);
  }
}

TEST(FbxTimeMode, NamedRatesAndCustom) {
  EXPECT_EQ(formats::FbxTimeMode(FrameRate::Rational(120, 1)), 1);
  EXPECT_EQ(formats::FbxTimeMode(FrameRate::Rational(60, 1)), 3);
  EXPECT_EQ(formats::FbxTimeMode(FrameRate::Rational(30000, 1001)), 9);
  EXPECT_EQ(formats::FbxTimeMode(FrameRate::Rational(25, 1)), 10);
  EXPECT_EQ(formats::FbxTimeMode(FrameRate::Rational(24, 1)), 11);
  EXPECT_EQ(formats::FbxTimeMode(FrameRate::Rational(24000, 1001)), 13);
  EXPECT_EQ(formats::FbxTimeMode(FrameRate::Rational(119, 1)), 14);
  EXPECT_EQ(formats::FbxTimeMode(FrameRate::FromFps(33.3)), 14);
}

// The FBX definition of each RotationOrder value, written out here as the matrix product of
// elementary rotations (eEulerXYZ = 0: R = Rz Ry Rx, X applied first; then XZY, YZX, YXZ, ZXY,
// ZYX, as FBX and Blender's reader enumerate them), not through mocap's EulerOrder code.
Mat3 FbxEulerMatrix(int fbx_order, const Vec3& degrees) {
  const auto r = [&](int axis) { return Mat3(Eigen::AngleAxisd(degrees[axis] * kPi / 180.0, Vec3::Unit(axis))); };
  static constexpr int kApplied[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 2, 0}, {1, 0, 2}, {2, 0, 1}, {2, 1, 0}};
  const int* a = kApplied[fbx_order];
  return r(a[2]) * r(a[1]) * r(a[0]);
}

TEST(FbxRotationOrder, WrittenAnglesComposeUnderFbxsDefinition) {
  const Quat q = Quat(Eigen::AngleAxisd(0.7, Vec3(0.3, -0.5, 0.8).normalized())).normalized();
  for (EulerOrder order : kAllEulerOrders) {
    Motion m;
    m.skeleton.AddJoint("joint", -1, Transform{Vec3::Zero(), q, Vec3::Ones()});
    m.clip = Clip::AtRest(m.skeleton, 2, 1.0 / 30);
    FbxWriteOptions options;
    options.rotation_orders = {order};
    Diagnostics d;
    const FbxFile file = DecodeFbx(Bytes(m, options, d));
    ASSERT_TRUE(file.ok);
    const FbxRecord& props = *Models(file, "LimbNode").at(0)->Find("Properties70");
    const int fbx_order = Prop(props, "RotationOrder") ? static_cast<int>(Prop(props, "RotationOrder")->integer) : 0;
    EXPECT_EQ(fbx_order, formats::FbxRotationOrder(order));
    ASSERT_TRUE(Prop(props, "RotationActive"));
    EXPECT_EQ(Prop(props, "RotationActive")->integer, 1);  // readers ignore RotationOrder without it
    const Vec3 degrees(Prop(props, "Lcl Rotation", 0)->real, Prop(props, "Lcl Rotation", 1)->real,
                       Prop(props, "Lcl Rotation", 2)->real);
    EXPECT_LT((FbxEulerMatrix(fbx_order, degrees) - q.toRotationMatrix()).cwiseAbs().maxCoeff(), 1e-12)
        << EulerOrderName(order);
  }
  // The enumeration itself (FBX's EOrder, and Blender's reader: 0 XYZ, 1 XZY, 2 YZX, 3 YXZ, 4 ZXY, 5 ZYX).
  EXPECT_EQ(formats::FbxRotationOrder(EulerOrder::kXYZ), 0);
  EXPECT_EQ(formats::FbxRotationOrder(EulerOrder::kXZY), 1);
  EXPECT_EQ(formats::FbxRotationOrder(EulerOrder::kYZX), 2);
  EXPECT_EQ(formats::FbxRotationOrder(EulerOrder::kYXZ), 3);
  EXPECT_EQ(formats::FbxRotationOrder(EulerOrder::kZXY), 4);
  EXPECT_EQ(formats::FbxRotationOrder(EulerOrder::kZYX), 5);
}

// Each BVH joint keeps its channel order: rotation_orders.bvh lists all six.
TEST(FbxRotationOrder, BvhChannelOrdersAreKeptPerJoint) {
  auto loaded = formats::LoadMotion((OwnData() / "bvh" / "rotation_orders.bvh").string(), formats::LoadOptions{});
  ASSERT_TRUE(loaded.ok()) << loaded.diagnostics.FormatAll();
  formats::SaveOptions save;
  save.source = &loaded.value->source;
  const std::vector<EulerOrder> orders = formats::FbxRotationOrders(loaded.value->motion, save);
  const Skeleton& s = loaded.value->motion.skeleton;
  // "Xrotation Yrotation Zrotation" is R = Rx Ry Rz: Z applied first (kZYX), and so on.
  const std::map<std::string, EulerOrder> expected = {{"ListedXYZ", EulerOrder::kZYX}, {"ListedXZY", EulerOrder::kYZX},
                                                      {"ListedYXZ", EulerOrder::kZXY}, {"ListedYZX", EulerOrder::kXZY},
                                                      {"ListedZXY", EulerOrder::kYXZ}, {"ListedZYX", EulerOrder::kXYZ}};
  for (const auto& [name, order] : expected) {
    const auto j = s.FindJoint(name);
    ASSERT_TRUE(j) << name;
    EXPECT_EQ(orders[static_cast<size_t>(*j)], order) << name;
  }
}

TEST(FbxAscii, WritesTheSameNodesAsText) {
  FbxWriteOptions options;
  options.ascii = true;
  Diagnostics d;
  const std::string text = Bytes(Walk(), options, d);
  ASSERT_FALSE(d.HasErrors());
  EXPECT_EQ(text.rfind("; FBX 7.4.0 project file\n", 0), 0u);
  EXPECT_NE(text.find("Model: "), std::string::npos);
  EXPECT_NE(text.find("\"Model::Hips\", \"LimbNode\""), std::string::npos);
  EXPECT_NE(text.find("KeyTime: *61 {"), std::string::npos);
  EXPECT_EQ(text.find(std::string("\0\1", 2)), std::string::npos);  // no binary name separators
  EXPECT_EQ(text.find("FileId"), std::string::npos);                // binary only
}

// The output budget's estimate bounds what is written, binary and ASCII.
TEST(FbxWriter, EstimateBoundsTheOutput) {
  const Motion walk = Walk();
  for (bool ascii : {false, true}) {
    FbxWriteOptions options;
    options.ascii = ascii;
    Diagnostics d;
    const std::string bytes = Bytes(walk, options, d);
    EXPECT_LE(bytes.size(), formats::EstimateFbxBytes(walk, ascii)) << ascii;
    EXPECT_GT(bytes.size() * 20, formats::EstimateFbxBytes(walk, ascii))
        << "an estimate far too high refuses good outputs";
  }
}

}  // namespace
}  // namespace mocap::test
