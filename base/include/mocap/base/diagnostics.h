// SPDX-License-Identifier: MIT
// Diagnostics of every library of the suite: a stable code, a severity and a location.
// Printed in compiler format: "walk.bvh:212:17: error[BVH005]: message".
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace mocap {

struct SourceLocation {
  std::string file;            // file name as given by the caller
  uint32_t line = 0;           // 1-based; 0 = not a text position
  uint32_t column = 0;         // 1-based, in bytes
  uint64_t byte_offset = 0;    // set for binary input (and text, when known)
  bool has_byte_offset = false;
  std::string json_pointer;    // glTF: "/animations/0/channels/3/sampler", else empty

  // The whole file as the location (I/O errors, file-level problems).
  static SourceLocation File(std::string_view file_name) {
    SourceLocation where;
    where.file = std::string(file_name);
    return where;
  }
  // A position in a text file: 1-based line and column (in bytes).
  static SourceLocation Text(std::string_view file_name, uint32_t line, uint32_t column) {
    SourceLocation where = File(file_name);
    where.line = line;
    where.column = column;
    return where;
  }
  // A byte offset in a file (binary input, or text when the offset is known too).
  static SourceLocation Byte(std::string_view file_name, uint64_t offset) {
    SourceLocation where = File(file_name);
    where.byte_offset = offset;
    where.has_byte_offset = true;
    return where;
  }
  // A member of a JSON file, by its JSON pointer (RFC 6901, already escaped).
  static SourceLocation Json(std::string_view file_name, std::string pointer) {
    SourceLocation where = File(file_name);
    where.json_pointer = std::move(pointer);
    return where;
  }
};

// `pointer` + "/" + `token` with the token escaped as RFC 6901 asks ("~" -> "~0", "/" -> "~1"), so
// that a member named "a/b" is located at ".../a~1b", not at two levels.
std::string JsonPointerAppend(std::string_view pointer, std::string_view token);

enum class Severity : uint8_t { kNote, kWarning, kError };

// Stable codes: the numbers appear in messages ("BVH005") and tests; never renumber.
// Each format owns a prefix and a range: GEN 1-99, BVH 100-199, ASF 200-299, AMC 300-399,
// GLTF 400-499, ASSIMP 500-599, CACHE 600-699, SKIN 700-799, RETARGET 800-899, MH 900-999,
// BODY 1000-1099.
enum class DiagCode : uint16_t {
  // generic
  kIo = 1,                 // GEN001 file cannot be read or written
  kLimitExceeded = 2,      // GEN002 a configured limit was hit
  kUnsupported = 3,        // GEN003 feature or format not supported
  kLossy = 4,              // GEN004 conversion approximated or dropped something
  kInvalidArgument = 5,    // GEN005 a caller option is invalid
  kInvalidModel = 6,       // GEN006 the canonical skeleton/clip fails Skeleton/Clip::Validate
  kUnits = 7,              // GEN007 a unit or axis system was assumed, inferred, overridden or changed
  kBatchJob = 8,           // GEN008 a batch job file (mocap batch): a member, a task, a pattern
  // BVH
  kBvhUnexpectedToken = 101,
  kBvhUnexpectedEof = 102,
  kBvhBadNumber = 103,
  kBvhBadInteger = 104,
  kBvhChannelCount = 105,       // wrong number of values on a motion line
  kBvhFrameCountMismatch = 106, // Frames: disagrees with the motion lines present
  kBvhDuplicateName = 107,
  kBvhBadChannel = 108,         // unknown or duplicate channel name
  kBvhBadChannelCount = 109,    // CHANNELS n out of range
  kBvhBadFrameTime = 110,
  kBvhNonFinite = 111,
  kBvhTrailingData = 112,
  kBvhMissingEndSite = 113,
  kBvhDepthLimit = 114,
  kBvhEmptyName = 115,
  kBvhBadEncoding = 116,        // BOM, UTF-16, NUL bytes
  kBvhMissingOffset = 117,
  kBvhDuplicateSection = 118,   // two CHANNELS / OFFSET in one joint
  kBvhNoRoot = 119,
  kBvhMissingMotion = 120,
  kBvhPartialPosition = 121,    // only some position channels on a joint
  kBvhExtremeValue = 122,
  kBvhSuspiciousName = 123,    // spaces, control characters or invalid UTF-8 in a joint name
  kBvhComment = 124,           // a comment line (not part of BVH) was skipped
  // ASF
  kAsfSyntax = 201,
  kAsfUnknownBone = 202,
  kAsfHierarchyCycle = 203,
  kAsfDuplicateBone = 204,
  kAsfBadDof = 205,
  kAsfBadNumber = 206,
  kAsfBadAxis = 207,
  kAsfMissingSection = 208,
  kAsfOrphanBone = 209,
  kAsfBadUnits = 210,
  kAsfBadLimits = 211,
  kAsfBadDirection = 212,
  kAsfUnknownKeyword = 213,
  kAsfMultipleParents = 214,    // a bone listed as the child of two parents
  // AMC
  kAmcSyntax = 301,
  kAmcUnknownBone = 302,
  kAmcValueCount = 303,
  kAmcBadNumber = 304,
  kAmcFrameNumber = 305,
  kAmcMissingBone = 306,
  kAmcAngleUnits = 307,
  kAmcEmpty = 308,
  kAmcDuplicateBone = 309,      // a bone listed twice in one frame
  kAmcPairing = 310,            // choosing the ASF for an AMC (note on success, error when none fits)
  // glTF
  kGltfJson = 401,
  kGltfGlb = 402,
  kGltfAccessor = 403,
  kGltfNodeGraph = 404,
  kGltfSkin = 405,
  kGltfAnimation = 406,
  kGltfUri = 407,
  kGltfMesh = 408,
  kGltfUnsupported = 409,
  kGltfLimit = 410,
  kGltfValidation = 411,
  // Assimp
  kAssimpImport = 501,
  kAssimpExport = 502,
  // caches
  kCacheFormat = 601,
  // skin
  kSkinWeights = 701,
  kSkinBinding = 702,
  // retarget
  kRetargetMapping = 801,
  // MakeHuman body files (.mhskel; the .mhw weights report kSkinWeights, base.obj kCacheFormat)
  kMakeHumanSkeleton = 901,     // a bone, joint or hierarchy problem in a .mhskel
  kMakeHumanTarget = 902,       // a line of a .target (morph offsets) that cannot be used
  // body models (.scape files and in-memory SCAPE models, cameras and silhouettes of body views)
  kBodyModelFormat = 1001,      // the container: magic, header, JSON members, counts, array layout
  kBodyModelVersion = 1002,     // a format version this build does not read
  kBodyModelData = 1003,        // the model's contents: a non-finite value, an index out of range, sizes
  kBodyMesh = 1004,             // a mesh registration or transfer cannot use (degenerate, non-manifold, topology)
  kBodyCamera = 1005,           // a camera file (silhouette views): a member, a degenerate P, an image size
  kBodyImage = 1006,            // a silhouette image: not a PNG, undecodable, too large, the wrong size
  kBodyCoefficients = 1007,     // a shape-coefficients file (COEFFS.json): shape, placement, pose
  kBodyManifest = 1008,         // the manifest of scape synth: joints, poses, their rotations
};

// "BVH005"-style tag for a code.
std::string CodeTag(DiagCode code);

struct Diagnostic {
  Severity severity = Severity::kError;
  DiagCode code = DiagCode::kIo;
  SourceLocation where;
  std::string message;  // lower case, no trailing period, names the element
  uint32_t count = 1;   // identical warnings are merged

  // "file:line:col: error[BVH105]: message (x3)"
  std::string Format() const;
};

class Diagnostics {
 public:
  explicit Diagnostics(uint32_t max_items = 100) : max_items_(max_items) {}
  // Merges a warning/note identical in (code, message) to an earlier one; stops storing after
  // max_items (but keeps counting errors).
  void Report(Diagnostic d);
  void Error(DiagCode code, SourceLocation where, std::string message);
  void Warning(DiagCode code, SourceLocation where, std::string message);
  void Note(DiagCode code, SourceLocation where, std::string message);
  // Appends all of `other`.
  void Append(const Diagnostics& other);
  // Turns every warning into an error (--strict).
  void PromoteWarnings();
  // When any warning is a kLossy one (or kUnits: an assumed unit), turns every warning into an
  // error (--strict on a conversion: a lossy result fails, a lossless one with unrelated
  // warnings does not).
  void PromoteWarningsIfLossy();

  bool HasErrors() const { return error_count_ > 0; }
  uint32_t error_count() const { return error_count_; }
  uint32_t warning_count() const { return warning_count_; }
  std::span<const Diagnostic> items() const { return items_; }
  bool empty() const { return items_.empty(); }
  std::string FormatAll() const;  // one line per item

 private:
  std::vector<Diagnostic> items_;
  uint32_t max_items_;
  uint32_t error_count_ = 0;
  uint32_t warning_count_ = 0;
};

template <class T>
struct ParseResult {
  std::optional<T> value;   // empty iff diagnostics.HasErrors()
  Diagnostics diagnostics;  // warnings may be present on success
  bool ok() const { return value.has_value() && !diagnostics.HasErrors(); }
};

}  // namespace mocap
