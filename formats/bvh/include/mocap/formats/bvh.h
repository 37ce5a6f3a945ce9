// SPDX-License-Identifier: MIT
// BVH (Biovision hierarchy): a document that mirrors the file, and the one canonical
// conversion into Skeleton + Clip.
//
// Conventions interpreted by ToCanonical (and only there):
//  - rotation channels compose in the order listed: "Zrotation Xrotation Yrotation" ->
//    R = Rz * Rx * Ry (degrees, column vectors);
//  - a joint's local transform is T(t) * R, where t is its OFFSET, or, when the joint has
//    position channels, the channel values (they REPLACE the offset, Blender/MotionBuilder
//    convention; a position axis without a channel counts as 0, as in Blender);
//  - End Sites become Skeleton::end_sites.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/formats/motion_file.h"
#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/euler.h"

namespace mocap::formats {

enum class BvhChannel : uint8_t { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };
const char* BvhChannelName(BvhChannel channel);
// "Xrotation" etc., case-insensitive; nullopt for anything else.
std::optional<BvhChannel> BvhChannelFromName(std::string_view name);
inline bool IsPositionChannel(BvhChannel channel) { return static_cast<int>(channel) < 3; }
// Axis (0 = x, 1 = y, 2 = z) of a channel.
inline int ChannelAxis(BvhChannel channel) { return static_cast<int>(channel) % 3; }

struct BvhDocument {
  struct EndSite {
    std::array<double, 3> offset{};
    SourceLocation where;
  };
  struct Joint {
    std::string name;
    int32_t parent = -1;                  // index into joints, -1 for a ROOT
    bool is_root_keyword = false;         // written as ROOT (else JOINT)
    std::array<double, 3> offset{};
    std::vector<BvhChannel> channels;     // as written
    uint32_t first_channel = 0;           // index of this joint's first value in a motion row
    std::vector<EndSite> end_sites;       // usually 0 or 1
    SourceLocation where;
  };
  std::vector<Joint> joints;              // file order; parents precede children
  uint32_t channel_count = 0;             // values per motion row
  int64_t declared_frames = 0;            // "Frames:" as written
  int64_t frame_count = 0;                // motion rows kept (see ParseBvh)
  double frame_time_s = 0.0;              // "Frame Time:" value
  std::string frame_time_text;            // as written, for lossless writing
  std::vector<double> motion;             // stored_rows() * channel_count, row-major
  // Set by ParseBvh with BvhParseOptions::rows = ClipFrames::kFirst: `motion` holds the first row
  // alone (frame_count still counts every row), and per channel the first frame whose value's
  // magnitude exceeds kBvhHugeValue (-1: none) with that value, for the checks the canonical
  // mapping makes of every frame.
  bool first_row_only = false;
  std::vector<int64_t> first_huge_frame;
  std::vector<double> first_huge_value;
  int64_t stored_rows() const { return first_row_only ? std::min<int64_t>(frame_count, 1) : frame_count; }
};

// The magnitude beyond which a rotation in degrees loses all precision in sin/cos (a warning).
inline constexpr double kBvhHugeValue = 1e6;

struct BvhParseOptions {
  bool strict = false;  // warnings become errors
  Limits limits;
  // kFirst: every row is parsed and checked, the first alone is stored (BvhDocument::
  // first_row_only), for callers that need the hierarchy, the timing and frame 0 (`info`,
  // `validate`): the rows of a 56 MB file are 55 MB of memory.
  ClipFrames rows = ClipFrames::kAll;
  // The motion rows of a file past 256 KiB are read on this many workers (0: every core), each
  // a share of the lines; the document (values, diagnostics, locations) does not depend on it.
  int threads = 0;
  // Told of the text read so far (text_read(begin, end): byte offsets, windows of a few MiB, in
  // order within each reader of the text), for a caller that gives that memory back
  // (FileBuffer::Release). Before the parser reads told text again (a diagnostic's line, the
  // rows after a bad one), it asks for it with text_needed(begin, end) (FileBuffer::Restore),
  // and reports an I/O error where that returns false.
  std::function<void(size_t begin, size_t end)> text_read;
  std::function<bool(size_t begin, size_t end)> text_needed;
  // Where the caller knows it (FileBuffer::first_nul): the offset of the text's first NUL byte,
  // the text's size when it has none. The parser then does not scan the text for one.
  std::optional<size_t> text_first_nul;
  // The text before this offset is in memory and the rest not yet (a FileBuffer of
  // ReadLazyFileBuffer: FileBuffer::loaded). The parser then asks for each part with text_needed
  // before it reads it, the motion rows a window at a time on each worker, and tells each window
  // read (text_read). Where a parse so cannot go on as a parse of the whole text would (a header
  // reaching past this offset, NUL bytes, any error), it asks for all of the text and parses it
  // again from the start: the document and diagnostics never depend on it. Needs text_needed.
  size_t text_loaded_end = SIZE_MAX;
};

// Parses BVH text. Lenient by default: recoverable problems are warnings with locations.
// Frame count: every complete motion row present is kept (as Blender does); a `Frames:` value
// that disagrees is a warning (error with strict).
ParseResult<BvhDocument> ParseBvh(std::string_view text, std::string_view file_name, const BvhParseOptions& options);

// The one place BVH conventions become the canonical model. With ClipFrames::kFirst the clip
// holds frame 0 only (see ClipFrames); the diagnostics are those of the whole conversion. The
// frames are converted on `threads` workers (0: every core); the result does not depend on it.
ParseResult<Motion> ToCanonical(const BvhDocument& document, std::string_view file_name = {},
                                ClipFrames frames = ClipFrames::kAll, int threads = 0);
// The same, consuming the document's motion rows: their memory is given back range by range as
// they are converted, so that a large file's rows and clip are not both held whole. Afterwards
// `document.motion` is empty; its hierarchy, timing and frame_count are kept.
ParseResult<Motion> ToCanonical(BvhDocument&& document, std::string_view file_name = {},
                                ClipFrames frames = ClipFrames::kAll, int threads = 0);

struct BvhFromCanonicalOptions {
  // Per-joint channel layout to reproduce (e.g. the source document); may be null.
  const BvhDocument* layout = nullptr;
  std::optional<EulerOrder> rotation_order;  // every joint in this order
  bool rotation_order_auto = false;          // per joint, farthest from gimbal lock over the clip
};

// Builds a document from a canonical motion with Euler continuity (each frame's triple is the
// equivalent solution closest to the previous frame). Lossy notes (e.g. reconstruction error)
// go to `diagnostics`.
BvhDocument FromCanonical(const Motion& motion, const BvhFromCanonicalOptions& options, Diagnostics& diagnostics);

// Writes a document. Numbers use the shortest representation that re-parses to the same
// double (locale-independent); the output is byte-identical for identical documents.
std::string WriteBvh(const BvhDocument& document);

// Keeps motion rows [first, last) (clamped to the rows present); frame_count and
// declared_frames become the number kept. Values are untouched (value-exact BVH -> BVH).
void KeepFrames(BvhDocument& document, int64_t first, int64_t last);

// The .bvh entry points behind LoadMotion / SaveMotion (mocap/formats/motion_io.h).
ParseResult<LoadedMotion> LoadBvhFile(const std::string& path, const LoadOptions& options);
Diagnostics SaveBvhFile(const std::string& path, const Motion& motion, const SaveOptions& options);

struct BvhConvertOptions {
  LoadOptions load;                          // limits and strict of the input (strict: see ConvertBvhFile)
  std::optional<EulerOrder> rotation_order;  // every joint in this order; neither: each joint's own
  bool rotation_order_auto = false;          // per joint, farthest from gimbal lock over the clip
  // Picks the motion rows [first, last) to keep from the `frame_count` rows read; returning false
  // stops the conversion (the callback keeps the reason). Empty: every row.
  std::function<bool(int64_t frame_count, int64_t& first, int64_t& last)> frames;
};

// Value-exact BVH -> BVH without a change of timing: reads `in_path`, keeps the rows `frames`
// picks, validates the document through ToCanonical and writes `out_path`. With the orders kept
// the document itself is written, so every value is carried over exactly; otherwise each joint's
// rotations are re-solved in the asked order (FromCanonical with the document as layout). With
// load.strict a lossy result fails (PromoteWarningsIfLossy). Nothing is written when there are
// errors. The value is the text written; empty when nothing was written.
ParseResult<std::string> ConvertBvhFile(const std::string& in_path, const std::string& out_path,
                                        const BvhConvertOptions& options);

}  // namespace mocap::formats
