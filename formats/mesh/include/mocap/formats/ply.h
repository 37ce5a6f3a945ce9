// SPDX-License-Identifier: MIT
// Stanford PLY meshes and point clouds (read only): the "vertex" element's x y z (and nx ny nz
// when all three are there), the "face" element's index list ("vertex_indices" or
// "vertex_index") triangulated as fans like the OBJ reader's faces, in any property order.
// Every other element and property is skipped by its declared type.
//
// Encodings: ascii, binary_little_endian and binary_big_endian (version 1.0). Scalar types:
// char/int8, uchar/uint8, short/int16, ushort/uint16, int/int32, uint/uint32, float/float32,
// double/float64; lists of any of them with an integer count type.
//
// The file is hostile until read: header errors are located at line:column, data errors at
// line:column (ascii) or at the byte offset of the value (binary); code kCacheFormat, as for
// OBJ, kLimitExceeded for a count over the options' limits, kUnsupported for an encoding or
// version this reader does not know. The counts of the header are checked against the size of
// the data before anything is allocated (each binary record needs its scalars' and its lists'
// count bytes, each ascii value one character and one separator), so a header that announces
// 10^9 vertices over a few bytes is refused at its count.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/skin/mesh.h"

namespace mocap::formats {

enum class PlyEncoding : uint8_t { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyMesh {
  skin::Mesh mesh;                      // positions in file order; normals (nx ny nz) or empty; triangles
  std::vector<uint32_t> triangle_face;  // per triangle, the 0-based index of its face record
  size_t polygon_count = 0;             // face records (before triangulation)
  PlyEncoding encoding = PlyEncoding::kAscii;
};

struct PlyReadOptions {
  uint64_t max_bytes = 1ull << 30;      // ReadPly: the file size limit (kLimitExceeded)
  uint64_t max_vertices = 100'000'000;  // the "vertex" count of the header
  uint64_t max_faces = 100'000'000;     // the "face" count
  uint32_t max_face_corners = 65536;    // as kMaxObjFaceCorners: a longer fan is refused
};

ParseResult<PlyMesh> ParsePly(std::string_view bytes, std::string_view file_name, const PlyReadOptions& options = {});
ParseResult<PlyMesh> ReadPly(const std::string& path, const PlyReadOptions& options = {});

}  // namespace mocap::formats
