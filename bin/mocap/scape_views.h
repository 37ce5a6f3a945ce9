// SPDX-License-Identifier: MIT
// `mocap scape render`, `measure` and `reshape`, and the silhouette form of `mocap scape fit`
// (cmd_scape_views.cpp): what cmd_scape.cpp hooks in.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "cli_common.h"

namespace mocap::cli {

// The options `fit` takes for silhouettes.
struct SilhouetteFitCli {
  std::vector<std::pair<std::string, std::string>> views;  // --silhouette CAMERA.json IMAGE.png
  std::string pose;                                        // --pose MOTION
  int64_t frame = 0;                                       // --frame F
  bool fit_pose = false;                                   // --fit-pose: from --pose, or the rest pose
  int levels = 3, iterations = 15;
  double prior = 0.01, min_iou = 0.9;
};

// Adds --silhouette, --pose, --frame, --fit-pose, --levels, --iterations, --prior and --min-iou to `fit`.
std::shared_ptr<SilhouetteFitCli> AddSilhouetteFitOptions(CLI::App& fit);

// `fit MODEL --silhouette ...`: prints the per-view IoU and the coefficients; writes COEFFS.json
// (-o) with the shape and the placement (and with --fit-pose the pose). kExitFailure when the fit is
// flagged as failed.
int RunSilhouetteFit(const std::string& model, bool json, const std::string& out, const InputOptions& input,
                     const SilhouetteFitCli& args);

// Adds render, measure and reshape to `scape`.
void SetupScapeViews(CLI::App* scape, int& exit_code);

}  // namespace mocap::cli
