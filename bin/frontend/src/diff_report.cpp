// SPDX-License-Identifier: MIT
#include "mocap/frontend/diff_report.h"

#include <utility>

namespace mocap::frontend {

bool DiffInCommonCoordinates(Motion a, Motion b, const DiffRequest& request, DiffOutcome& out, std::string& error) {
  const CoordinateSystem ca = a.skeleton.coords, cb = b.skeleton.coords;
  out.common = ca;
  if (ca.unit_known() && cb.unit_known()) {
    out.common.meters_per_unit = 1.0;
    out.common.unit_origin = Origin::kOption;
  } else if (!ca.unit_known() && cb.unit_known()) {
    out.common.meters_per_unit = cb.meters_per_unit;  // A's values taken as B's unit
    out.notes.push_back("A declares no unit: its values are taken as B's " + UnitName(cb.meters_per_unit) +
                        " (give --units)");
  } else if (ca.unit_known() && !cb.unit_known()) {
    out.notes.push_back("B declares no unit: its values are taken as A's " + UnitName(ca.meters_per_unit) +
                        " (give --units)");
  }
  // A side of unknown unit keeps its values: it takes the common unit as its own.
  if (!ca.unit_known()) a.skeleton.coords.meters_per_unit = out.common.meters_per_unit;
  if (!cb.unit_known()) b.skeleton.coords.meters_per_unit = out.common.meters_per_unit;
  ChangeCoordinates(a, out.common);
  ChangeCoordinates(b, out.common);
  out.unit_name = out.common.unit_known() ? UnitName(out.common.meters_per_unit) : "units of A";
  if (!request.out_units.empty()) {
    CoordinateTexts texts;
    texts.units = request.out_units;
    CoordinateSystem reported;
    if (!texts.Resolve(out.common, reported, error)) return false;
    out.report_scale = out.common.meters_per_unit / reported.meters_per_unit;
    out.unit_name = UnitName(reported.meters_per_unit);
  }

  out.report = DiffMotions(a, b, request.options);
  const DiffReport& r = out.report;
  // The tolerance is given in the reported unit; the default is relative to A's extent.
  out.tolerance = request.tolerance >= 0 ? request.tolerance / out.report_scale : kDiffRelativePositionTolerance * r.extent;
  bool pass = !r.joints.empty() && r.frames_compared > 0;
  pass = pass && r.max_position <= out.tolerance && r.max_world_rotation_deg <= request.rotation_tolerance &&
         r.max_local_rotation_deg <= request.rotation_tolerance;
  if (request.vv_tolerance >= 0) pass = pass && r.max_virtual_vertex <= request.vv_tolerance;
  out.pass = pass;
  return true;
}

nlohmann::ordered_json DiffJson(const std::string& a_name, const std::string& b_name, const DiffRequest& request,
                                const DiffOutcome& c) {
  const DiffReport& r = c.report;
  const auto ReportedLength = [&](double length) { return c.report_scale * length; };
  using ojson = nlohmann::ordered_json;
  ojson out;
  out["a"] = a_name;
  out["b"] = b_name;
  out["pass"] = c.pass;
  out["frames_compared"] = r.frames_compared;
  out["interpolated_a"] = r.interpolated_a;
  out["interpolated_b"] = r.interpolated_b;
  out["resampled"] = r.resampled;
  out["time_range"] = ojson::array({r.overlap_start_s, r.overlap_end_s});
  out["unit"] = c.unit_name;  // of every length below
  out["extent"] = ReportedLength(r.extent);
  out["shell_distance"] = ReportedLength(r.shell_distance);
  out["tolerance"] = {{"position", ReportedLength(c.tolerance)},
                      {"rotation_deg", request.rotation_tolerance},
                      {"virtual_vertex", request.vv_tolerance >= 0 ? ojson(ReportedLength(request.vv_tolerance)) : ojson(nullptr)}};
  out["max"] = {{"position", ReportedLength(r.max_position)},
                {"world_rotation_deg", r.max_world_rotation_deg},
                {"local_rotation_deg", r.max_local_rotation_deg},
                {"virtual_vertex", ReportedLength(r.max_virtual_vertex)}};
  out["worst_joint"] = r.worst_joint;
  ojson joints = ojson::array();
  for (const JointDiff& d : r.joints) {
    joints.push_back({{"a", d.name_a},
                      {"b", d.name_b},
                      {"max_position", ReportedLength(d.max_position)},
                      {"mean_position", ReportedLength(d.mean_position)},
                      {"max_world_rotation_deg", d.max_world_rotation_deg},
                      {"max_local_rotation_deg", d.max_local_rotation_deg},
                      {"max_virtual_vertex", ReportedLength(d.max_virtual_vertex)},
                      {"worst_time_s", d.worst_time_s},
                      {"worst_frame", d.worst_frame}});
  }
  out["joints"] = std::move(joints);
  out["unmatched_a"] = r.unmatched_a;
  out["unmatched_b"] = r.unmatched_b;
  return out;
}

}  // namespace mocap::frontend
