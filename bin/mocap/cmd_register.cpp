// SPDX-License-Identifier: MIT
// mocap register TEMPLATE.obj TARGET.(obj|ply) -o OUT.obj [--markers MARKERS.json] [--json]
//   Non-rigid registration of the template to a scan (mocap/body/registration.h): the output has
//   the template's vertices (in its order), triangles and uvs, placed on the target's surface. The
//   target is a mesh, or a point cloud (an OBJ of "v" lines, with "vn" normals if known; a PLY
//   without faces, with nx ny nz if known).
#include <cstdio>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_body_mesh.h"
#include "cli_common.h"
#include "command.h"
#include "mocap/body/registration.h"
#include "mocap/formats/ply.h"
#include "mocap/formats/vertex_cache.h"

namespace mocap::cli {
namespace {

using Json = nlohmann::ordered_json;

struct RegisterArgs {
  std::string template_path, target_path, markers, out;
  bool json = false, strict = false;
  uint64_t max_bytes = 1ull << 30;
};

Json ResultJson(const body::RegistrationResult& r, size_t target_points) {
  Json stages = Json::array();
  for (const body::RegistrationStageReport& s : r.stages) {
    stages.push_back(Json{{"stiffness", s.stage.stiffness},
                          {"marker_weight", s.stage.marker_weight},
                          {"iterations", s.iterations},
                          {"factorizations", s.factorizations},
                          {"correspondences", s.correspondences},
                          {"mean_residual", s.mean_residual},
                          {"max_residual", s.max_residual},
                          {"marker_rms", s.marker_rms},
                          {"seconds", s.seconds}});
  }
  return Json{{"vertices", r.positions.size() / 3},
              {"target_points", target_points},
              {"stages", stages},
              {"mean_distance", r.mean_distance},
              {"max_distance", r.max_distance},
              {"seconds", Json{{"setup", r.setup_seconds}, {"total", r.seconds}}}};
}

// The scan as a mesh (positions, normals if any, triangles if any), by its extension.
std::optional<skin::Mesh> ReadTarget(const std::string& path, bool ply, uint64_t max_bytes, Diagnostics& d) {
  if (ply) {
    formats::PlyReadOptions options;
    options.max_bytes = max_bytes;
    auto r = formats::ReadPly(path, options);
    d.Append(r.diagnostics);
    if (r.ok()) return std::move(r.value->mesh);
    return std::nullopt;
  }
  auto r = formats::ReadObj(path, max_bytes);
  d.Append(r.diagnostics);
  if (r.ok()) return std::move(r.value->mesh);
  return std::nullopt;
}

int RunRegister(const RegisterArgs& args) {
  const std::string extension = std::filesystem::path(args.target_path).extension().string();
  if (extension != ".obj" && extension != ".ply")
    return UsageError("register", args.target_path + ": the target must be an .obj or a .ply (a mesh or a point cloud)");
  Diagnostics d;
  const auto finish = [&d]() {
    PrintDiagnostics(d);
    return ExitCodeFor(d);
  };
  const auto tmpl = ReadCheckedMesh(args.template_path, args.strict, args.max_bytes, d);
  const std::optional<skin::Mesh> target = ReadTarget(args.target_path, extension == ".ply", args.max_bytes, d);
  std::optional<VertexPairs> pairs;
  if (!args.markers.empty()) pairs = ReadVertexPairs(args.markers, args.max_bytes, d);
  if (!tmpl || !target || (!args.markers.empty() && !pairs) || d.HasErrors()) return finish();
  const skin::Mesh& scan = *target;
  std::vector<body::MarkerPair> markers;
  if (pairs) {
    if (!CheckPairRange(*pairs, 0, tmpl->mesh.vertex_count(), "template vertex", d) ||
        !CheckPairRange(*pairs, 1, scan.vertex_count(), "target point", d))
      return finish();
    for (const auto& p : pairs->pairs) markers.push_back({p[0], p[1]});
  }
  body::RegistrationOptions options;
  ProgressBar progress("registering", static_cast<int64_t>(options.stages.size()) * options.max_iterations, 1);
  std::string error;
  const auto result = body::RegisterTemplate(
      tmpl->mesh.positions, tmpl->mesh.triangles, {scan.positions, scan.normals, scan.triangles}, markers, options,
      [&progress](int done, int) { progress.Update(done); }, &error);
  progress.Finish();
  if (!result) {
    std::fprintf(stderr, "mocap register: %s: error: %s\n", args.target_path.c_str(), error.c_str());
    return kExitBadInput;
  }
  skin::Mesh out = tmpl->mesh;
  out.positions = result->positions;
  out.normals.clear();
  formats::WriteObj(args.out, out, d);
  PrintDiagnostics(d);
  if (d.HasErrors()) return ExitCodeFor(d);
  if (args.json) {
    std::printf("%s\n", JsonText(ResultJson(*result, scan.vertex_count())).c_str());
  } else {
    for (const body::RegistrationStageReport& s : result->stages) {
      std::printf("stiffness %s, markers %s: %d iterations (%d factorizations), %zu correspondences, "
                  "residual mean %s max %s\n",
                  FormatDouble(s.stage.stiffness).c_str(), FormatDouble(s.stage.marker_weight).c_str(), s.iterations,
                  s.factorizations, s.correspondences, FormatDouble(s.mean_residual).c_str(), FormatDouble(s.max_residual).c_str());
    }
    std::printf("%zu vertices written to %s: distance to the target mean %s max %s; %.2f s\n",
                out.vertex_count(), args.out.c_str(), FormatDouble(result->mean_distance).c_str(),
                FormatDouble(result->max_distance).c_str(), result->seconds);
  }
  return kExitOk;
}

void SetupRegister(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<RegisterArgs>(
      app, "register", "Register a template mesh to a scan (non-rigid ICP, Amberg 2007)", exit_code, RunRegister);
  cmd->add_option("TEMPLATE", args->template_path, "The template mesh (.obj)")->required();
  cmd->add_option("TARGET", args->target_path, "The scan: a mesh or a point cloud (.obj or .ply), any vertex order")->required();
  cmd->add_option("-o,--output", args->out, "The registered template (.obj)")->required();
  cmd->add_option("--markers", args->markers, "JSON {\"pairs\": [[template_vertex, target_index], ...]}");
  cmd->add_flag("--json", args->json, "Print per-stage residuals, distances and timings as JSON");
  cmd->add_flag("--strict", args->strict, "Refuse a template with warnings (non-manifold edges)");
  cmd->add_option("--max-bytes", args->max_bytes, "Largest input file read (default 1 GiB)");
}

}  // namespace

MOCAP_REGISTER_COMMAND(84, SetupRegister);

}  // namespace mocap::cli
