// SPDX-License-Identifier: MIT
// `mocap diff` and mocapkit.diff: two motions compared in one unit and axis system, judged
// against tolerances, and the report as JSON (README "mocap diff").
//
// Default tolerances, from what float32 storage costs (measured over every shared BVH and
// ASF/AMC file converted to .glb, .gltf and .dae, both directions; README "mocap diff"): world
// positions within 1e-6 x A's rest extent (worst seen 1.76e-7, .dae) and rotations within 1e-4
// degrees (worst seen 3.05e-5, .dae). A one-degree change of one channel is 10^4 times the
// rotation tolerance.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "mocap/frontend/coordinates.h"
#include "mocap/skeleton/motion_diff.h"

namespace mocap::frontend {

inline constexpr double kDiffRelativePositionTolerance = 1e-6;  // x A's rest-pose bounding-box diagonal
inline constexpr double kDiffRotationToleranceDeg = 1e-4;

struct DiffRequest {
  DiffOptions options;             // joint map, shell distance
  double tolerance = -1;           // in the reported unit; < 0: kDiffRelativePositionTolerance x extent
  double rotation_tolerance = kDiffRotationToleranceDeg;
  double vv_tolerance = -1;        // < 0: not checked
  std::string out_units;           // the unit of reported lengths (empty: see DiffOutcome::unit_name)
};

// Both motions are compared in one coordinate system: metres with A's axes when both units are
// known, else A's units (a side of unknown unit is taken to be in the other's). Every length
// reported (errors, extent, shell, tolerance) is then scaled once more to the requested unit.
struct DiffOutcome {
  DiffReport report;               // lengths in `common`
  CoordinateSystem common;
  double report_scale = 1.0;       // reported length = report_scale x length in `common`
  std::string unit_name;           // of the reported lengths ("m", "cm", or "units of A")
  double tolerance = 0;            // position tolerance in `common`
  bool pass = false;               // joints matched, times compared, every error within tolerance
  std::vector<std::string> notes;  // what was assumed ("A declares no unit: ...")
};

// Converts copies of `a` and `b` into the comparison's coordinates and compares them. False
// with a usage error in `error` for out_units without known units.
bool DiffInCommonCoordinates(Motion a, Motion b, const DiffRequest& request, DiffOutcome& out, std::string& error);

// The report of `mocap diff --json` ("a" and "b" are the names given for the two motions).
nlohmann::ordered_json DiffJson(const std::string& a_name, const std::string& b_name, const DiffRequest& request,
                                const DiffOutcome& outcome);

}  // namespace mocap::frontend
