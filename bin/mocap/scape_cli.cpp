// SPDX-License-Identifier: MIT
#include "scape_cli.h"

#include <cstdio>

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

int ReadScapeCoefficients(const std::string& path, const body::ScapeModel& model, uint64_t max_bytes,
                          body::ScapeCoefficients& coefficients) {
  Diagnostics d;
  const auto bytes = ReadFileBytes(path, max_bytes, d);
  PrintDiagnostics(d);
  if (!bytes) return kExitIo;
  auto parsed = body::ParseScapeCoefficients(*bytes, path);
  PrintDiagnostics(parsed.diagnostics);
  if (!parsed.ok()) return ExitCodeFor(parsed.diagnostics);
  body::ScapeCoefficients& c = *parsed.value;
  Diagnostics fit;
  if (c.shape.size() > model.shape.component_count()) {
    fit.Error(DiagCode::kBodyCoefficients, SourceLocation::Json(path, "/shape/" + std::to_string(model.shape.component_count())),
              "the model has fewer shape components (" + std::to_string(model.shape.component_count()) + ")");
  }
  const Skeleton& sk = model.skeleton;
  if (!c.pose_joints.empty() && c.pose_joints.size() != static_cast<size_t>(sk.joint_count())) {
    fit.Error(DiagCode::kBodyCoefficients, SourceLocation::Json(path, "/pose/joints"),
              "expected the model skeleton's " + std::to_string(sk.joint_count()) + " joint names, found " +
                  std::to_string(c.pose_joints.size()));
  }
  for (size_t j = 0; j < c.pose_joints.size() && !fit.HasErrors(); ++j) {
    if (c.pose_joints[j] != sk.names[j]) {
      fit.Error(DiagCode::kBodyCoefficients, SourceLocation::Json(path, "/pose/joints/" + std::to_string(j)),
                "expected \"" + sk.names[j] + "\" (the model skeleton's joint " + std::to_string(j) + ")");
    }
  }
  PrintDiagnostics(fit);
  if (fit.HasErrors()) return kExitBadInput;
  coefficients = std::move(c);
  return kExitOk;
}

int ReadScapeShape(const std::string& path, const body::ScapeModel& model, uint64_t max_bytes, std::vector<double>& beta) {
  body::ScapeCoefficients c;
  if (const int code = ReadScapeCoefficients(path, model, max_bytes, c); code) return code;
  beta = std::move(c.shape);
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
