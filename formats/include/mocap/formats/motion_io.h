// SPDX-License-Identifier: MIT
// Format-independent loading and saving of motions, dispatched on the file extension.
// This is what the `mocap` CLI uses; each format also has its own document-level API
// (bvh.h, asf_amc.h, gltf.h, ...).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mocap/formats/diagnostics.h"
#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/euler.h"
#include "mocap/skeleton/frame_rate.h"

namespace mocap::formats {

enum class FileFormat : uint8_t { kUnknown, kBvh, kAsf, kAmc, kGltf, kGlb, kFbx, kCollada, kAssimpOther };
FileFormat FormatFromPath(const std::string& path);
const char* FormatName(FileFormat format);
// The file name's extension in lower case, with its dot (".bvh"); empty when there is none.
std::string LowerExtension(const std::string& path);

// Resource limits shared by all readers; each breach is DiagCode::kLimitExceeded.
struct Limits {
  uint32_t max_joints = 10'000;
  uint32_t max_depth = 256;
  uint64_t max_frames = 10'000'000;
  uint64_t max_values = 1ull << 28;  // frames x channels
  uint64_t max_bytes = 2ull << 30;
  uint32_t max_token_bytes = 64 * 1024;
};

struct LoadOptions {
  bool strict = false;                 // warnings become errors
  Limits limits;
  std::string skeleton_path;           // ASF for an AMC (empty: auto-pair in the AMC's folder)
  std::optional<FrameRate> fps;        // AMC timing (default 120, CMU)
  std::string animation;               // glTF/Assimp: index or name (empty: first)
  std::optional<FrameRate> sample_rate;  // glTF: sampling rate for keyed animations (default 30 or key rate)
};

// What the source file said, for `mocap info` and loss reports.
struct SourceInfo {
  FileFormat format = FileFormat::kUnknown;
  std::vector<std::vector<std::string>> channels;  // per joint, channel/dof names as written
  std::string frame_time_text;                     // as written, when the file has one
  int64_t declared_frames = -1;                    // "Frames:" etc., -1 if none
  std::string units;                               // declared units, human-readable; empty if unknown
  std::vector<std::string> animations;             // glTF: names of all animations in the file
  std::string asf_text;                            // ASF/AMC: the ASF as read, so the ASF/AMC writer can
                                                   // keep its axes, dofs, limits and units
  bool euler_principal = false;                    // ASF/AMC: every angle triple of the source is a principal
                                                   // Euler solution (the AMC writer then writes principal
                                                   // values; else values continuous along the clip)
};

struct LoadedMotion {
  Motion motion;
  SourceInfo source;
};

ParseResult<LoadedMotion> LoadMotion(const std::string& path, const LoadOptions& options);

struct SaveOptions {
  bool strict = false;                        // anything lossy becomes an error
  // Euler order for BVH/AMC output: empty = keep the source's per-joint orders where known
  // (else the format default), a value = every joint in that order.
  std::optional<EulerOrder> rotation_order;
  bool rotation_order_auto = false;           // per joint, the order farthest from gimbal lock
  std::string skeleton_out_path;              // ASF written next to an AMC (empty: same stem)
  const SourceInfo* source = nullptr;         // optional: lets writers keep source layout/text
  std::string source_path;                    // provenance (glTF asset.extras): the input file
  std::string options_text;                   // provenance: the options that produced the output
};

// Writes `motion`; warnings of kind kLossy say what could not be carried over.
Diagnostics SaveMotion(const std::string& path, const Motion& motion, const SaveOptions& options);

// Reads a whole file into memory; a diagnostic (kIo/kLimitExceeded) on failure.
std::optional<std::string> ReadFileBytes(const std::string& path, uint64_t max_bytes, Diagnostics& diagnostics);
bool WriteFileBytes(const std::string& path, std::string_view bytes, Diagnostics& diagnostics);

}  // namespace mocap::formats
