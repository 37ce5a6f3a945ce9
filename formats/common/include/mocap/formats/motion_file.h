// SPDX-License-Identifier: MIT
// The format-neutral vocabulary of motion files: which format a path names, the options every
// reader and writer takes, and what a reader says about its source. Each format library
// (bvh, acclaim, gltf, assimp) implements Load<Format>File / Save<Format>File over these types;
// mocap/formats/motion_io.h dispatches on the extension.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/base/file_io.h"
#include "mocap/base/limits.h"
#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/euler.h"
#include "mocap/skeleton/frame_rate.h"

namespace mocap::formats {

enum class FileFormat : uint8_t { kUnknown, kBvh, kAsf, kAmc, kGltf, kGlb, kFbx, kCollada, kAssimpOther };
FileFormat FormatFromPath(const std::string& path);
const char* FormatName(FileFormat format);
// Why `format` is read but never written, or null when it is written (a format that cannot be
// written correctly is refused rather than written corrupt). Every format with a writer is
// written today: FBX by mocap::fbx (mocap/formats/fbx.h), not by Assimp's exporter, whose
// 5.2.5 binary FBX no reader accepts.
const char* WhyNotWritten(FileFormat format);
// The file name's extension in lower case, with its dot (".bvh"); empty when there is none.
std::string LowerExtension(const std::string& path);

// Which frames a reader turns into the canonical clip. kFirst is for callers that need the
// skeleton, the timing and at most one pose (`mocap info` and `validate`): the clip then holds
// frame 0 only (none for a file without frames) and SourceInfo::frame_count the file's frames.
// A reader may convert every frame regardless (the BVH and ASF/AMC readers convert less today).
enum class ClipFrames : uint8_t { kAll, kFirst };

// Every field is a concept any format may have; a format ignores what it has not got.
struct LoadOptions {
  bool strict = false;                 // warnings become errors
  Limits limits;
  std::string skeleton_path;           // a companion skeleton file: the ASF of an AMC (empty: auto-pair in
                                       // the AMC's folder)
  std::optional<FrameRate> fps;        // the rate of a file without timing (AMC; default 120, CMU)
  std::string animation;               // which animation (take) of a file with several: index or name
                                       // (empty: the first)
  std::optional<FrameRate> sample_rate;  // the sampling rate of keyed animations (glTF, Assimp; default
                                         // 30 or the key rate)
  bool hash_source = false;            // fill SourceInfo::sha256 from the bytes read (provenance)
  ClipFrames clip_frames = ClipFrames::kAll;
};

// Base of the format-specific part of SourceInfo.
struct FormatSource {
  virtual ~FormatSource() = default;
};

// What the source file said, for `mocap info` and loss reports.
struct SourceInfo {
  FileFormat format = FileFormat::kUnknown;
  std::vector<std::vector<std::string>> channels;  // per joint, channel/dof names as written
  std::string frame_time_text;                     // as written, when the file has one
  int64_t declared_frames = -1;                    // "Frames:" etc., -1 if none
  int64_t frame_count = -1;                        // the file's frames when the clip holds fewer
                                                   // (ClipFrames::kFirst); else -1
  std::string units;                               // declared units, human-readable; empty if unknown
  std::vector<std::string> animations;             // names of all animations (takes) in the file
  std::string sha256;                              // of the source file's bytes as read, when
                                                   // LoadOptions::hash_source; else empty
  // What only a writer of the same format can use (the ASF text, say): each format derives its
  // own type from FormatSource and the others ignore it.
  std::shared_ptr<const FormatSource> format_source;
};

struct LoadedMotion {
  Motion motion;
  SourceInfo source;

  // The frames of the file and their duration: the clip's, or the file's when the clip holds
  // only the first frame (ClipFrames::kFirst).
  int64_t file_frame_count() const { return source.frame_count >= 0 ? source.frame_count : motion.clip.frame_count; }
  double file_duration_s() const {  // as Clip::duration_s()
    const int64_t n = file_frame_count();
    return n > 0 ? static_cast<double>(n - 1) * motion.clip.frame_time_s : 0.0;
  }
};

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
  bool keep_units_node = false;               // glTF: a root node converts the units and axes (see gltf.h)
  bool gltf_skin = true;                      // glTF: the joints also as a skin (GltfWriteOptions::skeleton_skin)
  std::optional<uint32_t> fbx_version;        // FBX: 7400 or 7500 (unset: 7400 unless the file needs 7500)
  bool fbx_ascii = false;                     // FBX: the ASCII form instead of binary
};

// The Euler order that a joint's channel names (SourceInfo::channels, BVH names such as
// "Zrotation", as the BVH and ASF/AMC readers give them) compose in: the rotation channels in
// listed order, R = R(first listed) * ... (so "Zrotation Xrotation Yrotation" is kYXZ); axes
// that are not listed are appended as the BVH writer completes them. nullopt without rotation
// channels.
std::optional<EulerOrder> RotationOrderOfChannels(const std::vector<std::string>& channels);

}  // namespace mocap::formats
