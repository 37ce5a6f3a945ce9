// SPDX-License-Identifier: MIT
#include "mocap/formats/writer_coordinates.h"

#include "mocap/base/number_text.h"

namespace mocap::formats {

bool WarnUnknownUnit(const CoordinateSystem& from, const CoordinateSystem& to, const char* format,
                     const std::string& file, Diagnostics& diagnostics) {
  if (from.unit_known()) return false;
  diagnostics.Warning(DiagCode::kUnits, SourceLocation::File(file),
                      "the motion's unit is unknown (its file declares none): its values are written to " +
                          std::string(format) + " as " + UnitName(to.meters_per_unit) +
                          "; give the input's unit (--units cm, --units auto, ...)");
  return true;
}

namespace {

// The change from `from` to `to`, with the notes (and unknown-unit warning) that say what it does.
CoordinateChange NoteChange(const CoordinateSystem& from, const CoordinateSystem& to, const char* format,
                            const std::string& file, Diagnostics& diagnostics) {
  const SourceLocation where = SourceLocation::File(file);
  WarnUnknownUnit(from, to, format, file, diagnostics);
  const CoordinateChange change = ChangeBetween(from, to);
  if (change.is_identity()) return change;
  if (change.scale != 1.0) {
    diagnostics.Note(DiagCode::kUnits, where,
                     "lengths converted from " + UnitName(from.meters_per_unit) + " to " + UnitName(to.meters_per_unit) +
                         " for " + format + " (x" + ShortestText(change.scale) + ")");
  }
  if (!(from.axes == to.axes)) {
    diagnostics.Note(DiagCode::kUnits, where,
                     "axes converted from " + AxisSystemName(from.axes) + " to " + format + "'s " +
                         AxisSystemName(to.axes) + (change.mirrors() ? " (a mirror: triangle windings reversed)" : ""));
  }
  return change;
}

}  // namespace

std::optional<RigInCoordinates> ToWriterCoordinates(const Skeleton& skeleton, std::span<const Clip> clips,
                                                    std::span<const skin::SkinnedMesh> meshes,
                                                    const CoordinateSystem& to, const char* format,
                                                    const std::string& file, Diagnostics& diagnostics) {
  const CoordinateChange change = NoteChange(skeleton.coords, to, format, file, diagnostics);
  if (change.is_identity()) return std::nullopt;
  RigInCoordinates out{skeleton, std::vector<Clip>(clips.begin(), clips.end()),
                       std::vector<skin::SkinnedMesh>(meshes.begin(), meshes.end())};
  ChangeCoordinates(out.skeleton, out.clips, to);
  for (skin::SkinnedMesh& m : out.meshes) skin::ChangeCoordinates(m, change);
  return out;
}

bool ToWriterCoordinatesInPlace(Skeleton& skeleton, std::span<Clip> clips, const CoordinateSystem& to,
                                const char* format, const std::string& file, Diagnostics& diagnostics) {
  if (NoteChange(skeleton.coords, to, format, file, diagnostics).is_identity()) return false;
  ChangeCoordinates(skeleton, clips, to);
  return true;
}

}  // namespace mocap::formats
