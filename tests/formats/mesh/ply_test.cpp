// SPDX-License-Identifier: MIT
// The PLY reader (ply.h): one mesh written in the three encodings with properties in a scrambled
// order and unknown elements and properties around them, the exact locations of its errors, the
// counts refused before allocation, and truncation and patch loops.
#include "mocap/formats/ply.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace mocap::formats {
namespace {

// The header of the test mesh: 4 vertices with coordinates and normals in a scrambled order,
// an unknown scalar, an unknown list; an unknown element between the vertices and the faces; a
// quad and a triangle (with an unknown property after the indices).
std::string Header(const std::string& encoding) {
  return "ply\nformat " + encoding +
         " 1.0\ncomment scrambled\nelement vertex 4\nproperty float nz\nproperty double x\nproperty uchar red\n"
         "property float nx\nproperty short y\nproperty list uchar float extra\nproperty float ny\nproperty float z\n"
         "element edge 1\nproperty int a\nproperty int b\n"
         "element face 2\nproperty list uchar int vertex_indices\nproperty ushort flags\nend_header\n";
}

// Vertex v: position (v, 10 + v, 0.5 v), normal (0, 0, 1) for even v, (1, 0, 0) for odd.
constexpr float kPositions[] = {0, 10, 0, 1, 11, 0.5f, 2, 12, 1, 3, 13, 1.5f};
constexpr float kNormals[] = {0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 0, 0};

std::string AsciiMesh() {
  std::string s = Header("ascii");
  for (int v = 0; v < 4; ++v) {
    const bool odd = v % 2;
    s += std::string(odd ? "0" : "1") + " " + std::to_string(v) + " 255 " + (odd ? "1" : "0") + " " +
         std::to_string(10 + v) + " 2 7.5 -1 0 " + std::to_string(0.5 * v) + "\n";
  }
  s += "0 3\n4 0 1 2 3 9\n3 1 3 2 0\n";
  return s;
}

// Appends a value of PLY type `t` in the given byte order.
template <class T>
void Put(std::string& out, T value, bool big_endian) {
  char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  if (big_endian != (std::endian::native == std::endian::big)) std::reverse(b, b + sizeof(T));
  out.append(b, sizeof(T));
}

std::string BinaryMesh(bool big_endian) {
  std::string s = Header(big_endian ? "binary_big_endian" : "binary_little_endian");
  for (int v = 0; v < 4; ++v) {
    const bool odd = v % 2;
    Put<float>(s, odd ? 0.f : 1.f, big_endian);
    Put<double>(s, v, big_endian);
    Put<uint8_t>(s, 255, big_endian);
    Put<float>(s, odd ? 1.f : 0.f, big_endian);
    Put<int16_t>(s, static_cast<int16_t>(10 + v), big_endian);
    Put<uint8_t>(s, 2, big_endian);
    Put<float>(s, 7.5f, big_endian);
    Put<float>(s, -1.f, big_endian);
    Put<float>(s, 0.f, big_endian);
    Put<float>(s, 0.5f * static_cast<float>(v), big_endian);
  }
  Put<int32_t>(s, 0, big_endian);
  Put<int32_t>(s, 3, big_endian);
  Put<uint8_t>(s, 4, big_endian);
  for (int32_t i : {0, 1, 2, 3}) Put<int32_t>(s, i, big_endian);
  Put<uint16_t>(s, 9, big_endian);
  Put<uint8_t>(s, 3, big_endian);
  for (int32_t i : {1, 3, 2}) Put<int32_t>(s, i, big_endian);
  Put<uint16_t>(s, 0, big_endian);
  return s;
}

void ExpectTestMesh(const ParseResult<PlyMesh>& r, const std::string& what) {
  ASSERT_TRUE(r.ok()) << what << ": " << r.diagnostics.FormatAll();
  EXPECT_TRUE(r.diagnostics.empty()) << what << ": " << r.diagnostics.FormatAll();
  const skin::Mesh& m = r.value->mesh;
  EXPECT_EQ(m.positions, std::vector<float>(std::begin(kPositions), std::end(kPositions))) << what;
  EXPECT_EQ(m.normals, std::vector<float>(std::begin(kNormals), std::end(kNormals))) << what;
  // The quad as a fan from its first corner, then the triangle.
  EXPECT_EQ(m.triangles, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 1, 3, 2})) << what;
  EXPECT_EQ(r.value->triangle_face, (std::vector<uint32_t>{0, 0, 1})) << what;
  EXPECT_EQ(r.value->polygon_count, 2u) << what;
  EXPECT_EQ(m.Validate(), "") << what;
}

void ExpectError(const ParseResult<PlyMesh>& r, const std::string& tag, uint32_t line, uint32_t column, int64_t byte,
                 const std::string& what) {
  ASSERT_FALSE(r.ok()) << what;
  ASSERT_FALSE(r.diagnostics.empty()) << what;
  const Diagnostic& e = r.diagnostics.items().front();
  EXPECT_EQ(CodeTag(e.code), tag) << what << ": " << e.Format();
  EXPECT_EQ(e.where.line, line) << what << ": " << e.Format();
  EXPECT_EQ(e.where.column, column) << what << ": " << e.Format();
  EXPECT_EQ(e.where.has_byte_offset, byte >= 0) << what << ": " << e.Format();
  if (byte >= 0) {
    EXPECT_EQ(e.where.byte_offset, static_cast<uint64_t>(byte)) << what << ": " << e.Format();
  }
}

TEST(PlyReader, ReadsTheSameMeshFromEveryEncoding) {
  const auto ascii = ParsePly(AsciiMesh(), "a.ply");
  ExpectTestMesh(ascii, "ascii");
  EXPECT_EQ(ascii.value->encoding, PlyEncoding::kAscii);
  const auto le = ParsePly(BinaryMesh(false), "le.ply");
  ExpectTestMesh(le, "binary little-endian");
  EXPECT_EQ(le.value->encoding, PlyEncoding::kBinaryLittleEndian);
  const auto be = ParsePly(BinaryMesh(true), "be.ply");
  ExpectTestMesh(be, "binary big-endian");
  EXPECT_EQ(be.value->encoding, PlyEncoding::kBinaryBigEndian);
}

TEST(PlyReader, ReadsAPointCloudWithoutNormalsOrFaces) {
  // CRLF line ends; "vertex_index" is not needed without faces; nx without ny nz is skipped.
  const std::string text =
      "ply\r\nformat ascii 1.0\r\nelement vertex 3\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n"
      "property float nx\r\nend_header\r\n1 2 3 9\r\n4 5 6 9\r\n-7 8e1 .5 9\r\n";
  const auto r = ParsePly(text, "cloud.ply");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->mesh.positions, (std::vector<float>{1, 2, 3, 4, 5, 6, -7, 80, 0.5f}));
  EXPECT_TRUE(r.value->mesh.normals.empty());
  EXPECT_TRUE(r.value->mesh.triangles.empty());
}

TEST(PlyReader, ReportsLineAndColumnInAsciiFiles) {
  std::string text = AsciiMesh();
  // Line 20 is the first vertex; its fifth value (y, a short) at column 11.
  std::string bad = text;
  bad.replace(bad.find("1 0 255 0 10"), 12, "1 0 255 0 1x");
  ExpectError(ParsePly(bad, "a.ply"), "CACHE001", 20, 11, -1, "bad integer");
  bad = text;
  bad.replace(bad.find("3 1 3 2 0"), 9, "3 1 4 2 0");  // index 4 of 4 vertices: line 26, column 5
  ExpectError(ParsePly(bad, "a.ply"), "CACHE001", 26, 5, -1, "index out of range");
  bad = text;
  bad.replace(bad.find("uchar red"), 5, "uchr ");
  ExpectError(ParsePly(bad, "a.ply"), "CACHE001", 7, 10, -1, "unknown type");
  bad = text;
  bad.replace(bad.find("255 1 11"), 3, "256");  // a uchar of 256 (skipped, yet checked): line 21, column 5
  ExpectError(ParsePly(bad, "a.ply"), "CACHE001", 21, 5, -1, "uchar out of range");
  bad = text;
  bad.replace(bad.find("ascii 1.0"), 9, "ascii 2.0");
  ExpectError(ParsePly(bad, "a.ply"), "GEN003", 2, 14, -1, "version");
  ExpectError(ParsePly("plyx\n", "a.ply"), "CACHE001", 1, 1, -1, "magic");
}

TEST(PlyReader, ReportsTheByteOffsetInBinaryFiles) {
  const std::string good = BinaryMesh(false);
  const size_t data = Header("binary_little_endian").size();
  // The records: 4 vertices of 4 + 8 + 1 + 4 + 2 + (1 + 2 * 4) + 4 + 4 = 36 bytes, the edge (8),
  // then the quad's count (1) and its indices: the third index at data + 144 + 8 + 1 + 8.
  const size_t third_index = data + 4 * 36 + 8 + 1 + 8;
  std::string bad = good;
  const int32_t nine = 9;
  std::memcpy(&bad[third_index], &nine, 4);
  ExpectError(ParsePly(bad, "le.ply"), "CACHE001", 0, 0, static_cast<int64_t>(third_index), "index out of range");
  // A non-finite x (a double) in the second vertex: data + 36 + 4.
  bad = good;
  const double inf = std::numeric_limits<double>::infinity();
  std::memcpy(&bad[data + 36 + 4], &inf, 8);
  ExpectError(ParsePly(bad, "le.ply"), "CACHE001", 0, 0, static_cast<int64_t>(data + 36 + 4), "non-finite");
  // A float too large for float32 as a double is refused too.
  const double huge = 1e300;
  std::memcpy(&bad[data + 36 + 4], &huge, 8);
  ExpectError(ParsePly(bad, "le.ply"), "CACHE001", 0, 0, static_cast<int64_t>(data + 36 + 4), "beyond float");
  // The last byte cut: the data ends inside the triangle's flags, located at the end.
  ExpectError(ParsePly(std::string_view(good).substr(0, good.size() - 1), "le.ply"), "CACHE001", 0, 0,
              static_cast<int64_t>(good.size() - 1), "truncated");
}

TEST(PlyReader, RefusesCountsTheDataCannotHoldAtTheCount) {
  // 10^7 vertices of 12 bytes over 24 bytes of data: refused at "10000000" (line 3, column 16).
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 10000000\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n" +
      std::string(24, '\0');
  ExpectError(ParsePly(s, "big.ply"), "CACHE001", 3, 16, -1, "beyond the data");
  // Over the limit: kLimitExceeded at the same place, whatever the data.
  PlyReadOptions options;
  options.max_vertices = 1000;
  ExpectError(ParsePly(s, "big.ply", options), "GEN002", 3, 16, -1, "limit");
  // An ascii file needs two bytes per value: 3 vertices of 3 values need 17 bytes.
  const std::string ascii =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  EXPECT_TRUE(ParsePly(ascii + "1 2 3 4 5 6 7 8 9", "a.ply").ok());
  ExpectError(ParsePly(ascii + "1 2 3 4 5 6 7 8 ", "a.ply"), "CACHE001", 3, 16, -1, "ascii beyond the data");
  // An element of an unknown name with 10^18 one-byte records is refused the same way.
  s = "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n"
      "element junk 1000000000000000000\nproperty uchar a\nend_header\n" +
      std::string(100, '\0');
  ExpectError(ParsePly(s, "junk.ply"), "CACHE001", 7, 14, -1, "unknown element");
}

TEST(PlyReader, WarnsOfDataAfterTheLastRecord) {
  const std::string good = BinaryMesh(false);
  const auto r = ParsePly(good + "xyz", "le.ply");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  ASSERT_EQ(r.diagnostics.warning_count(), 1u);
  EXPECT_EQ(r.diagnostics.items().front().where.byte_offset, good.size());
  const auto a = ParsePly(AsciiMesh() + "\n  7\n", "a.ply");
  ASSERT_TRUE(a.ok()) << a.diagnostics.FormatAll();
  ASSERT_EQ(a.diagnostics.warning_count(), 1u);
  EXPECT_EQ(a.diagnostics.items().front().where.line, 28u);
  EXPECT_EQ(a.diagnostics.items().front().where.column, 3u);
}

// Every prefix and every byte patched to a few values: a mesh that validates, or an error.
TEST(PlyReader, SurvivesEveryTruncatedPrefixAndPatchedByte) {
  for (const std::string& seed : {AsciiMesh(), BinaryMesh(false), BinaryMesh(true)}) {
    for (size_t n = 0; n <= seed.size(); ++n) {
      const auto r = ParsePly(std::string_view(seed).substr(0, n), "t.ply");
      if (r.ok())
        EXPECT_EQ(r.value->mesh.Validate(), "") << n;
      else
        EXPECT_TRUE(r.diagnostics.HasErrors()) << n;
    }
    for (size_t i = 0; i < seed.size(); ++i) {
      for (const char c : {'\0', '\xff', '9', ' ', '\n'}) {
        std::string patched = seed;
        patched[i] = c;
        const auto r = ParsePly(patched, "t.ply");
        if (r.ok())
          EXPECT_EQ(r.value->mesh.Validate(), "") << i;
        else
          EXPECT_TRUE(r.diagnostics.HasErrors()) << i;
      }
    }
  }
}

}  // namespace
}  // namespace mocap::formats
