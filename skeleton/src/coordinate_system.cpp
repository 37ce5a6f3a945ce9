// SPDX-License-Identifier: MIT
#include "mocap/skeleton/coordinate_system.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/local_to_model_job.h"

namespace mocap {
namespace {

struct NamedUnit {
  const char* name;
  double meters_per_unit;
};
// The first entry of each value is its display name.
constexpr NamedUnit kUnits[] = {
    {"m", 1.0},        {"meter", 1.0},       {"meters", 1.0},   {"metre", 1.0},     {"metres", 1.0},
    {"dm", 0.1},       {"cm", 0.01},         {"mm", 0.001},     {"in", 0.0254},     {"inch", 0.0254},
    {"inches", 0.0254}, {"ft", 0.3048},      {"foot", 0.3048},  {"feet", 0.3048},
};

std::string Lower(std::string_view text) {
  std::string s(text);
  for (char& c : s) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return s;
}

int AxisIndex(Axis axis) { return static_cast<int>(axis) / 2; }

// Rows: the file's left, up and forward directions; maps file coordinates to glTF's.
Mat3 ToGltfBasis(const AxisSystem& axes) {
  const Vec3 up = AxisVector(axes.up), forward = AxisVector(axes.forward);
  const double hand = axes.handedness == Handedness::kRight ? 1.0 : -1.0;
  Mat3 m;
  m.row(0) = hand * up.cross(forward);
  m.row(1) = up;
  m.row(2) = forward;
  return m;
}

}  // namespace

Vec3 AxisVector(Axis axis) {
  Vec3 v = Vec3::Zero();
  v[AxisIndex(axis)] = static_cast<int>(axis) % 2 == 0 ? 1.0 : -1.0;
  return v;
}

const char* AxisName(Axis axis) {
  static constexpr const char* kNames[] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  return kNames[static_cast<int>(axis)];
}

std::optional<Axis> ParseAxis(std::string_view text) {
  const std::string s = Lower(text);
  bool negative = false;
  std::string_view name = s;
  if (!name.empty() && (name[0] == '+' || name[0] == '-')) {
    negative = name[0] == '-';
    name.remove_prefix(1);
  }
  if (name.size() != 1 || name[0] < 'x' || name[0] > 'z') return std::nullopt;
  return static_cast<Axis>((name[0] - 'x') * 2 + (negative ? 1 : 0));
}

bool AxisSystem::valid() const { return AxisIndex(up) != AxisIndex(forward); }

Axis DefaultForward(Axis up) {
  switch (up) {
    case Axis::kPosY: return Axis::kPosZ;
    case Axis::kNegY: return Axis::kNegZ;
    case Axis::kPosZ: return Axis::kNegY;
    case Axis::kNegZ: return Axis::kPosY;
    case Axis::kPosX:
    case Axis::kNegX: return Axis::kPosZ;
  }
  return Axis::kPosZ;
}

std::string AxisSystemName(const AxisSystem& axes) {
  return std::string(AxisName(axes.up)) + " up, " + AxisName(axes.forward) + " forward, " +
         (axes.handedness == Handedness::kRight ? "right-handed" : "left-handed");
}

const char* OriginName(Origin origin) {
  switch (origin) {
    case Origin::kUnknown: return "unknown";
    case Origin::kDeclared: return "declared";
    case Origin::kOption: return "option";
    case Origin::kInferred: return "inferred";
  }
  return "unknown";
}

CoordinateSystem CoordinateSystem::Gltf() {
  CoordinateSystem c;
  c.meters_per_unit = 1.0;
  c.unit_origin = Origin::kDeclared;
  c.axes = kGltfAxes;
  c.axes_origin = Origin::kDeclared;
  return c;
}

std::optional<double> ParseUnit(std::string_view text) {
  const std::string s = Lower(text);
  for (const NamedUnit& u : kUnits) {
    if (s == u.name) return u.meters_per_unit;
  }
  double value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || end != s.data() + s.size() || !(value > 0) || !std::isfinite(value)) return std::nullopt;
  return value;
}

std::string UnitName(double meters_per_unit) {
  for (const NamedUnit& u : kUnits) {
    if (std::abs(meters_per_unit - u.meters_per_unit) <= 1e-9 * u.meters_per_unit) return u.name;
  }
  if (!(meters_per_unit > 0)) return "unknown";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g m", meters_per_unit);
  return buf;
}

double AsfLengthToMetersPerUnit(double length) { return 0.0254 / length; }
double MetersPerUnitToAsfLength(double meters_per_unit) { return 0.0254 / meters_per_unit; }

Transform CoordinateChange::Apply(const Transform& local) const {
  if (is_identity()) return local;
  Transform t = local;
  // For a signed permutation C, C R(axis, angle) C^T = R(det(C) C axis, angle): the quaternion's
  // vector part is permuted (and negated for a mirror), exactly.
  const double det = axes.determinant() < 0 ? -1.0 : 1.0;
  const Vec3 v = det * (axes * local.rotation.vec());
  t.rotation = QuatFromXYZW(v.x(), v.y(), v.z(), local.rotation.w());
  t.translation = Point(local.translation);
  t.scale = axes.cwiseAbs() * local.scale;
  return t;
}

Mat4 CoordinateChange::Apply(const Mat4& matrix) const {
  if (is_identity()) return matrix;
  Mat4 out = Mat4::Identity();
  out.topLeftCorner<3, 3>() = axes * matrix.topLeftCorner<3, 3>() * axes.transpose();
  out.topRightCorner<3, 1>() = Point(matrix.topRightCorner<3, 1>());
  out.bottomRows<1>() = matrix.bottomRows<1>();
  return out;
}

Mat3 AxisChange(const AxisSystem& from, const AxisSystem& to) {
  return ToGltfBasis(to).transpose() * ToGltfBasis(from);
}

CoordinateChange ChangeBetween(const CoordinateSystem& from, const CoordinateSystem& to) {
  CoordinateChange change;
  change.axes = AxisChange(from.axes, to.axes);
  if (from.unit_known() && to.unit_known()) change.scale = from.meters_per_unit / to.meters_per_unit;
  return change;
}

CoordinateChange ChangeCoordinates(Motion& motion, const CoordinateSystem& to) {
  return ChangeCoordinates(motion.skeleton, std::span<Clip>(&motion.clip, 1), to);
}

CoordinateChange ChangeCoordinates(Skeleton& s, std::span<Clip> clips, const CoordinateSystem& to) {
  const CoordinateChange change = ChangeBetween(s.coords, to);
  if (!change.is_identity()) {
    for (Transform& t : s.rest_local) t = change.Apply(t);
    for (EndSite& e : s.end_sites) e.offset = change.Point(e.offset);
  }
  for (Clip& c : clips) {
    if (change.is_identity()) break;
    for (size_t i = 0; i < c.rotations.size(); ++i) {
      Transform t;
      t.rotation = c.rotations[i];
      if (c.has_scales()) t.scale = c.scales[i];
      t = change.Apply(t);
      c.rotations[i] = t.rotation;
      if (c.has_scales()) c.scales[i] = t.scale;
    }
    // A translation changes on its own (Apply's Point), whether keyed or static.
    for (Vec3& t : c.translation_keys) t = change.Point(t);
    for (Vec3& t : c.static_translations) t = change.Point(t);
  }
  s.coords = to;
  return change;
}

double RestHeight(const Motion& motion) {
  const Skeleton& s = motion.skeleton;
  const std::vector<Mat4> rest = RestModelTransforms(s);
  const Vec3 up = AxisVector(s.coords.axes.up);
  double lo = INFINITY, hi = -INFINITY;
  for (const Vec3& p : PosePoints(s, rest)) {
    lo = std::min(lo, up.dot(p));
    hi = std::max(hi, up.dot(p));
  }
  return hi >= lo ? hi - lo : 0.0;
}

}  // namespace mocap
