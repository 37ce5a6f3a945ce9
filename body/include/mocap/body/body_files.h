// SPDX-License-Identifier: MIT
// The small text files of the body commands, parsed here (not in the command line tool) so that
// they are fuzzed and tested like every other input (fuzz/body_files_fuzz.cpp):
//  - shape coefficients (COEFFS.json of scape fit, eval, render and reshape):
//      {"shape": [beta...], "placement": {"rotation": [9, row-major], "translation": [3],
//       "centre": [3]}, "pose": {"joints": [names], "rotations": [[w, x, y, z], ...]}}
//    placement and pose optional; the body is R (Y - centre) + centre + translation. Errors
//    BODY007 at the JSON pointer.
//  - vertex pairs (markers of register, correspondences of deform-transfer): JSON
//      {"pairs": [[a, b], ...]}  (errors GEN005 at the pointer), or a .cons text file (the
//    deformation transfer code's: a count on the first line, then "source, target" per line;
//    errors GEN005 at line:col).
//  - the manifest scape synth writes beside its poses:
//      {"makehuman": "folder", "joints": [names], "poses": [{"file": "name.obj",
//       "rotations": [[w, x, y, z] per joint]}, ...]}
//    (makehuman and a pose's rotations optional). Errors BODY008 at the pointer.
// Checks against a model or a skeleton (coefficient counts, joint names) are the caller's; these
// check the files' own structure: types, counts, finite numbers, unit quaternions (within 1e-3
// for the manifest's, written with 6 digits; 1e-6 for a fitted pose's, written in full).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/skeleton/conventions.h"

namespace mocap::body {

// X = R (Y - centre) + centre + translation.
struct BodyPlacement {
  Mat3 rotation = Mat3::Identity();
  Vec3 translation = Vec3::Zero(), centre = Vec3::Zero();
};

struct ScapeCoefficients {
  std::vector<double> shape;
  std::optional<BodyPlacement> placement;
  std::vector<std::string> pose_joints;  // empty: no pose
  std::vector<Quat> pose_rotations;      // local, one per pose joint
};

ParseResult<ScapeCoefficients> ParseScapeCoefficients(std::string_view text, std::string_view file_name);

struct VertexPairs {
  std::vector<std::array<uint32_t, 2>> pairs;
  std::vector<SourceLocation> where;  // of each pair: its line (.cons) or JSON pointer
};

// .cons when `file_name` ends so (any case), else JSON.
ParseResult<VertexPairs> ParseVertexPairs(std::string_view text, std::string_view file_name);

struct SynthManifestPose {
  std::string file;
  std::vector<Quat> rotations;  // empty when the entry has none
  size_t index = 0;             // in /poses
};

struct SynthManifest {
  std::optional<std::string> makehuman;
  std::vector<std::string> joints;
  std::vector<SynthManifestPose> poses;
};

ParseResult<SynthManifest> ParseSynthManifest(std::string_view text, std::string_view file_name);

}  // namespace mocap::body
