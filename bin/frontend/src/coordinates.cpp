// SPDX-License-Identifier: MIT
// The unit and axis options of every front end (see README "Units and axes").
#include <cstdio>
#include <string>

#include "mocap/frontend/coordinates.h"
#include "mocap/base/number_text.h"
#include "mocap/frontend/exit_codes.h"
#include "mocap/formats/fbx.h"
#include "mocap/retarget/unit_inference.h"
#include "mocap/skeleton/coordinate_system.h"

namespace mocap::frontend {
namespace {

bool ParseHandedness(const std::string& text, Handedness& out) {
  if (text == "right" || text == "r") {
    out = Handedness::kRight;
  } else if (text == "left" || text == "l") {
    out = Handedness::kLeft;
  } else {
    return false;
  }
  return true;
}

// Applies --up/--forward/--handedness texts over `axes`; false with `error` when one does not
// parse or up and forward share an axis. `prefix` is the options' prefix ("--" or "--out-").
bool ParseAxes(const std::string& up, const std::string& forward, const std::string& handedness,
               const std::string& prefix, AxisSystem& axes, std::string& error) {
  if (!up.empty()) {
    const std::optional<Axis> a = ParseAxis(up);
    if (!a) {
      error = prefix + "up '" + up + "' is not x, y, z, -x, -y or -z";
      return false;
    }
    axes.up = *a;
    // A new up axis without a forward one takes the usual forward for it.
    if (forward.empty()) axes.forward = DefaultForward(*a);
  }
  if (!forward.empty()) {
    const std::optional<Axis> a = ParseAxis(forward);
    if (!a) {
      error = prefix + "forward '" + forward + "' is not x, y, z, -x, -y or -z";
      return false;
    }
    axes.forward = *a;
  }
  if (!handedness.empty() && !ParseHandedness(handedness, axes.handedness)) {
    error = prefix + "handedness '" + handedness + "' is not right or left";
    return false;
  }
  if (!axes.valid()) {
    error = prefix + "up " + AxisName(axes.up) + " and " + prefix + "forward " + AxisName(axes.forward) +
            " lie on the same axis";
    return false;
  }
  return true;
}

// --units auto on `motion`: the inferred unit, or an error.
int InferUnit(const std::string& path, Motion& motion, Diagnostics& diagnostics) {
  std::string why_not;
  const std::optional<retarget::UnitGuess> guess = retarget::InferHumanoidUnit(motion, why_not);
  const SourceLocation where = SourceLocation::File(path);
  if (!guess) {
    diagnostics.Error(DiagCode::kUnits, where, "--units auto: " + why_not);
    return kExitBadInput;
  }
  CoordinateSystem& c = motion.skeleton.coords;
  std::string message = "--units auto: the humanoid is " + ShortestText(guess->height_units) +
                        " units tall standing, " + ShortestText(guess->height_m) + " m if the unit is " + guess->unit_name;
  if (c.unit_known() && c.unit_origin == Origin::kDeclared) {
    message += " (the file declares " + UnitName(c.meters_per_unit) + ")";
  }
  if (!guess->axis_hint.empty()) message += "; " + guess->axis_hint;
  c.meters_per_unit = guess->meters_per_unit;
  c.unit_origin = Origin::kInferred;
  diagnostics.Warning(DiagCode::kUnits, where, message);
  return kExitOk;
}

// A declared unit that makes a standing humanoid shorter than 0.9 m or taller than 2.6 m is
// probably wrong (the endorphin ASF's `length 0.01` gives 4.6 m under the CMU convention).
void WarnImplausibleDeclaredUnit(const std::string& path, const Motion& motion, Diagnostics& diagnostics) {
  const CoordinateSystem& c = motion.skeleton.coords;
  if (!c.unit_known() || c.unit_origin != Origin::kDeclared) return;
  std::string why_not;
  const std::optional<retarget::UnitGuess> guess = retarget::InferHumanoidUnit(motion, why_not);
  if (!guess) return;
  const double declared_m = guess->height_units * c.meters_per_unit;
  if (declared_m >= 0.9 && declared_m <= 2.6) return;
  std::string suggestion = UnitName(guess->meters_per_unit);  // "cm", or "0.0564444444 m"
  if (suggestion.size() > 2 && suggestion.compare(suggestion.size() - 2, 2, " m") == 0) suggestion.resize(suggestion.size() - 2);
  diagnostics.Warning(DiagCode::kUnits, SourceLocation::File(path),
                      "the declared unit (" + UnitName(c.meters_per_unit) + ") makes this humanoid " +
                          ShortestText(declared_m) + " m tall; if that is wrong, give the unit (--units " + suggestion +
                          " or --units auto)");
}

// "z" for +z, "-z" for -z: how --up and --forward take an axis.
std::string AxisArgument(Axis axis) {
  const std::string name = AxisName(axis);
  return name[0] == '+' ? name.substr(1) : name;
}

}  // namespace

int ApplyInputCoordinates(const CoordinateTexts& input, bool if_undeclared, const std::string& path, Motion& motion,
                          Diagnostics& diagnostics, std::string& usage_error) {
  CoordinateSystem& c = motion.skeleton.coords;
  const SourceLocation where = SourceLocation::File(path);
  const bool axes_declared = c.axes_origin == Origin::kDeclared, unit_declared = c.unit_origin == Origin::kDeclared;
  if ((!input.up.empty() || !input.forward.empty() || !input.handedness.empty()) &&
      !(if_undeclared && axes_declared)) {
    AxisSystem axes = c.axes;
    std::string error;
    if (!ParseAxes(input.up, input.forward, input.handedness, "--", axes, usage_error)) return kExitUsage;
    if (c.axes_origin == Origin::kDeclared && !(axes == c.axes)) {
      diagnostics.Note(DiagCode::kUnits, where,
                       "axes " + AxisSystemName(axes) + " (option) override the declared " + AxisSystemName(c.axes));
    }
    c.axes = axes;
    c.axes_origin = Origin::kOption;
  }
  if (input.units.empty() || (if_undeclared && unit_declared)) {
    WarnImplausibleDeclaredUnit(path, motion, diagnostics);
    return kExitOk;
  }
  if (input.units == "auto") return InferUnit(path, motion, diagnostics);
  const std::optional<double> mpu = ParseUnit(input.units);
  if (!mpu) {
    usage_error = "--units '" + input.units + "' is not m, cm, mm, in, ft, a positive number (metres per unit) or auto";
    return kExitUsage;
  }
  if (c.unit_known() && c.unit_origin == Origin::kDeclared && std::abs(*mpu - c.meters_per_unit) > 1e-12 * *mpu) {
    diagnostics.Note(DiagCode::kUnits, where,
                     "unit " + UnitName(*mpu) + " (option) overrides the declared " + UnitName(c.meters_per_unit));
  }
  c.meters_per_unit = *mpu;
  c.unit_origin = Origin::kOption;
  return kExitOk;
}

bool CoordinateTexts::Resolve(const CoordinateSystem& base, CoordinateSystem& out, std::string& error,
                              const std::string& prefix) const {
  out = base;
  if (!up.empty() || !forward.empty() || !handedness.empty()) {
    if (!ParseAxes(up, forward, handedness, prefix, out.axes, error)) return false;
    out.axes_origin = Origin::kOption;
  }
  if (units.empty()) return true;
  const std::optional<double> mpu = ParseUnit(units);
  if (!mpu) {
    error = prefix + "units '" + units + "' is not m, cm, mm, in, ft or a positive number (metres per unit)";
    return false;
  }
  if (!base.unit_known()) {
    error = prefix + "units " + units + ": the input's unit is unknown (its file declares none); give it with --units";
    return false;
  }
  out.meters_per_unit = *mpu;
  out.unit_origin = Origin::kOption;
  return true;
}

std::string DescribeUnit(const CoordinateSystem& coords) {
  if (!coords.unit_known()) return "unknown (values as written; give --units)";
  return UnitName(coords.meters_per_unit) + " (" + OriginName(coords.unit_origin) + ")";
}

std::string DescribeAxes(const CoordinateSystem& coords) {
  return AxisSystemName(coords.axes) +
         (coords.axes_origin == Origin::kUnknown ? " (assumed: not declared)"
                                                 : " (" + std::string(OriginName(coords.axes_origin)) + ")");
}

nlohmann::ordered_json UnitJson(const CoordinateSystem& coords) {
  nlohmann::ordered_json j;
  j["meters_per_unit"] = coords.unit_known() ? nlohmann::ordered_json(coords.meters_per_unit) : nlohmann::ordered_json(nullptr);
  j["unit"] = coords.unit_known() ? nlohmann::ordered_json(UnitName(coords.meters_per_unit)) : nlohmann::ordered_json(nullptr);
  j["origin"] = OriginName(coords.unit_origin);
  return j;
}

nlohmann::ordered_json AxesJson(const CoordinateSystem& coords) {
  nlohmann::ordered_json j;
  j["up"] = AxisName(coords.axes.up);
  j["forward"] = AxisName(coords.axes.forward);
  j["handedness"] = coords.axes.handedness == Handedness::kRight ? "right" : "left";
  j["origin"] = OriginName(coords.axes_origin);  // unknown: glTF's axes, assumed
  return j;
}

LoadOutcome LoadMotionWithCoordinates(const std::string& path, const formats::LoadOptions& options,
                                      const CoordinateTexts& coordinates, bool if_undeclared) {
  LoadOutcome out;
  ParseResult<formats::LoadedMotion> result = formats::LoadMotion(path, options);
  out.diagnostics = std::move(result.diagnostics);
  if (result.ok()) {
    out.exit_code = ApplyInputCoordinates(coordinates, if_undeclared, path, result.value->motion, out.diagnostics,
                                          out.usage_error);
    if (options.strict) out.diagnostics.PromoteWarnings();
  }
  if (!result.ok() || out.diagnostics.HasErrors() || out.exit_code != kExitOk) {
    if (out.exit_code == kExitOk) out.exit_code = out.diagnostics.HasErrors() ? ExitCodeFor(out.diagnostics) : kExitBadInput;
    return out;
  }
  out.loaded = std::move(*result.value);
  return out;
}

bool IsEulerFormat(formats::FileFormat format) {
  return format == formats::FileFormat::kBvh || format == formats::FileFormat::kAmc ||
         format == formats::FileFormat::kAsf;
}


// glTF and Collada outputs are metres, +Y up (their writers convert); BVH and ASF/AMC carry
// any unit and axes: the input's, or --out-units/--out-up/... Converts `motion` to them and
// says what the output format cannot declare. False with a usage error in `error`.
bool ApplyOutputCoordinates(const CoordinateTexts& options, formats::FileFormat out_format, const std::string& out_path,
                            Motion& motion, CoordinateReport& report, Diagnostics& diagnostics, std::string& error) {
  report.input = motion.skeleton.coords;
  if (out_format == formats::FileFormat::kFbx) {
    // FBX declares any unit and right-handed axes (GlobalSettings): the input's or the options',
    // converted here; the writer takes an unknown unit as centimetres (and warns).
    CoordinateSystem out;
    if (!options.Resolve(report.input, out, error)) return false;
    report.change = ChangeCoordinates(motion, out);
    report.output = formats::FbxOutputCoordinates(out);
    return true;
  }
  if (!IsEulerFormat(out_format)) {
    report.output = CoordinateSystem::Gltf();
    report.change = ChangeBetween(report.input, report.output);
    if (options.given()) {
      error = std::string("--out-units/--out-up/--out-forward/--out-handedness do not apply to ") +
              formats::FormatName(out_format) + " output, which is always metres with +y up";
      return false;
    }
    return true;  // the writer converts (and warns about an unknown unit)
  }
  if (!options.Resolve(report.input, report.output, error)) return false;
  report.change = ChangeCoordinates(motion, report.output);
  const SourceLocation where = SourceLocation::File(out_path);
  const CoordinateSystem& out = report.output;
  if (report.change.scale != 1.0) {
    diagnostics.Note(DiagCode::kUnits, where,
                     "lengths converted from " + UnitName(report.input.meters_per_unit) + " to " +
                         UnitName(out.meters_per_unit) + " (x" + ShortestText(report.change.scale) + ")");
  }
  if (!(report.input.axes == out.axes)) {
    diagnostics.Note(DiagCode::kUnits, where,
                     "axes converted from " + AxisSystemName(report.input.axes) + " to " + AxisSystemName(out.axes));
  }
  // What a reader of the output will not be told.
  const bool bvh = out_format == formats::FileFormat::kBvh;
  std::string untold;
  if (bvh && out.unit_known()) untold = "--units " + UnitName(out.meters_per_unit);
  if (!(out.axes == kGltfAxes)) {
    untold += std::string(untold.empty() ? "" : " ") + "--up " + AxisArgument(out.axes.up) + " --forward " +
              AxisArgument(out.axes.forward) + (out.axes.handedness == Handedness::kLeft ? " --handedness left" : "");
  }
  if (!untold.empty()) {
    diagnostics.Note(DiagCode::kUnits, where,
                     std::string(bvh ? "BVH declares no unit or axes" : "ASF/AMC declares no axes") +
                         ": read this output back with " + untold);
  }
  return true;
}

}  // namespace mocap::frontend
