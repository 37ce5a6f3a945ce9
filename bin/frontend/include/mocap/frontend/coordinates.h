// SPDX-License-Identifier: MIT
// The unit and axis options of every front end (README "Units and axes"): what a motion's file
// does not declare, or what overrides its declaration, and the coordinates an output is written
// or reported in. Also the one way a motion is loaded with them.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

#include "mocap/base/diagnostics.h"
#include "mocap/formats/motion_io.h"
#include "mocap/skeleton/coordinate_system.h"

namespace mocap::frontend {

// Unit and axes as a user gives them: units m|cm|mm|in|ft|NUMBER (metres per unit) or, for
// inputs only, auto; up and forward x|y|z|-x|-y|-z; handedness right|left. Empty: not given.
struct CoordinateTexts {
  std::string units, up, forward, handedness;

  bool given() const { return !units.empty() || !up.empty() || !forward.empty() || !handedness.empty(); }
  // `base` with the texts applied (origin kOption). False with `error` when a text does not
  // parse, or when units are given for a motion whose unit is unknown. `prefix` names the
  // options in messages ("--out-").
  bool Resolve(const CoordinateSystem& base, CoordinateSystem& out, std::string& error,
               const std::string& prefix = "--out-") const;
};

// Applies input unit and axis texts to a loaded motion: the input's unit and axes when its
// file declares none, or overriding a declaration (a note says so); units "auto" infers the
// unit from a humanoid's rest height (a warning gives the height). With `if_undeclared` the
// texts apply only where the file declares nothing (diff: one --units for a BVH beside a
// glTF). Without units, a declared unit that makes a humanoid implausibly tall or short is
// warned about. Returns kExitOk; kExitUsage with `usage_error` when a text does not parse;
// kExitBadInput (an error in `diagnostics`) when auto cannot tell.
int ApplyInputCoordinates(const CoordinateTexts& texts, bool if_undeclared, const std::string& path, Motion& motion,
                          Diagnostics& diagnostics, std::string& usage_error);

// A motion file loaded, its coordinates applied and, under `strict`, its warnings made errors.
struct LoadOutcome {
  std::optional<formats::LoadedMotion> loaded;  // set iff exit_code == kExitOk
  Diagnostics diagnostics;
  int exit_code = 0;
  std::string usage_error;  // with kExitUsage
};
LoadOutcome LoadMotionWithCoordinates(const std::string& path, const formats::LoadOptions& options,
                                      const CoordinateTexts& coordinates, bool if_undeclared = false);

// The unit and axes of a motion before and after the output coordinates were applied.
struct CoordinateReport {
  CoordinateSystem input, output;
  CoordinateChange change;
};

// True for the formats that carry any unit and axes as written (BVH, ASF, AMC).
bool IsEulerFormat(formats::FileFormat format);
// glTF and Collada outputs are metres, +y up (their writers convert; output texts are refused);
// BVH and ASF/AMC carry any unit and axes: the input's, or `texts`' (--out-units, ...); FBX any
// unit with right-handed axes. Converts `motion` to them, notes the change and what the output
// format cannot declare (a BVH has no unit, neither has axes) at `out_path`. False with a usage
// error in `error`.
bool ApplyOutputCoordinates(const CoordinateTexts& texts, formats::FileFormat out_format, const std::string& out_path,
                            Motion& motion, CoordinateReport& report, Diagnostics& diagnostics, std::string& error);

// "cm (declared)", "unknown (values as written; give --units)" and "+y up, +z forward,
// right-handed (assumed: not declared)": a motion's unit and axes with their origin, for people.
std::string DescribeUnit(const CoordinateSystem& coords);
std::string DescribeAxes(const CoordinateSystem& coords);
// The same as JSON: {"meters_per_unit": 0.01 | null, "unit": "cm" | null, "origin": ...} and
// {"up": "+y", "forward": "+z", "handedness": "right", "origin": ...}.
nlohmann::ordered_json UnitJson(const CoordinateSystem& coords);
nlohmann::ordered_json AxesJson(const CoordinateSystem& coords);

}  // namespace mocap::frontend
