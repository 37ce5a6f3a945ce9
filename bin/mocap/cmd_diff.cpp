// SPDX-License-Identifier: MIT
// mocap diff A B [--skeleton ASF] [--skeleton-b ASF] [--map FILE] [--tolerance T]
//                [--rotation-tolerance DEG] [--shell D] [--json]
// Numeric conformance between two motions in any supported formats; exit 0 within tolerance,
// 1 outside (see README "mocap diff").
//
// The comparison, its tolerances and its JSON are frontend/diff_report.h's.
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "command.h"
#include "mocap/base/file_io.h"
#include "mocap/frontend/diff_report.h"
#include "mocap/retarget/joint_map.h"
#include "mocap/skeleton/motion_diff.h"

namespace mocap::cli {
namespace {

struct DiffArgs {
  std::string a, b;
  std::string skeleton_b;
  std::string map_file;
  frontend::DiffRequest request;  // --tolerance, --rotation-tolerance, --vv-tolerance, --shell, --map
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

void PrintText(const DiffArgs& args, const frontend::DiffOutcome& c) {
  const DiffReport& r = c.report;
  const double tolerance = c.tolerance;
  const bool pass = c.pass;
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
              r.max_local_rotation_deg, args.request.rotation_tolerance, ReportedLength(r.max_virtual_vertex),
              ReportedLength(r.shell_distance), r.worst_joint.empty() ? "-" : r.worst_joint.c_str(), where.c_str());
  std::printf("lengths in %s\n", c.unit_name.c_str());
  std::printf("%s\n", pass ? "PASS" : "FAIL");
}

int RunDiff(const DiffArgs& args) {
  frontend::DiffRequest request = args.request;
  request.out_units = args.output.units;
  if (!args.map_file.empty()) {
    if (const int code = ReadMap(args.map_file, request.options); code != kExitOk) return code;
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
  frontend::DiffOutcome outcome;
  std::string error;
  const bool compared = frontend::DiffInCommonCoordinates(std::move(a->motion), std::move(b->motion), request, outcome, error);
  for (const std::string& note : outcome.notes) {
    if (!QuietOutput()) std::fprintf(stderr, "mocap diff: note: %s\n", note.c_str());
  }
  if (!compared) return UsageError("diff", error);
  if (args.json) {
    std::fputs(JsonText(frontend::DiffJson(args.a, args.b, request, outcome), 2).c_str(), stdout);
  } else {
    PrintText(args, outcome);
  }
  if (outcome.report.joints.empty()) std::fprintf(stderr, "mocap diff: error: no joint of A matches a joint of B (use --map)\n");
  return outcome.pass ? kExitOk : kExitFailure;
}

void Setup(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<DiffArgs>(app, "diff",
      "Compare two motions numerically (exit 0 within tolerance, 1 outside)", exit_code, RunDiff);
  cmd->add_option("A", args->a, "Reference motion")->required();
  cmd->add_option("B", args->b, "Motion to compare")->required();
  args->input.Register(*cmd);
  cmd->add_option("--skeleton-b", args->skeleton_b, "ASF skeleton for B when B is an AMC");
  cmd->add_option("--map", args->map_file, "JSON joint pairs {\"nameInA\": \"nameInB\", ...}, {\"joint_map\": {...}} or a retarget map's \"joints\"");
  cmd->add_option("--tolerance", args->request.tolerance,
                  "Max joint position error in the reported unit (m when both units are known, else A's; default "
                  "1e-6 x A's rest-pose diagonal: float32 storage, "
                  "as in .glb/.gltf/.dae, costs up to 1.8e-7 of it on the shared files)");
  cmd->add_option("--rotation-tolerance", args->request.rotation_tolerance,
                  "Max rotation error in degrees, world and local (default 1e-4: float32 storage costs up to "
                  "3.1e-5 on the shared files; one degree on one channel fails)");
  cmd->add_option("--vv-tolerance", args->request.vv_tolerance, "Max virtual-vertex error (default: not checked)");
  cmd->add_option("--shell", args->request.options.shell_distance, "Virtual-vertex shell distance (default 2% of A's rest extent)");
  cmd->add_flag("--json", args->json, "Machine-readable report on stdout");
  args->output.Register(*cmd, "the reported lengths (default: m when both units are known, else A's)",
                        /*with_axes=*/false);
}

MOCAP_REGISTER_COMMAND(50, Setup);

}  // namespace
}  // namespace mocap::cli
