// SPDX-License-Identifier: MIT
// WriteFbx / SaveFbxFile: coordinates, the version, the encoding and the all-or-nothing output.
#include <algorithm>

#include "fbx_node.h"
#include "fbx_scene.h"
#include "mocap/base/atomic_output.h"
#include "mocap/formats/fbx.h"
#include "mocap/formats/writer_coordinates.h"

namespace mocap::formats {

int32_t FbxRotationOrder(EulerOrder order) {
  switch (order) {
    case EulerOrder::kXYZ:
      return 0;
    case EulerOrder::kXZY:
      return 1;
    case EulerOrder::kYZX:
      return 2;
    case EulerOrder::kYXZ:
      return 3;
    case EulerOrder::kZXY:
      return 4;
    case EulerOrder::kZYX:
      return 5;
  }
  return 0;
}

int32_t FbxTimeMode(const FrameRate& rate) {
  struct Mode {
    int64_t num, den;
    int32_t mode;
  };
  // FBX's EMode values for the rates it names (eFrames120 = 1 ... eFrames119_88 = 18); 30000/1001
  // is the full-frame NTSC mode (9), not the drop-frame one.
  static constexpr Mode kModes[] = {
      {120, 1, 1}, {100, 1, 2}, {60, 1, 3},        {50, 1, 4},  {48, 1, 5},  {30, 1, 6},        {30000, 1001, 9},
      {25, 1, 10}, {24, 1, 11}, {24000, 1001, 13}, {96, 1, 15}, {72, 1, 16}, {60000, 1001, 17}, {120000, 1001, 18}};
  if (!rate.is_rational()) return 14;
  for (const Mode& m : kModes) {
    if (rate.num * m.den == m.num * rate.den) return m.mode;
  }
  return 14;  // eCustom: CustomFrameRate gives the rate
}

CoordinateSystem FbxOutputCoordinates(const CoordinateSystem& coords) {
  CoordinateSystem out = coords;
  if (!out.unit_known()) out.meters_per_unit = 0.01;  // FBX's own unit
  out.unit_origin = Origin::kDeclared;
  out.axes.handedness = Handedness::kRight;  // what Blender's reader accepts; a mirror otherwise
  out.axes_origin = Origin::kDeclared;
  return out;
}

namespace {

// The scene's nodes for `skeleton` (already in the output's coordinates).
bool BuildNodes(const Skeleton& skeleton, std::span<const Clip> clips, std::span<const skin::SkinnedMesh> meshes,
                const FbxWriteOptions& options, uint32_t version, const std::string& file, std::vector<fbx::Node>& top,
                Diagnostics& diag) {
  if (const std::string problem = skeleton.Validate(); !problem.empty() || skeleton.joint_count() == 0) {
    diag.Error(DiagCode::kInvalidArgument, SourceLocation::File(file),
               "invalid skeleton: " + (problem.empty() ? std::string("no joints") : problem));
    return false;
  }
  std::vector<EulerOrder> orders = options.rotation_orders;
  if (orders.empty()) orders.assign(static_cast<size_t>(skeleton.joint_count()), EulerOrder::kXYZ);
  fbx::SceneInput input;
  input.skeleton = &skeleton;
  input.clips = clips;
  input.meshes = meshes;
  input.orders = orders;
  input.channels = options.channels;
  input.version = version;
  input.binary = !options.ascii;
  input.creator = options.creator;
  input.file = file;
  return fbx::BuildScene(input, top, diag);
}

void SetHeaderVersion(std::vector<fbx::Node>& top, uint32_t version) {
  for (fbx::Node& child : top.front().children) {
    if (child.name == "FBXVersion") child.properties[0].integer = version;
  }
}

// The binary version to write: the one asked for, or 7400 unless the file needs 64-bit record
// offsets. False (with an error) when 7400 is asked for such a file.
bool ChooseVersion(std::vector<fbx::Node>& top, const FbxWriteOptions& options, const std::string& file,
                   uint32_t& version, Diagnostics& diag) {
  version = options.version.value_or(7400);
  uint64_t size = 0;
  std::string error;
  if (!fbx::BinarySize(top, version, size, error)) {
    diag.Error(DiagCode::kLimitExceeded, SourceLocation::File(file), error);
    return false;
  }
  if (version >= 7500 || fbx::LastRecordEnd(top) <= UINT32_MAX) return true;
  const std::string what = "the FBX file takes " + std::to_string(size) +
                           " bytes, past the 4 GiB that FBX 7400's 32-bit record offsets address";
  if (options.version) {
    diag.Error(DiagCode::kLimitExceeded, SourceLocation::File(file), what + "; write it as 7500 (--fbx-version 7500)");
    return false;
  }
  diag.Note(DiagCode::kLimitExceeded, SourceLocation::File(file), what + ": written as FBX 7500 (64-bit offsets)");
  version = 7500;
  SetHeaderVersion(top, version);
  return fbx::BinarySize(top, version, size, error);
}

// Builds and encodes; `sink` gets the bytes. False after an error.
bool Encode(const Skeleton& skeleton_in, std::span<const Clip> clips_in, std::span<const skin::SkinnedMesh> meshes_in,
            const FbxWriteOptions& options, const std::string& file, const fbx::Sink& sink, Diagnostics& diag) {
  if (options.version && *options.version != 7400 && *options.version != 7500) {
    diag.Error(DiagCode::kInvalidArgument, SourceLocation::File(file),
               "FBX version " + std::to_string(*options.version) + " is not written (7400 or 7500)");
    return false;
  }
  const CoordinateSystem to = FbxOutputCoordinates(skeleton_in.coords);
  const std::optional<RigInCoordinates> converted =
      ToWriterCoordinates(skeleton_in, clips_in, meshes_in, to, "FBX", file, diag);
  Skeleton skeleton = converted ? converted->skeleton : skeleton_in;
  skeleton.coords = to;  // an unknown unit is written as centimetres (WarnUnknownUnit said so)
  const std::span<const Clip> clips = converted ? std::span<const Clip>(converted->clips) : clips_in;
  const std::span<const skin::SkinnedMesh> meshes =
      converted ? std::span<const skin::SkinnedMesh>(converted->meshes) : meshes_in;
  std::vector<fbx::Node> top;
  if (!BuildNodes(skeleton, clips, meshes, options, options.version.value_or(7400), file, top, diag)) return false;
  if (options.ascii) return fbx::EncodeAscii(top, options.version.value_or(7400), sink);
  uint32_t version = 7400;
  if (!ChooseVersion(top, options, file, version, diag)) return false;
  std::string error;
  if (fbx::EncodeBinary(top, version, sink, error)) return true;
  if (!error.empty()) diag.Error(DiagCode::kLimitExceeded, SourceLocation::File(file), error);
  return false;
}

}  // namespace

Diagnostics WriteFbx(const std::string& path, const Skeleton& skeleton, std::span<const Clip> clips,
                     std::span<const skin::SkinnedMesh> skinned_meshes, const FbxWriteOptions& options) {
  Diagnostics diag;
  OutputGroup outputs;
  OutputFile* file = outputs.transaction().Open(path, diag);
  if (!file) return diag;
  const fbx::Sink sink = [&](std::string_view bytes) { return file->Write(bytes, diag); };
  if (!Encode(skeleton, clips, skinned_meshes, options, path, sink, diag)) {
    outputs.transaction().Drop(file);  // nothing of a failed file joins the command's outputs
    return diag;
  }
  outputs.Commit(diag);
  return diag;
}

std::string WriteFbxBytes(const Skeleton& skeleton, std::span<const Clip> clips,
                          std::span<const skin::SkinnedMesh> skinned_meshes, const FbxWriteOptions& options,
                          Diagnostics& diagnostics) {
  std::string out;
  const fbx::Sink sink = [&](std::string_view bytes) {
    out.append(bytes);
    return true;
  };
  if (!Encode(skeleton, clips, skinned_meshes, options, "<memory>", sink, diagnostics)) return {};
  return out;
}

std::vector<EulerOrder> FbxRotationOrders(const Motion& motion, const SaveOptions& options) {
  const int32_t joints = motion.skeleton.joint_count();
  std::vector<EulerOrder> orders(static_cast<size_t>(joints), options.rotation_order.value_or(EulerOrder::kXYZ));
  if (options.rotation_order) return orders;
  const bool have_source = options.source && options.source->channels.size() == static_cast<size_t>(joints);
  for (int32_t j = 0; j < joints; ++j) {
    EulerOrder& order = orders[static_cast<size_t>(j)];
    if (have_source) order = RotationOrderOfChannels(options.source->channels[static_cast<size_t>(j)]).value_or(order);
    if (options.rotation_order_auto) {
      const Clip& clip = motion.clip;
      order = GimbalSafestOrder(
          clip.frame_count, [&](int64_t f) { return clip.rotations[clip.index(f, j)].normalized().toRotationMatrix(); },
          order);
    }
  }
  return orders;
}

std::vector<std::vector<std::string>> FbxChannelNames(const Motion& motion, const SaveOptions& options,
                                                      const std::vector<EulerOrder>& orders) {
  static constexpr const char* kPosition[3] = {"Xposition", "Yposition", "Zposition"};
  static constexpr const char* kRotation[3] = {"Xrotation", "Yrotation", "Zrotation"};
  const size_t joints = static_cast<size_t>(motion.skeleton.joint_count());
  const bool have_source = options.source && options.source->channels.size() == joints;
  std::vector<std::vector<std::string>> out(joints);
  for (size_t j = 0; j < joints && j < orders.size(); ++j) {
    const std::vector<std::string>* source = have_source ? &options.source->channels[j] : nullptr;
    if (source && RotationOrderOfChannels(*source) == orders[j]) {
      out[j] = *source;
      continue;
    }
    bool position = motion.skeleton.parents[j] < 0 ||
                    (j < motion.clip.translation_animated.size() && motion.clip.translation_animated[j]);
    if (source)
      position = std::any_of(source->begin(), source->end(),
                             [](const std::string& c) { return c.find("position") != std::string::npos; });
    if (position) out[j].assign(std::begin(kPosition), std::end(kPosition));
    const auto axes = EulerAxes(orders[j]);
    for (int k = 2; k >= 0; --k) out[j].push_back(kRotation[axes[static_cast<size_t>(k)]]);
  }
  return out;
}

uint64_t EstimateFbxBytes(const Motion& motion, bool ascii) {
  const auto nodes = static_cast<uint64_t>(motion.skeleton.joint_count()) + motion.skeleton.end_sites.size();
  const auto frames = static_cast<uint64_t>(std::max<int64_t>(motion.clip.frame_count, 1));
  uint64_t names = 0;
  for (const std::string& name : motion.skeleton.names) names += name.size();
  // Per joint and frame at most 9 curves with one key each: binary 8 bytes of time and 4 of
  // value; ASCII up to 20 digits of time and 15 characters of value, each with its comma.
  const uint64_t per_key = ascii ? 37 : 12;
  return 65536 + nodes * 8192 + names * 8 + frames * nodes * 9 * per_key;
}

Diagnostics SaveFbxFile(const std::string& path, const Motion& motion, const SaveOptions& options) {
  FbxWriteOptions write;
  write.version = options.fbx_version;
  write.ascii = options.fbx_ascii;
  write.rotation_orders = FbxRotationOrders(motion, options);
  write.channels = FbxChannelNames(motion, options, write.rotation_orders);
  Diagnostics diagnostics = WriteFbx(path, motion.skeleton, std::span<const Clip>(&motion.clip, 1), {}, write);
  if (options.strict) diagnostics.PromoteWarningsIfLossy();
  return diagnostics;
}

}  // namespace mocap::formats
