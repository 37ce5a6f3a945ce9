// SPDX-License-Identifier: MIT
// .scape files: a model survives a write and a read bit for bit, the bytes follow the layout of
// scape_file.h, and every corrupt, truncated, wrong-version or inconsistent file is refused with a
// stable code at a location (byte offset or JSON pointer), never a crash or a huge allocation.
#include "mocap/body/scape_file.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "scape_test_mesh.h"
#include "test_data.h"

namespace mocap::body {
namespace {

using Json = nlohmann::ordered_json;

// A small model with every kind of content: random Q and S, two components, end sites, coordinates.
ScapeModel SmallModel() {
  test::LimbOptions options;
  options.rings = 3;
  options.segments = 4;
  ScapeModel m = test::MakeLimbModel(options);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (double& a : m.pose_regression) a = u(rng);
  for (double& s : m.shape.mean) s = u(rng);
  m.shape.components.resize(2 * m.shape.mean.size());
  for (double& c : m.shape.components) c = u(rng);
  m.shape.variances = {0.75, 0.1};
  m.skeleton.end_sites.push_back({1, Vec3(0, 0.5, 1e-300), "tip"});
  m.skeleton.coords.meters_per_unit = 0.1;
  m.skeleton.coords.unit_origin = Origin::kDeclared;
  m.skeleton.coords.axes.up = Axis::kPosZ;
  m.skeleton.coords.axes.forward = Axis::kNegY;
  m.skeleton.coords.axes_origin = Origin::kOption;
  m.parts[1].name = "lower/arm~1";  // JSON pointer escapes
  return m;
}

std::string Encode(const ScapeModel& m) {
  std::string error;
  const std::optional<std::string> bytes = EncodeScapeModel(m, &error);
  EXPECT_TRUE(bytes) << error;
  return bytes.value_or("");
}

uint64_t HeaderLength(const std::string& file) {
  uint64_t h = 0;
  for (int i = 0; i < 8; ++i) h |= static_cast<uint64_t>(static_cast<unsigned char>(file[8 + i])) << (8 * i);
  return h;
}
Json HeaderOf(const std::string& file) { return Json::parse(file.substr(16, HeaderLength(file))); }
uint64_t ArrayOffset(const std::string& file, const char* name) {
  return HeaderOf(file)["arrays"][name]["offset"].get<uint64_t>();
}

// The file with its JSON header edited: the header is first given 512 bytes of room (array
// offsets moved with the data), then `edit` runs and the result is padded with spaces to that room.
std::string EditHeader(const std::string& file, const std::function<void(Json&)>& edit) {
  const uint64_t old_length = HeaderLength(file), new_length = old_length + 512;
  Json header = HeaderOf(file);
  for (auto& [name, array] : header["arrays"].items()) array["offset"] = array["offset"].get<uint64_t>() + 512;
  edit(header);
  std::string text = header.dump();
  EXPECT_LE(text.size(), new_length) << "the edit needs more room";
  text.resize(new_length, ' ');
  std::string out = file.substr(0, 8);
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((new_length >> (8 * i)) & 0xff));
  return out + text + file.substr(16 + old_length);
}

void PutF64(std::string& file, uint64_t offset, double value) {
  const uint64_t bits = std::bit_cast<uint64_t>(value);
  for (int i = 0; i < 8; ++i) file[offset + i] = static_cast<char>((bits >> (8 * i)) & 0xff);
}
void PutU32(std::string& file, uint64_t offset, uint32_t value) {
  for (int i = 0; i < 4; ++i) file[offset + i] = static_cast<char>((value >> (8 * i)) & 0xff);
}

void ExpectEqualModels(const ScapeModel& a, const ScapeModel& b) {
  EXPECT_EQ(a.skeleton.names, b.skeleton.names);
  EXPECT_EQ(a.skeleton.parents, b.skeleton.parents);
  for (size_t j = 0; j < a.skeleton.rest_local.size(); ++j) {
    EXPECT_EQ(a.skeleton.rest_local[j].translation, b.skeleton.rest_local[j].translation);
    EXPECT_EQ(a.skeleton.rest_local[j].rotation.coeffs(), b.skeleton.rest_local[j].rotation.coeffs());
    EXPECT_EQ(a.skeleton.rest_local[j].scale, b.skeleton.rest_local[j].scale);
  }
  ASSERT_EQ(a.skeleton.end_sites.size(), b.skeleton.end_sites.size());
  for (size_t e = 0; e < a.skeleton.end_sites.size(); ++e) {
    EXPECT_EQ(a.skeleton.end_sites[e].parent, b.skeleton.end_sites[e].parent);
    EXPECT_EQ(a.skeleton.end_sites[e].offset, b.skeleton.end_sites[e].offset);
    EXPECT_EQ(a.skeleton.end_sites[e].name, b.skeleton.end_sites[e].name);
  }
  EXPECT_EQ(a.skeleton.coords.meters_per_unit, b.skeleton.coords.meters_per_unit);
  EXPECT_EQ(a.skeleton.coords.unit_origin, b.skeleton.coords.unit_origin);
  EXPECT_EQ(a.skeleton.coords.axes, b.skeleton.coords.axes);
  EXPECT_EQ(a.skeleton.coords.axes_origin, b.skeleton.coords.axes_origin);
  ASSERT_EQ(a.parts.size(), b.parts.size());
  for (size_t p = 0; p < a.parts.size(); ++p) {
    EXPECT_EQ(a.parts[p].name, b.parts[p].name);
    EXPECT_EQ(a.parts[p].driving_joint, b.parts[p].driving_joint);
    EXPECT_EQ(a.parts[p].regression_joints, b.parts[p].regression_joints);
  }
  EXPECT_EQ(a.template_positions, b.template_positions);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.triangle_parts, b.triangle_parts);
  EXPECT_EQ(a.pose_regression, b.pose_regression);
  EXPECT_EQ(a.shape.mean, b.shape.mean);
  EXPECT_EQ(a.shape.components, b.shape.components);
  EXPECT_EQ(a.shape.variances, b.shape.variances);
}

// The one error of a refused file: its code, and where it is.
struct Refusal {
  DiagCode code;
  std::string json_pointer;  // empty: a byte offset
  uint64_t byte_offset = 0;
  std::string message_part;
};

void ExpectRefused(const std::string& bytes, const Refusal& expected, const Limits& limits = {}) {
  const ParseResult<ScapeModel> r = ParseScapeModel(bytes, "m.scape", limits);
  ASSERT_FALSE(r.ok());
  ASSERT_EQ(r.diagnostics.error_count(), 1u) << r.diagnostics.FormatAll();
  const Diagnostic& d = r.diagnostics.items()[0];
  EXPECT_EQ(d.code, expected.code) << d.Format();
  EXPECT_EQ(d.where.file, "m.scape");
  if (expected.json_pointer.empty()) {
    EXPECT_TRUE(d.where.has_byte_offset) << d.Format();
    EXPECT_EQ(d.where.byte_offset, expected.byte_offset) << d.Format();
  } else {
    EXPECT_EQ(d.where.json_pointer, expected.json_pointer) << d.Format();
  }
  EXPECT_NE(d.message.find(expected.message_part), std::string::npos) << d.Format();
}

TEST(ScapeFile, RoundTripIsBitExact) {
  const ScapeModel m = SmallModel();
  const std::string bytes = Encode(m);
  const ParseResult<ScapeModel> r = ParseScapeModel(bytes, "m.scape");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  ExpectEqualModels(m, *r.value);
  EXPECT_EQ(Encode(*r.value), bytes);  // writing is deterministic
}

TEST(ScapeFile, WritesAllOrNothingAndLoads) {
  const auto dir = mocap::test::TempDir("scape_file");
  const std::string path = (dir / "body.scape").string();
  Diagnostics d;
  ASSERT_TRUE(WriteScapeModel(SmallModel(), path, d)) << d.FormatAll();
  const ParseResult<ScapeModel> loaded = LoadScapeModel(path);
  ASSERT_TRUE(loaded.ok()) << loaded.diagnostics.FormatAll();
  ExpectEqualModels(SmallModel(), *loaded.value);
  // An invalid model is refused and the file already there stays as it was.
  ScapeModel broken = SmallModel();
  broken.triangles[0] = 999;
  Diagnostics refused;
  EXPECT_FALSE(WriteScapeModel(broken, path, refused));
  ASSERT_EQ(refused.error_count(), 1u);
  EXPECT_EQ(refused.items()[0].code, DiagCode::kBodyModelData);
  EXPECT_TRUE(LoadScapeModel(path).ok());
  const ParseResult<ScapeModel> missing = LoadScapeModel((dir / "none.scape").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.diagnostics.items()[0].code, DiagCode::kIo);
  std::filesystem::remove_all(dir);
}

TEST(ScapeFile, BytesFollowTheDocumentedLayout) {
  const ScapeModel m = SmallModel();
  const std::string bytes = Encode(m);
  EXPECT_EQ(bytes.substr(0, 8), "MOCSCAPE");
  const Json header = HeaderOf(bytes);
  EXPECT_EQ(header["format"], "mocap-scape");
  EXPECT_EQ(header["version"], 2);
  EXPECT_EQ(header["counts"]["vertices"], m.vertex_count());
  EXPECT_EQ(header["counts"]["shape_components"], 2);
  const char* names[] = {"template_positions", "triangles",        "triangle_parts", "pose_regression",
                         "shape_mean",         "shape_components", "shape_variances"};
  const uint64_t sizes[] = {8 * 3 * m.vertex_count(),
                            4 * 3 * m.triangle_count(),
                            4 * m.triangle_count(),
                            8 * 63 * m.triangle_count(),
                            8 * 9 * m.triangle_count(),
                            8 * 18 * m.triangle_count(),
                            16};
  uint64_t end = 16 + HeaderLength(bytes);
  for (int a = 0; a < 7; ++a) {
    const uint64_t offset = header["arrays"][names[a]]["offset"], length = header["arrays"][names[a]]["length"];
    EXPECT_EQ(length, sizes[a]) << names[a];
    EXPECT_EQ(offset % 8, 0u) << names[a];
    EXPECT_GE(offset, end) << names[a];
    end = offset + length;
  }
  EXPECT_EQ(end, bytes.size());
  // Little-endian values where the header says: the last template coordinate, the second
  // triangle's first index, the last shape variance.
  auto f64 = [&](uint64_t at) {
    uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) bits |= static_cast<uint64_t>(static_cast<unsigned char>(bytes[at + i])) << (8 * i);
    return std::bit_cast<double>(bits);
  };
  EXPECT_EQ(f64(ArrayOffset(bytes, "template_positions") + 8 * (3 * m.vertex_count() - 1)),
            m.template_positions.back());
  const uint64_t t = ArrayOffset(bytes, "triangles") + 12;
  EXPECT_EQ(static_cast<unsigned char>(bytes[t]) | static_cast<unsigned char>(bytes[t + 1]) << 8, m.triangles[3]);
  EXPECT_EQ(f64(ArrayOffset(bytes, "shape_variances") + 8), 0.1);
}

TEST(ScapeFile, RefusesContainerDamage) {
  const std::string good = Encode(SmallModel());
  std::string magic = good;
  magic[3] = 'x';
  ExpectRefused(magic, {DiagCode::kBodyModelFormat, "", 0, "MOCSCAPE"});
  ExpectRefused("MOCSCAP", {DiagCode::kBodyModelFormat, "", 0, "MOCSCAPE"});
  std::string length = good;
  length[14] = 1;  // header length >= 2^48
  ExpectRefused(length, {DiagCode::kBodyModelFormat, "", 8, "runs past the end"});
  std::string syntax = good;
  syntax[16 + 10] = '#';  // the quote that opens "mocap-scape"
  ExpectRefused(syntax, {DiagCode::kBodyModelFormat, "", 16 + 10, "JSON syntax error"});
  ExpectRefused(good + "xyz", {DiagCode::kBodyModelFormat, "", good.size(), "3 bytes after the last array"});
}

TEST(ScapeFile, RefusesHeaderDamageAtItsPointer) {
  const std::string good = Encode(SmallModel());
  ExpectRefused(EditHeader(good, [](Json& h) { h["version"] = 1; }),
                {DiagCode::kBodyModelVersion, "/version", 0, "version 1"});
  ExpectRefused(EditHeader(good, [](Json& h) { h["format"] = "scape"; }),
                {DiagCode::kBodyModelFormat, "/format", 0, "'scape'"});
  ExpectRefused(EditHeader(good, [](Json& h) { h.erase("parts"); }),
                {DiagCode::kBodyModelFormat, "/parts", 0, "missing member 'parts'"});
  ExpectRefused(EditHeader(good, [](Json& h) { h["counts"]["vertices"] = -1; }),
                {DiagCode::kBodyModelFormat, "/counts/vertices", 0, "non-negative integer"});
  ExpectRefused(EditHeader(good, [](Json& h) { h["counts"]["triangles"] = 17; }),
                {DiagCode::kBodyModelFormat, "/arrays/triangles/length", 0, "disagrees with the counts"});
  ExpectRefused(EditHeader(good, [](Json& h) { h["counts"]["parts"] = 3; }),
                {DiagCode::kBodyModelFormat, "/parts", 0, "3 parts"});
  ExpectRefused(EditHeader(good, [](Json& h) { h["skeleton"]["joints"][1]["rotation"][2] = "x"; }),
                {DiagCode::kBodyModelFormat, "/skeleton/joints/1/rotation/2", 0, "expected a number"});
  ExpectRefused(EditHeader(good, [](Json& h) { h["skeleton"]["coordinates"]["up"] = "sideways"; }),
                {DiagCode::kBodyModelFormat, "/skeleton/coordinates/up", 0, "sideways"});
  ExpectRefused(EditHeader(good, [](Json& h) { h["arrays"]["shape_mean"]["type"] = "f32"; }),
                {DiagCode::kBodyModelFormat, "/arrays/shape_mean/type", 0, "'f32'"});
  ExpectRefused(EditHeader(good, [](Json& h) { h["arrays"]["triangle_parts"]["offset"] = 20; }),
                {DiagCode::kBodyModelFormat, "/arrays/triangle_parts/offset", 0, "inside the triangles"});
  Limits few_joints;
  few_joints.max_joints = 1;
  ExpectRefused(good, {DiagCode::kLimitExceeded, "/counts/joints", 0, "limit of 1"}, few_joints);
}

TEST(ScapeFile, RefusesAbsurdCountsBeforeAllocating) {
  const std::string good = Encode(SmallModel());
  // A billion triangles in a 20 kB file: either the lengths disagree with the counts, or (when
  // they agree) the arrays run past the end of the file. Nothing of that size is allocated.
  ExpectRefused(EditHeader(good, [](Json& h) { h["counts"]["triangles"] = 1000000000; }),
                {DiagCode::kBodyModelFormat, "/arrays/triangles/length", 0, "12000000000 bytes"});
  ExpectRefused(EditHeader(good,
                           [](Json& h) {
                             h["counts"]["triangles"] = 1000000000;
                             h["arrays"]["triangles"]["length"] = 12000000000;
                           }),
                {DiagCode::kBodyModelFormat, "/arrays/triangles/offset", 0, "run past the end of the file"});
  ExpectRefused(EditHeader(good, [](Json& h) { h["counts"]["shape_components"] = 4611686018427387904ull; }),
                {DiagCode::kBodyModelFormat, "/arrays/shape_components/length", 0, "more than 2^64 bytes"});
  ExpectRefused(EditHeader(good, [](Json& h) { h["counts"]["vertices"] = 5000000000ull; }),
                {DiagCode::kBodyModelFormat, "/counts/vertices", 0, "32-bit indices"});
}

TEST(ScapeFile, RefusesBadContentsAtTheirByte) {
  const ScapeModel m = SmallModel();
  const std::string good = Encode(m);
  std::string index = good;
  const uint64_t triangle_value = ArrayOffset(good, "triangles") + 4 * 7;
  PutU32(index, triangle_value, 12345);
  ExpectRefused(index, {DiagCode::kBodyModelData, "", triangle_value, "uses vertex 12345"});
  std::string nan = good;
  const uint64_t coefficient = ArrayOffset(good, "pose_regression") + 8 * 100;
  PutF64(nan, coefficient, std::numeric_limits<double>::quiet_NaN());
  ExpectRefused(nan, {DiagCode::kBodyModelData, "", coefficient, "non-finite pose regression value 100"});
  std::string part = good;
  const uint64_t part_value = ArrayOffset(good, "triangle_parts") + 4 * 3;
  PutU32(part, part_value, 7);
  ExpectRefused(part, {DiagCode::kBodyModelData, "", part_value, "part 7 of 2"});
  std::string variance = good;
  PutF64(variance, ArrayOffset(good, "shape_variances"), -1.0);
  ExpectRefused(variance, {DiagCode::kBodyModelData, "", ArrayOffset(good, "shape_variances"), "negative"});
  ExpectRefused(EditHeader(good, [](Json& h) { h["parts"][1]["driving_joint"] = 9; }),
                {DiagCode::kBodyModelData, "/parts/1", 0, "driving joint 9"});
  ExpectRefused(EditHeader(good, [](Json& h) { h["parts"][0]["driving_joint"] = 1e10; }),
                {DiagCode::kBodyModelFormat, "/parts/0/driving_joint", 0, "32-bit integer"});
  ExpectRefused(EditHeader(good, [](Json& h) { h["skeleton"]["joints"][1]["parent"] = 1; }),
                {DiagCode::kBodyModelData, "/skeleton", 0, "does not precede it"});
}

// Every prefix and every single-byte change of a small file ends in a parse that either succeeds
// or reports located errors (and, under the sanitizers, touches no memory it should not).
TEST(ScapeFile, EveryPrefixAndByteFlipIsRefusedOrRead) {
  const std::string good = Encode(SmallModel());
  auto located = [](const Diagnostic& d) {
    return d.where.has_byte_offset || !d.where.json_pointer.empty() || d.where.line > 0;
  };
  for (size_t n = 0; n < good.size(); ++n) {
    const ParseResult<ScapeModel> r = ParseScapeModel(std::string_view(good).substr(0, n), "m.scape");
    ASSERT_FALSE(r.ok()) << "prefix " << n;
    ASSERT_TRUE(located(r.diagnostics.items()[0])) << r.diagnostics.FormatAll();
  }
  size_t read = 0;
  for (size_t i = 0; i < good.size(); ++i) {
    std::string bad = good;
    bad[i] = static_cast<char>(bad[i] ^ 0x5a);
    const ParseResult<ScapeModel> r = ParseScapeModel(bad, "m.scape");
    if (r.ok()) {
      ++read;
      EXPECT_EQ(r.value->Validate(), "");
      continue;
    }
    ASSERT_TRUE(located(r.diagnostics.items()[0])) << "byte " << i << ": " << r.diagnostics.FormatAll();
  }
  // Most of the file is doubles that any bit pattern but NaN/inf leaves valid.
  EXPECT_GT(read, good.size() / 2);
}

}  // namespace
}  // namespace mocap::body
