// SPDX-License-Identifier: MIT
// What the .scape writer and reader share (scape_file.h): the magic, the arrays in file order
// with their types and sizes, and little-endian encoding.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>

#include "mocap/body/scape_conventions.h"
#include "mocap/body/scape_model.h"

namespace mocap::body::internal {

inline constexpr char kScapeMagic[8] = {'M', 'O', 'C', 'S', 'C', 'A', 'P', 'E'};
inline constexpr uint64_t kScapePreambleBytes = 16;  // magic + header length
inline constexpr const char* kScapeFormatName = "mocap-scape";

enum class ScapeValueType : uint8_t { kF64, kU32 };

struct ScapeArrayInfo {
  const char* name;
  ScapeValueType type;
  ScapeField field;
};

inline constexpr ScapeArrayInfo kScapeArrays[] = {
    {"template_positions", ScapeValueType::kF64, ScapeField::kTemplatePositions},
    {"triangles", ScapeValueType::kU32, ScapeField::kTriangles},
    {"triangle_parts", ScapeValueType::kU32, ScapeField::kTriangleParts},
    {"pose_regression", ScapeValueType::kF64, ScapeField::kPoseRegression},
    {"shape_mean", ScapeValueType::kF64, ScapeField::kShapeMean},
    {"shape_components", ScapeValueType::kF64, ScapeField::kShapeComponents},
    {"shape_variances", ScapeValueType::kF64, ScapeField::kShapeVariances},
};
inline constexpr size_t kScapeArrayCount = sizeof(kScapeArrays) / sizeof(kScapeArrays[0]);

inline uint64_t ValueBytes(ScapeValueType type) { return type == ScapeValueType::kF64 ? 8 : 4; }

struct ScapeCounts {
  uint64_t vertices = 0, triangles = 0, parts = 0, joints = 0, shape_components = 0;
};

inline ScapeCounts CountsOf(const ScapeModel& m) {
  return {m.vertex_count(), m.triangle_count(), m.parts.size(), static_cast<uint64_t>(m.skeleton.joint_count()),
          m.shape.component_count()};
}

// Bytes of array `array` for `counts`; nullopt when that overflows 64 bits.
inline std::optional<uint64_t> ArrayBytes(size_t array, const ScapeCounts& c) {
  const uint64_t per_triangle[] = {0, 3, 1, kScapeCoefficientsPerTriangle, kScapeMatrixEntries, kScapeMatrixEntries, 0};
  uint64_t values = 0;
  bool overflow = false;
  if (array == 0)
    overflow = __builtin_mul_overflow(c.vertices, uint64_t{3}, &values);
  else if (array == 6)
    values = c.shape_components;
  else
    overflow = __builtin_mul_overflow(c.triangles, per_triangle[array], &values);
  if (array == 5) overflow = overflow || __builtin_mul_overflow(values, c.shape_components, &values);
  uint64_t bytes = 0;
  overflow = overflow || __builtin_mul_overflow(values, ValueBytes(kScapeArrays[array].type), &bytes);
  if (overflow) return std::nullopt;
  return bytes;
}

// The model's storage of array `array` (exactly one pointer is set); Model is ScapeModel or const.
template <class Model>
auto ArrayOf(Model& m, size_t array) {
  struct Ref {
    decltype(&m.template_positions) f64 = nullptr;
    decltype(&m.triangles) u32 = nullptr;
  } ref;
  switch (array) {
    case 0: ref.f64 = &m.template_positions; break;
    case 1: ref.u32 = &m.triangles; break;
    case 2: ref.u32 = &m.triangle_parts; break;
    case 3: ref.f64 = &m.pose_regression; break;
    case 4: ref.f64 = &m.shape.mean; break;
    case 5: ref.f64 = &m.shape.components; break;
    default: ref.f64 = &m.shape.variances; break;
  }
  return ref;
}

inline uint64_t AlignTo8(uint64_t offset) { return (offset + 7) & ~uint64_t{7}; }

// Little-endian bytes of the low `bytes` bytes of `bits`, on any host.
inline void AppendLittleEndian(std::string& out, uint64_t bits, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((bits >> (8 * i)) & 0xff));
}
inline uint64_t LoadLittleEndian(const char* at, int bytes) {
  uint64_t bits = 0;
  for (int i = 0; i < bytes; ++i) bits |= static_cast<uint64_t>(static_cast<unsigned char>(at[i])) << (8 * i);
  return bits;
}

}  // namespace mocap::body::internal
