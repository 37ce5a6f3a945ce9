// SPDX-License-Identifier: MIT
// Acclaim ASF (skeleton) and AMC (motion): documents that mirror the files, and the one
// canonical conversion into Skeleton + Clip.
//
// Reading (ParseAsf / ParseAmc): keywords, dof names and unit words are case-insensitive; any
// amount of spaces or tabs separates tokens; LF, CRLF and CR line endings are accepted; a UTF-8
// BOM is skipped; lines starting with '#' are comments. Numbers are parsed locale-independently.
// Every diagnostic carries file:line:column and a stable ASFxxx / AMCxxx code.
//
// Conventions interpreted by ToCanonical (and only there), matching the AMCParser/amc2bvh
// readers the oracles were made with:
//  - A token list is in APPLICATION order: `dof rx ry rz` means M = Rz * Ry * Rx, `axis a b c
//    XYZ` means C = Rz(c) * Ry(b) * Rx(a). Angles are in the ASF `:units angle` (default deg);
//    AMC values in the AMC's `:DEGREES` / `:RADIANS` (default: the ASF's unit).
//  - A bone's world rotation is R(b) = R(parent) * C * M * C^-1 (missing rotation dofs are 0).
//    Its end is end(parent) + R(b) * (direction * length) (direction used as written, not
//    normalised). Translation dofs `tx ty tz` move the bone's start by R(parent) * C * t; the
//    `l` dof adds to the length.
//  - The root: world translation = (TX, TY, TZ) from the AMC, or `position` for a translation
//    channel absent from `order`; rotation C * M * C^-1 with C from `orientation` in the `axis`
//    order and M from the rotation channels of `order` in the order listed.
//  - Skeleton: joint 0 is `root`; then one joint per bone, ASF order kept where it already lists
//    parents first. A joint sits at the START of its bone (its parent's end; the root's children
//    start at the root) and has an identity rest rotation: its local translation is the parent
//    bone's direction * length, its local rotation C * M * C^-1. The tip of each leaf bone is an
//    EndSite named after the bone. Lengths stay in file units: `:units length` is recorded,
//    never applied (Skeleton::unit stays kUnknown).
//  - AMC has no timing: the caller gives the frame rate (LoadOptions::fps, default 120 for CMU).
//  - A bone missing from an AMC frame keeps the previous frame's values (zeros in the first
//    frame) with a warning (AMC306).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "mocap/formats/motion_file.h"
#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/euler.h"

namespace mocap::formats {

// Degrees of freedom as ASF names them; the root's `order` uses kTx..kRz.
enum class AsfDof : uint8_t { kTx, kTy, kTz, kRx, kRy, kRz, kL };
const char* AsfDofName(AsfDof dof);          // "tx", ..., "rz", "l" (root order: upper case on write)
std::optional<AsfDof> ParseAsfDof(std::string_view name);  // case-insensitive
inline bool IsRotationDof(AsfDof d) { return d == AsfDof::kRx || d == AsfDof::kRy || d == AsfDof::kRz; }
inline bool IsTranslationDof(AsfDof d) { return d == AsfDof::kTx || d == AsfDof::kTy || d == AsfDof::kTz; }
inline int DofAxis(AsfDof d) { return static_cast<int>(d) % 3; }  // 0 = x, 1 = y, 2 = z (not for kL)

enum class AngleUnit : uint8_t { kDegrees, kRadians };

struct AsfLimit {
  double min = 0.0;  // may be -inf
  double max = 0.0;  // may be +inf
};

struct AsfBone {
  std::optional<int64_t> id;
  std::string name;
  std::array<double, 3> direction{};   // as written (global rest frame)
  double length = 0.0;                 // file units
  std::array<double, 3> axis{};        // angles in the ASF angle unit
  EulerOrder axis_order = EulerOrder::kXYZ;
  std::vector<AsfDof> dofs;            // as written (application order for rotations)
  std::vector<AsfLimit> limits;        // as written; normally one per dof (angle unit / length)
  std::optional<double> bodymass;
  std::optional<double> cofmass;
  int32_t parent = -1;                 // index into AsfDocument::bones, -1 = the root
  SourceLocation where;                // the `begin` line
};

struct AsfRoot {
  std::vector<AsfDof> order = {AsfDof::kTx, AsfDof::kTy, AsfDof::kTz,
                               AsfDof::kRx, AsfDof::kRy, AsfDof::kRz};  // AMC value order
  EulerOrder axis = EulerOrder::kXYZ;  // order of `orientation`
  std::array<double, 3> position{};    // file units
  std::array<double, 3> orientation{}; // ASF angle unit
  SourceLocation where;
};

struct AsfUnits {
  std::optional<double> mass;
  std::optional<double> length;        // recorded, never applied
  std::optional<AngleUnit> angle;      // absent: degrees
  std::vector<std::pair<std::string, std::string>> other;  // unknown lines: key, rest as written
  AngleUnit angle_unit() const { return angle.value_or(AngleUnit::kDegrees); }
};

struct AsfHierarchyLine {
  std::string parent;
  std::vector<std::string> children;
  SourceLocation where;
};

struct AsfDocument {
  std::vector<std::string> comments;   // '#' lines before the first section, as written
  std::string version;                 // ":version" text ("1.10")
  std::string name;                    // ":name"
  bool has_units = false;
  AsfUnits units;
  std::vector<std::string> documentation;  // lines of ":documentation" as written
  AsfRoot root;
  std::vector<AsfBone> bones;          // :bonedata order
  std::vector<AsfHierarchyLine> hierarchy;  // as written
  // Bone indices with parents before children: :bonedata order, except that a bone listed
  // before its parent follows right after it. ToCanonical's joint j + 1 is bones[canonical_order[j]].
  std::vector<int32_t> canonical_order;

  std::optional<int32_t> FindBone(std::string_view name) const;
};

struct AsfAmcParseOptions {
  bool strict = false;  // warnings become errors
  Limits limits;
  // ParseAmc with kFirst: every frame is parsed and checked, the first alone is stored
  // (AmcDocument::first_frame_only), for callers that need the skeleton, the frame count and
  // frame 0 (`info`, `validate`): the values of a 51 MB AMC are 31 MB of memory. Against a
  // skeleton with bone translations ('t' or 'l' dofs) every frame is stored all the same: one
  // of them may overflow in the canonical clip alone (see ToCanonical), which must then see it.
  ClipFrames frames = ClipFrames::kAll;
  // ParseAmc: told of the text it is through with (text_read(begin, end): byte offsets, windows
  // of a few MiB, in order), which it never reads again, for a caller that gives that memory
  // back (FileBuffer::Release).
  std::function<void(size_t begin, size_t end)> text_read;
};

// Parses an ASF. Policies: a bone missing from :hierarchy is attached to the root (ASF209
// warning); cycles (ASF203), a second parent (ASF214), unknown names (ASF202) and duplicate
// names (ASF204) are errors. No recursion: deep chains are limited by Limits::max_depth.
ParseResult<AsfDocument> ParseAsf(std::string_view text, std::string_view file_name,
                                  const AsfAmcParseOptions& options);

struct AmcDocument {
  struct Track {
    std::string name;        // "root" or an ASF bone name
    uint32_t value_count = 0;
    uint32_t first_value = 0;  // offset in a frame's row
  };
  std::vector<std::string> comments;   // '#' lines before the first frame, as written
  bool fully_specified = false;        // ":FULLY-SPECIFIED" present
  std::optional<AngleUnit> angle_unit; // ":DEGREES" / ":RADIANS"; absent: the ASF's unit
  std::vector<Track> tracks;           // root first, then every ASF bone with dofs (ASF order)
  std::vector<uint32_t> line_order;    // track indices in the order the first frame lists them
  uint32_t values_per_frame = 0;
  std::vector<int64_t> frame_labels;   // as written, one per frame
  std::vector<double> values;          // stored_frames() * values_per_frame, as written
  // Set by ParseAmc with AsfAmcParseOptions::frames = ClipFrames::kFirst (and a skeleton
  // without bone translations): `values` holds the first frame alone, frame_labels every frame.
  bool first_frame_only = false;

  int64_t frame_count() const { return static_cast<int64_t>(frame_labels.size()); }
  int64_t stored_frames() const { return first_frame_only ? std::min<int64_t>(frame_count(), 1) : frame_count(); }
  std::optional<uint32_t> FindTrack(std::string_view name) const;
};

// Parses an AMC against its skeleton (which gives each bone's value count). Frame k is the
// k-th frame block whatever its label; labels that do not count 1, 2, 3, ... are a warning
// (AMC305). Storage never depends on a label's value.
ParseResult<AmcDocument> ParseAmc(std::string_view text, std::string_view file_name, const AsfDocument& skeleton,
                                  const AsfAmcParseOptions& options);

// Bone names on the lines of the first frame (for pairing an AMC with a skeleton).
std::vector<std::string> AmcFirstFrameBoneNames(std::string_view text);

// The one place ASF/AMC conventions become the canonical model. `motion` may be null (the rest
// pose as one frame). `rate` gives the frame time (AMC has none). With ClipFrames::kFirst the
// clip holds frame 0 only (see ClipFrames); the diagnostics are those of the whole conversion.
// Of a first_frame_only document, the stored frame alone is converted, whatever `frames`.
ParseResult<Motion> ToCanonical(const AsfDocument& skeleton, const AmcDocument* motion, const FrameRate& rate,
                                std::string_view file_name = {}, ClipFrames frames = ClipFrames::kAll);
// The same, consuming `motion`'s values: their memory is given back range by range as they are
// converted, so that a long motion's values and its clip are not both held whole (31 MB and
// 105 MB for a 51 MB AMC). On return `motion.values` is empty; its tracks, labels and frame
// count are kept.
ParseResult<Motion> ToCanonical(const AsfDocument& skeleton, AmcDocument&& motion, const FrameRate& rate,
                                std::string_view file_name = {}, ClipFrames frames = ClipFrames::kAll);

// Per joint of ToCanonical's skeleton, BVH channel names ("Xposition", "Zrotation", ...) that
// express the joint's dofs exactly: the rotation dofs reversed (BVH lists the outermost
// rotation first: `rx ry rz` -> Zrotation Yrotation Xrotation) when the bone's axis is zero,
// all three rotations when it is not (C * M * C^-1 is then a general rotation), three position
// channels when the joint's translation is animated.
std::vector<std::vector<std::string>> BvhChannelsForCanonical(const AsfDocument& skeleton);

struct AsfAmcDocuments {
  AsfDocument asf;
  AmcDocument amc;
};

struct AsfFromCanonicalOptions {
  // The source ASF to reproduce (axes, dofs, limits, units, ids); used when its canonical
  // skeleton has the same joints and parents as the motion. May be null.
  const AsfDocument* layout = nullptr;
  // Angle unit of the AMC written with a layout (absent: the layout's ASF unit).
  std::optional<AngleUnit> amc_angle_unit;
  // With a layout: write principal Euler solutions (as some exporters do) instead of values
  // continuous along the clip (as CMU's do). See AmcAnglesArePrincipal.
  bool principal_angles = false;
  // Per joint channel names of the source (SourceInfo::channels, BVH names): without a layout
  // they choose each joint's rotation dof order. May be null.
  const std::vector<std::vector<std::string>>* channels = nullptr;
};

// Builds an ASF + AMC from a canonical motion. Without a layout: bones point along each joint's
// offset to its first child (or end site), `axis 0 0 0 XYZ`, `dof rx ry rz` (or the source's
// rotation order) for joints that rotate, `tx ty tz` for animated non-root translations, the
// root `order TX TY TZ RX RY RZ`; a child that does not start at its parent's first child gets
// a dofless bone `<child>_offset`; a canonical root not named `root` becomes a dofless bone of
// that name under the ASF root. Angles are written in degrees, continuous along the clip
// (each frame's triple nearest to the previous one). With a layout, in the layout's angle unit,
// continuous as well unless `principal_angles` asks for the principal Euler solution. Values are rounded to 1e-10 (degrees,
// lengths) or 1e-12 (radians): this removes the ~1e-14 float64 noise of the quaternion round
// trip, so ASF/AMC -> ASF/AMC re-writes the source's numbers and writing is idempotent. What the
// dofs cannot express is reported as kLossy.
AsfAmcDocuments FromCanonical(const Motion& motion, const AsfFromCanonicalOptions& options, Diagnostics& diagnostics);

// True when every rotation value triple of `motion` (its stored frames) is a principal Euler solution (the middle
// angle within +-90 degrees, the others within +-180; 1- and 2-dof bones within +-180).
bool AmcAnglesArePrincipal(const AsfDocument& skeleton, const AmcDocument& motion);

// Writers: numbers in the shortest form that re-parses to the same double ("inf"/"-inf" for
// unbounded limits), locale-independent; identical documents give identical bytes.
std::string WriteAsf(const AsfDocument& document);
std::string WriteAmc(const AmcDocument& document);  // its stored frames

// SourceInfo::format_source of an ASF/AMC source: the ASF as read, so that the ASF/AMC writer
// keeps its axes, dofs, limits and units, and whether every angle triple of the source is a
// principal Euler solution (the AMC writer then writes principal values; else values continuous
// along the clip).
struct AcclaimSource : FormatSource {
  std::string asf_text;
  bool euler_principal = false;
};

// The .asf/.amc (an AMC with its ASF) entry points behind LoadMotion / SaveMotion (mocap/formats/motion_io.h).
ParseResult<LoadedMotion> LoadAsfAmcFile(const std::string& path, const LoadOptions& options);
Diagnostics SaveAsfAmcFile(const std::string& path, const Motion& motion, const SaveOptions& options);

}  // namespace mocap::formats
