// SPDX-License-Identifier: MIT
#include "scape_cli.h"

#include <cstdio>

#include <nlohmann/json.hpp>

#include "mocap/base/file_io.h"
#include "mocap/body/scape_file.h"
#include "mocap/retarget/retarget_job.h"
#include "mocap/skeleton/coordinate_system.h"

namespace mocap::cli {

int LoadScapeForCommand(const std::string& path, const InputOptions& input, body::ScapeModel& model,
                        std::optional<body::ScapeSolver>& solver) {
  auto loaded = body::LoadScapeModel(path, input.limits);
  PrintDiagnostics(loaded.diagnostics);
  if (!loaded.ok()) return ExitCodeFor(loaded.diagnostics);
  model = std::move(*loaded.value);
  std::string error;
  solver = body::ScapeSolver::Factor(model, &error);
  if (!solver) {
    std::fprintf(stderr, "%s: error: %s\n", path.c_str(), error.c_str());
    return kExitBadInput;
  }
  return kExitOk;
}

int ReadScapeShape(const std::string& path, const body::ScapeModel& model, uint64_t max_bytes, std::vector<double>& beta) {
  Diagnostics d;
  const auto bytes = ReadFileBytes(path, max_bytes, d);
  PrintDiagnostics(d);
  if (!bytes) return kExitIo;
  const auto j = nlohmann::json::parse(*bytes, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("shape") || !j["shape"].is_array()) {
    std::fprintf(stderr, "%s:1:1: error: /shape: expected {\"shape\": [numbers]}\n", path.c_str());
    return kExitBadInput;
  }
  const auto& s = j["shape"];
  for (size_t i = 0; i < s.size(); ++i) {
    if (!s[i].is_number() || i >= model.shape.component_count()) {
      std::fprintf(stderr, "%s: error: /shape/%zu: %s\n", path.c_str(), i,
                   s[i].is_number() ? "the model has fewer shape components" : "not a number");
      return kExitBadInput;
    }
    beta.push_back(s[i].get<double>());
  }
  return kExitOk;
}

int RetargetOntoBody(const char* command, const std::string& path, const InputOptions& input, const Skeleton& body,
                     BodyMotion& out) {
  int code = kExitOk;
  auto loaded = LoadForCommand(path, input, code);
  if (!loaded) return code;
  Motion& source = loaded->motion;
  CoordinateSystem in_body_axes = source.skeleton.coords;
  in_body_axes.axes = body.coords.axes;
  in_body_axes.axes_origin = body.coords.axes_origin;
  ChangeCoordinates(source, in_body_axes);
  const retarget::JointMap map = retarget::BuildJointMap(source.skeleton, body, {});
  if (map.pairs.empty()) {
    std::fprintf(stderr, "mocap %s: error: %s: no joint maps onto the body's skeleton\n", command, path.c_str());
    return kExitBadInput;
  }
  retarget::RetargetResult r = retarget::Retargeter(source.skeleton, body, map, source.clip).Run(source.clip, {});
  PrintDiagnostics(r.diagnostics);
  out.clip = std::move(r.clip);
  char scale[32];
  std::snprintf(scale, sizeof scale, "%.4g", r.root_scale);
  out.summary = std::to_string(map.pairs.size()) + " of " + std::to_string(body.joint_count()) +
                " body joints mapped, root scale " + scale;
  return kExitOk;
}

}  // namespace mocap::cli
