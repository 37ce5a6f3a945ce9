// SPDX-License-Identifier: MIT
// What `mocap scape` and `mocap skin --scape` share: a model file with its factorization, shape
// coefficients (COEFFS.json) and a motion retargeted onto the model's skeleton.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "cli_common.h"
#include "mocap/body/body_files.h"
#include "mocap/body/scape_model.h"
#include "mocap/body/scape_solver.h"
#include "mocap/skeleton/clip.h"

namespace mocap::cli {

// The model and its factorization; the exit code of a failure (diagnostics printed).
int LoadScapeForCommand(const std::string& path, const InputOptions& input, body::ScapeModel& model,
                        std::optional<body::ScapeSolver>& solver);

// COEFFS.json (body_files.h) for `model`: at most its component count of shape coefficients
// (missing ones are 0) and, when there is a pose, its skeleton's joints in its order.
int ReadScapeCoefficients(const std::string& path, const body::ScapeModel& model, uint64_t max_bytes,
                          body::ScapeCoefficients& coefficients);
// Its shape only.
int ReadScapeShape(const std::string& path, const body::ScapeModel& model, uint64_t max_bytes, std::vector<double>& beta);

// A motion retargeted onto a body's skeleton (the retarget library's defaults: joints mapped by
// name and role, root translation scaled by the leg length ratio, the ground kept), with the
// source first turned into the body's axes. `clip` is on `body`, at the motion's frames.
struct BodyMotion {
  Clip clip;
  std::string summary;  // "N of M joints mapped, root scale k"
};
int RetargetOntoBody(const char* command, const std::string& path, const InputOptions& input, const Skeleton& body,
                     BodyMotion& out);

}  // namespace mocap::cli
