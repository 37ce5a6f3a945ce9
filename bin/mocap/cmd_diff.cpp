// SPDX-License-Identifier: MIT
// mocap diff A B [--skeleton ASF] [--skeleton-b ASF] [--map FILE] [--tolerance T]
//                [--rotation-tolerance DEG] [--shell D] [--json]
// Numeric conformance between two motions in any supported formats; exit 0 within tolerance,
// 1 outside (see README "mocap diff").
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "command.h"
#include "mocap/skeleton/motion_diff.h"

namespace mocap::cli {
namespace {

struct DiffArgs {
  std::string a, b;
  std::string skeleton_b;
  std::string map_file;
  double tolerance = -1;           // < 0: 1e-6 x extent
  double rotation_tolerance = 1e-4;
  double vv_tolerance = -1;        // < 0: not checked
  double shell = 0;
  bool json = false;
  InputOptions input;
};

bool ReadMap(const std::string& path, DiffOptions& options, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = "cannot open map file '" + path + "'";
    return false;
  }
  const nlohmann::json doc = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object()) {
    error = "map file '" + path + "' is not a JSON object";
    return false;
  }
  const nlohmann::json& map = doc.contains("joint_map") ? doc["joint_map"] : doc;
  if (!map.is_object()) {
    error = "map file '" + path + "': /joint_map must be an object of name pairs";
    return false;
  }
  for (auto it = map.begin(); it != map.end(); ++it) {
    if (!it.value().is_string()) {
      error = "map file '" + path + "': /" + it.key() + " must be a string (the joint name in B)";
      return false;
    }
    options.joint_map.emplace_back(it.key(), it.value().get<std::string>());
  }
  return true;
}

int RunDiff(const DiffArgs& args) {
  DiffOptions options;
  options.shell_distance = args.shell;
  if (!args.map_file.empty()) {
    std::string error;
    if (!ReadMap(args.map_file, options, error)) {
      std::fprintf(stderr, "mocap diff: error: %s\n", error.c_str());
      return kExitIo;
    }
  }
  int exit_code = kExitOk;
  const auto a = LoadForCommand(args.a, args.input, exit_code);
  if (!a) return exit_code;
  InputOptions input_b = args.input;
  input_b.skeleton_path = args.skeleton_b;
  const auto b = LoadForCommand(args.b, input_b, exit_code);
  if (!b) return exit_code;

  const DiffReport r = DiffMotions(a->motion, b->motion, options);
  const double tolerance = args.tolerance >= 0 ? args.tolerance : 1e-6 * r.extent;
  bool pass = !r.joints.empty() && r.frames_compared > 0;
  pass = pass && r.max_position <= tolerance && r.max_world_rotation_deg <= args.rotation_tolerance &&
         r.max_local_rotation_deg <= args.rotation_tolerance;
  if (args.vv_tolerance >= 0) pass = pass && r.max_virtual_vertex <= args.vv_tolerance;

  if (args.json) {
    nlohmann::ordered_json out;
    out["a"] = args.a;
    out["b"] = args.b;
    out["pass"] = pass;
    out["frames_compared"] = r.frames_compared;
    out["resampled"] = r.resampled;
    out["extent"] = r.extent;
    out["shell_distance"] = r.shell_distance;
    out["tolerance"] = {{"position", tolerance}, {"rotation_deg", args.rotation_tolerance},
                        {"virtual_vertex", args.vv_tolerance >= 0 ? nlohmann::ordered_json(args.vv_tolerance) : nlohmann::ordered_json(nullptr)}};
    out["max"] = {{"position", r.max_position},
                  {"world_rotation_deg", r.max_world_rotation_deg},
                  {"local_rotation_deg", r.max_local_rotation_deg},
                  {"virtual_vertex", r.max_virtual_vertex}};
    out["worst_joint"] = r.worst_joint;
    nlohmann::ordered_json joints = nlohmann::ordered_json::array();
    for (const JointDiff& d : r.joints) {
      joints.push_back({{"a", d.name_a},
                        {"b", d.name_b},
                        {"max_position", d.max_position},
                        {"mean_position", d.mean_position},
                        {"max_world_rotation_deg", d.max_world_rotation_deg},
                        {"max_local_rotation_deg", d.max_local_rotation_deg},
                        {"max_virtual_vertex", d.max_virtual_vertex},
                        {"worst_frame", d.worst_frame}});
    }
    out["joints"] = std::move(joints);
    out["unmatched_a"] = r.unmatched_a;
    out["unmatched_b"] = r.unmatched_b;
    std::fputs(JsonText(out, 2).c_str(), stdout);
  } else {
    std::printf("%-28s %12s %12s %12s %12s %12s\n", "joint", "max_pos", "mean_pos", "world_deg", "local_deg", "virt_vertex");
    for (const JointDiff& d : r.joints) {
      const std::string name = d.name_a == d.name_b ? d.name_a : d.name_a + "->" + d.name_b;
      std::printf("%-28s %12.6g %12.6g %12.6g %12.6g %12.6g\n", name.c_str(), d.max_position, d.mean_position,
                  d.max_world_rotation_deg, d.max_local_rotation_deg, d.max_virtual_vertex);
    }
    std::printf("frames compared: %lld%s; joints matched: %zu (unmatched: %zu in A, %zu in B)\n",
                static_cast<long long>(r.frames_compared), r.resampled ? " (B sampled at A's times)" : "", r.joints.size(),
                r.unmatched_a.size(), r.unmatched_b.size());
    std::printf("max position %.6g (tolerance %.6g), max rotation %.6g deg world / %.6g deg local (tolerance %.6g), "
                "virtual vertex %.6g at shell %.6g; worst joint: %s\n",
                r.max_position, tolerance, r.max_world_rotation_deg, r.max_local_rotation_deg, args.rotation_tolerance,
                r.max_virtual_vertex, r.shell_distance, r.worst_joint.empty() ? "-" : r.worst_joint.c_str());
    std::printf("%s\n", pass ? "PASS" : "FAIL");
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
  cmd->add_option("--map", args->map_file, "JSON joint map {\"nameInA\": \"nameInB\", ...} (or {\"joint_map\": {...}})");
  cmd->add_option("--tolerance", args->tolerance, "Max joint position error in A's units (default 1e-6 x A's rest extent)");
  cmd->add_option("--rotation-tolerance", args->rotation_tolerance, "Max rotation error in degrees, world and local (default 1e-4)");
  cmd->add_option("--vv-tolerance", args->vv_tolerance, "Max virtual-vertex error (default: not checked)");
  cmd->add_option("--shell", args->shell, "Virtual-vertex shell distance (default 2% of A's rest extent)");
  cmd->add_flag("--json", args->json, "Machine-readable report on stdout");
}

MOCAP_REGISTER_COMMAND(50, Setup);

}  // namespace
}  // namespace mocap::cli
