// SPDX-License-Identifier: MIT
// For writers of formats with fixed coordinates (glTF: metres, +Y up, +Z forward; Collada as
// written through Assimp): the rig re-expressed in them, exactly (mocap/skeleton/
// coordinate_system.h), with notes saying what was scaled and turned. A motion whose unit is
// unknown keeps its values, taken as the format's unit, with a kUnits warning naming the
// assumption (--strict refuses it through PromoteWarningsIfLossy).
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/skeleton/clip.h"
#include "mocap/skin/skinned_mesh.h"

namespace mocap::formats {

struct RigInCoordinates {
  Skeleton skeleton;
  std::vector<Clip> clips;
  std::vector<skin::SkinnedMesh> meshes;
};

// The kUnits warning for a motion of unknown unit written to a format of unit `to`; false
// (no warning) when the unit is known.
bool WarnUnknownUnit(const CoordinateSystem& from, const CoordinateSystem& to, const char* format,
                     const std::string& file, Diagnostics& diagnostics);

// nullopt when nothing changes (use the inputs as they are); `format` names the output in
// messages ("glTF").
std::optional<RigInCoordinates> ToWriterCoordinates(const Skeleton& skeleton, std::span<const Clip> clips,
                                                    std::span<const skin::SkinnedMesh> meshes,
                                                    const CoordinateSystem& to, const char* format,
                                                    const std::string& file, Diagnostics& diagnostics);

// The same for a writer free to change the motion: `skeleton` and `clips` are converted in
// place, with the same notes and values, instead of into a copy (which held a second clip at the
// peak: 105 MB for a 60 000-frame, 31-joint clip). False when nothing changes.
bool ToWriterCoordinatesInPlace(Skeleton& skeleton, std::span<Clip> clips, const CoordinateSystem& to,
                                const char* format, const std::string& file, Diagnostics& diagnostics);

}  // namespace mocap::formats
