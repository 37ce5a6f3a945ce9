// SPDX-License-Identifier: MIT
// mocap diff A B [--skeleton ASF] [--skeleton-b ASF] [--map FILE] [--tolerance T]
//                [--rotation-tolerance DEG] [--shell D] [--json]
// Numeric conformance between two motions in any supported formats; exit 0 within tolerance,
// 1 outside (see README "mocap diff").
//
// Default tolerances, from what float32 storage costs (measured over every shared BVH and
// ASF/AMC file converted to .glb, .gltf and .dae, both directions; README "mocap diff"): world
// positions within 1e-6 x A's rest extent (worst seen 1.76e-7, .dae) and rotations within 1e-4
// degrees (worst seen 3.05e-5, .dae). A one-degree change of one channel is 10^4 times the
// rotation tolerance.
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "command.h"
#include "mocap/base/file_io.h"
#include "mocap/retarget/joint_map.h"
#include "mocap/skeleton/motion_diff.h"

namespace mocap::cli {
namespace {

constexpr double kRelativePositionTolerance = 1e-6;  // x A's rest-pose bounding-box diagonal
constexpr double kRotationToleranceDeg = 1e-4;

// Both motions are compared in one coordinate system: metres with A's axes when both units are
// known, else A's units (a side of unknown unit is taken to be in the other's). Every length the
// report prints (errors, extent, shell, tolerance) is then scaled once more to --out-units.
struct Comparison {
  CoordinateSystem common;
  double report_scale = 1.0;  // reported length = report_scale x length in `common`
  std::string unit_name;      // of the reported lengths ("m", "cm", or "units of A")
};

struct DiffArgs {
  std::string a, b;
  std::string skeleton_b;
  std::string map_file;
  double tolerance = -1;           // < 0: kRelativePositionTolerance x extent
  double rotation_tolerance = kRotationToleranceDeg;
  double vv_tolerance = -1;        // < 0: not checked
  double shell = 0;
  bool json = false;
  InputOptions input;
  OutputCoordinateOptions output;  // --out-units of the reported lengths
};

// Reads --map into `options.joint_map`: kExitOk, else the exit code (diagnostics printed).
int ReadMap(const std::string& path, DiffOptions& options) {
  mocap::Diagnostics diagnostics;
  const std::optional<std::string> text = mocap::ReadFileBytes(path, 64ull << 20, diagnostics);
  std::optional<std::vector<std::pair<std::string, std::string>>> pairs;
  if (text) pairs = retarget::ParseNamePairs(*text, path, diagnostics);
  PrintDiagnostics(diagnostics);  // errors, or the warning that roles are not used
  if (!pairs) return text ? kExitBadInput : ExitCodeFor(diagnostics);
  options.joint_map = std::move(*pairs);
  return kExitOk;
}

void PrintJson(const DiffArgs& args, const DiffReport& r, double tolerance, bool pass, const Comparison& c) {
  const auto ReportedLength = [&](double length) { return c.report_scale * length; };
  using ojson = nlohmann::ordered_json;
  ojson out;
  out["a"] = args.a;
  out["b"] = args.b;
  out["pass"] = pass;
  out["frames_compared"] = r.frames_compared;
  out["interpolated_a"] = r.interpolated_a;
  out["interpolated_b"] = r.interpolated_b;
  out["resampled"] = r.resampled;
  out["time_range"] = ojson::array({r.overlap_start_s, r.overlap_end_s});
  out["unit"] = c.unit_name;  // of every length below
  out["extent"] = ReportedLength(r.extent);
  out["shell_distance"] = ReportedLength(r.shell_distance);
  out["tolerance"] = {{"position", ReportedLength(tolerance)},
                      {"rotation_deg", args.rotation_tolerance},
                      {"virtual_vertex", args.vv_tolerance >= 0 ? ojson(ReportedLength(args.vv_tolerance)) : ojson(nullptr)}};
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
  std::fputs(JsonText(out, 2).c_str(), stdout);
}

void PrintText(const DiffArgs& args, const DiffReport& r, double tolerance, bool pass, const Comparison& c) {
  const auto ReportedLength = [&](double length) { return c.report_scale * length; };
  std::printf("%-28s %12s %12s %12s %12s %12s %10s\n", "joint", "max_pos", "mean_pos", "world_deg", "local_deg",
              "virt_vertex", "worst_t_s");
  const JointDiff* worst = nullptr;
  for (const JointDiff& d : r.joints) {
    const std::string name = d.name_a == d.name_b ? d.name_a : d.name_a + "->" + d.name_b;
    std::printf("%-28s %12.6g %12.6g %12.6g %12.6g %12.6g %10.6g\n", name.c_str(), ReportedLength(d.max_position),
                ReportedLength(d.mean_position), d.max_world_rotation_deg, d.max_local_rotation_deg,
                ReportedLength(d.max_virtual_vertex), d.worst_time_s);
    if (d.name_a == r.worst_joint) worst = &d;
  }
  std::printf("times compared: %lld (both frame times in %.6g..%.6g s; A interpolated at %lld, B at %lld); "
              "joints matched: %zu (unmatched: %zu in A, %zu in B)\n",
              static_cast<long long>(r.frames_compared), r.overlap_start_s, r.overlap_end_s,
              static_cast<long long>(r.interpolated_a), static_cast<long long>(r.interpolated_b), r.joints.size(),
              r.unmatched_a.size(), r.unmatched_b.size());
  std::string where;
  if (worst) where = " at " + FormatDouble(worst->worst_time_s) + " s (A frame " + std::to_string(worst->worst_frame) + ")";
  std::printf("max position %.6g (tolerance %.6g), max rotation %.6g deg world / %.6g deg local (tolerance %.6g), "
              "virtual vertex %.6g at shell %.6g; worst joint: %s%s\n",
              ReportedLength(r.max_position), ReportedLength(tolerance), r.max_world_rotation_deg,
              r.max_local_rotation_deg, args.rotation_tolerance, ReportedLength(r.max_virtual_vertex),
              ReportedLength(r.shell_distance), r.worst_joint.empty() ? "-" : r.worst_joint.c_str(), where.c_str());
  std::printf("lengths in %s\n", c.unit_name.c_str());
  std::printf("%s\n", pass ? "PASS" : "FAIL");
}

// Converts both motions into the comparison's coordinates (see Comparison); notes on stderr
// what was assumed. False with a usage error for --out-units without known units.
bool ToCommonCoordinates(const DiffArgs& args, Motion& a, Motion& b, Comparison& out, std::string& error) {
  const CoordinateSystem ca = a.skeleton.coords, cb = b.skeleton.coords;
  out.common = ca;
  if (ca.unit_known() && cb.unit_known()) {
    out.common.meters_per_unit = 1.0;
    out.common.unit_origin = Origin::kOption;
  } else if (!ca.unit_known() && cb.unit_known()) {
    out.common.meters_per_unit = cb.meters_per_unit;  // A's values taken as B's unit
    std::fprintf(stderr, "mocap diff: note: A declares no unit: its values are taken as B's %s (give --units)\n",
                 UnitName(cb.meters_per_unit).c_str());
  } else if (ca.unit_known() && !cb.unit_known()) {
    std::fprintf(stderr, "mocap diff: note: B declares no unit: its values are taken as A's %s (give --units)\n",
                 UnitName(ca.meters_per_unit).c_str());
  }
  // A side of unknown unit keeps its values: it takes the common unit as its own.
  if (!ca.unit_known()) a.skeleton.coords.meters_per_unit = out.common.meters_per_unit;
  if (!cb.unit_known()) b.skeleton.coords.meters_per_unit = out.common.meters_per_unit;
  ChangeCoordinates(a, out.common);
  ChangeCoordinates(b, out.common);
  out.unit_name = out.common.unit_known() ? UnitName(out.common.meters_per_unit) : "units of A";
  if (!args.output.units.empty()) {
    CoordinateSystem reported;
    if (!args.output.Resolve(out.common, reported, error)) return false;
    out.report_scale = out.common.meters_per_unit / reported.meters_per_unit;
    out.unit_name = UnitName(reported.meters_per_unit);
  }
  return true;
}

int RunDiff(const DiffArgs& args) {
  DiffOptions options;
  options.shell_distance = args.shell;
  if (!args.map_file.empty()) {
    if (const int code = ReadMap(args.map_file, options); code != kExitOk) return code;
  }
  int exit_code = kExitOk;
  InputOptions input_a = args.input;
  input_a.coordinates_if_undeclared = true;
  auto a = LoadForCommand(args.a, input_a, exit_code);
  if (!a) return exit_code;
  InputOptions input_b = input_a;
  input_b.skeleton_path = args.skeleton_b;
  auto b = LoadForCommand(args.b, input_b, exit_code);
  if (!b) return exit_code;
  Comparison comparison;
  if (std::string error; !ToCommonCoordinates(args, a->motion, b->motion, comparison, error)) {
    return UsageError("diff", error);
  }

  const DiffReport r = DiffMotions(a->motion, b->motion, options);
  // --tolerance is in the reported unit; the default is relative to A's extent.
  const double tolerance =
      args.tolerance >= 0 ? args.tolerance / comparison.report_scale : kRelativePositionTolerance * r.extent;
  bool pass = !r.joints.empty() && r.frames_compared > 0;
  pass = pass && r.max_position <= tolerance && r.max_world_rotation_deg <= args.rotation_tolerance &&
         r.max_local_rotation_deg <= args.rotation_tolerance;
  if (args.vv_tolerance >= 0) pass = pass && r.max_virtual_vertex <= args.vv_tolerance;
  if (args.json) {
    PrintJson(args, r, tolerance, pass, comparison);
  } else {
    PrintText(args, r, tolerance, pass, comparison);
  }
  if (r.joints.empty()) std::fprintf(stderr, "mocap diff: error: no joint of A matches a joint of B (use --map)\n");
  return pass ? kExitOk : kExitFailure;
}

void Setup(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<DiffArgs>(app, "diff",
      "Compare two motions numerically (exit 0 within tolerance, 1 outside)", exit_code, RunDiff);
  cmd->add_option("A", args->a, "Reference motion")->required();
  cmd->add_option("B", args->b, "Motion to compare")->required();
  args->input.Register(*cmd);
  cmd->add_option("--skeleton-b", args->skeleton_b, "ASF skeleton for B when B is an AMC");
  cmd->add_option("--map", args->map_file, "JSON joint pairs {\"nameInA\": \"nameInB\", ...}, {\"joint_map\": {...}} or a retarget map's \"joints\"");
  cmd->add_option("--tolerance", args->tolerance,
                  "Max joint position error in the reported unit (m when both units are known, else A's; default "
                  "1e-6 x A's rest-pose diagonal: float32 storage, "
                  "as in .glb/.gltf/.dae, costs up to 1.8e-7 of it on the shared files)");
  cmd->add_option("--rotation-tolerance", args->rotation_tolerance,
                  "Max rotation error in degrees, world and local (default 1e-4: float32 storage costs up to "
                  "3.1e-5 on the shared files; one degree on one channel fails)");
  cmd->add_option("--vv-tolerance", args->vv_tolerance, "Max virtual-vertex error (default: not checked)");
  cmd->add_option("--shell", args->shell, "Virtual-vertex shell distance (default 2% of A's rest extent)");
  cmd->add_flag("--json", args->json, "Machine-readable report on stdout");
  args->output.Register(*cmd, "the reported lengths (default: m when both units are known, else A's)",
                        /*with_axes=*/false);
}

MOCAP_REGISTER_COMMAND(50, Setup);

}  // namespace
}  // namespace mocap::cli
