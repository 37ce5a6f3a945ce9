// SPDX-License-Identifier: MIT
// Units and axes of a motion, with where each came from, and exact changes between them.
//
// A motion keeps its lengths and directions as its source wrote them; `CoordinateSystem` says
// what they are. A change of coordinates is x_to = scale * C * x_from, where C is a signed
// permutation (a rotation, or a mirror when the handedness changes) and scale the ratio of
// metres per unit. Applied to a hierarchy it conjugates every local transform:
//   rotation' = C * rotation * C^T,  translation' = scale * C * translation,
//   scale' = |C| * scale (a signed permutation keeps a diagonal scale diagonal),
// so world_from_joint' = C * world_from_joint * C^T with lengths scaled: every world position
// of the old motion maps to the new one exactly, for any chain.
//
// Axes: `up` and `forward` are the file's directions for "up" and for "the way a character
// faces"; glTF's are +Y and +Z, right-handed (its character's left is +X). The left axis
// follows from up, forward and the handedness.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "mocap/skeleton/conventions.h"
#include "mocap/skeleton/transform.h"

namespace mocap {

struct Clip;
struct Motion;
struct Skeleton;

enum class Axis : uint8_t { kPosX, kNegX, kPosY, kNegY, kPosZ, kNegZ };
enum class Handedness : uint8_t { kRight, kLeft };

// Unit vector of an axis; "+x", "-y", ...; parses "x", "+x", "-x" (any case).
Vec3 AxisVector(Axis axis);
const char* AxisName(Axis axis);
std::optional<Axis> ParseAxis(std::string_view text);

struct AxisSystem {
  Axis up = Axis::kPosY;
  Axis forward = Axis::kPosZ;
  Handedness handedness = Handedness::kRight;

  // Up and forward lie on different coordinate axes.
  bool valid() const;
  bool operator==(const AxisSystem&) const = default;
};

// glTF's (and the canonical) axes: +Y up, +Z forward, right-handed.
inline constexpr AxisSystem kGltfAxes{};
// The usual forward axis of a scene with this up axis: +Y up -> +Z, +Z up -> -Y (Blender,
// 3ds Max), -Z up -> +Y, X up -> +Z, -Y up -> -Z.
Axis DefaultForward(Axis up);
// "+y up, +z forward, right-handed".
std::string AxisSystemName(const AxisSystem& axes);

// Where a unit or an axis system came from.
enum class Origin : uint8_t {
  kUnknown,   // the file says nothing and nobody else did: values as written (axes: assumed glTF's)
  kDeclared,  // the file declares it
  kOption,    // the user gave it (--units, --up, --forward)
  kInferred,  // guessed from the data (--units auto), with a warning
};
const char* OriginName(Origin origin);  // "unknown", "declared", "option", "inferred"

struct CoordinateSystem {
  double meters_per_unit = 0.0;  // 0 when unknown
  Origin unit_origin = Origin::kUnknown;
  AxisSystem axes;               // when axes_origin is kUnknown: glTF's axes, assumed
  Origin axes_origin = Origin::kUnknown;

  bool unit_known() const { return meters_per_unit > 0.0; }
  // Declared metres with glTF's axes (what a glTF file is).
  static CoordinateSystem Gltf();
};

// Unit names: "m", "dm", "cm", "mm", "in", "ft" (and "inch", "inches", "foot", "feet", "meter",
// "metre", ...); a positive number is metres per unit ("0.0254"). nullopt for anything else.
std::optional<double> ParseUnit(std::string_view text);
// The unit's name when it is a named one (within 1e-9 relative), else "<number> m".
std::string UnitName(double meters_per_unit);
// The ASF/AMC unit of `:units length L` under the CMU convention (lengths in units of 1/L
// inch, mocap.cs.cmu.edu FAQ: metres = value * (1/0.45) * 2.54/100 for L = 0.45), and back.
double AsfLengthToMetersPerUnit(double length);
double MetersPerUnitToAsfLength(double meters_per_unit);

// x_to = scale * axes * x_from.
struct CoordinateChange {
  double scale = 1.0;
  Mat3 axes = Mat3::Identity();

  bool is_identity() const { return scale == 1.0 && axes == Mat3::Identity(); }
  bool mirrors() const { return axes.determinant() < 0; }
  Vec3 Point(const Vec3& p) const { return scale * (axes * p); }
  // The local transform in the new coordinates (see the header comment).
  Transform Apply(const Transform& local) const;
  // A 4x4 affine model or bind matrix in the new coordinates: S*C*M*C^T*S^-1 with lengths scaled.
  Mat4 Apply(const Mat4& matrix) const;
};

// The signed permutation taking coordinates in `from` to coordinates in `to`.
Mat3 AxisChange(const AxisSystem& from, const AxisSystem& to);
// From `from` to `to`: the axis change, and the unit ratio when both units are known (else 1).
CoordinateChange ChangeBetween(const CoordinateSystem& from, const CoordinateSystem& to);

// Re-expresses `motion` (rest pose, end sites, every frame) in `to`; the skeleton's coords become
// `to` (a unit unknown in the motion stays unknown unless `to` has one: its values are then
// taken as being in `to`'s unit). Returns the change applied.
CoordinateChange ChangeCoordinates(Motion& motion, const CoordinateSystem& to);
// The same for a skeleton and any number of its clips.
CoordinateChange ChangeCoordinates(Skeleton& skeleton, std::span<Clip> clips, const CoordinateSystem& to);

// The rest pose's extent along the up axis (joint origins and end sites), in the motion's units.
double RestHeight(const Motion& motion);

}  // namespace mocap
