// SPDX-License-Identifier: MIT
// FBX writer of our own: binary FBX 7.4 (7400) and 7.5 (7500), and the ASCII form for diffing.
// Reading FBX stays with Assimp (mocap/formats/assimp_io.h).
//
// What is written (the objects and connections of an animated, skinned scene as Blender's
// exporter writes them):
//  - FBXHeaderExtension, FileId/CreationTime/Creator (a fixed 1970 time stamp: the output
//    depends only on the input), GlobalSettings, Documents, References, Definitions (object
//    counts), Objects, Connections, Takes and the binary footer.
//  - GlobalSettings: UpAxis/FrontAxis/CoordAxis with their signs from the skeleton's axes
//    (front = the way the character faces, coord = up x front for right-handed axes),
//    UnitScaleFactor = centimetres per unit; TimeMode from the clip's rate (FBX's enum for
//    120, 100, 60, 50, 48, 30, 30000/1001, 25, 24, 24000/1001, 96, 72, 60000/1001, 120000/1001
//    fps, else 14 = custom) and CustomFrameRate = the rate.
//  - per joint a Model of type LimbNode with a NodeAttribute LimbNode: Lcl Translation, Lcl
//    Rotation (degrees, in the joint's Euler order), Lcl Scaling of the rest pose, RotationOrder
//    (FBX's enum, FbxRotationOrder below) and RotationActive (readers ignore RotationOrder
//    without it); a root's parent is the scene. End sites become leaf LimbNodes. User
//    properties (flag "U") record what FBX has no field for: "mocap_channels" (the joint's
//    channel names, BVH style, consistent with RotationOrder) and "mocap_end_site" (true on End
//    Sites); our Assimp-based reader reads them back (assimp_io.h).
//  - per clip an AnimationStack with one AnimationLayer; per joint AnimationCurveNodes "R"
//    (always), "T" (when its translation is animated) and "S" (when its scale leaves the rest
//    scale), each with d|X, d|Y, d|Z AnimationCurves: KeyTime in KTime (46186158000 ticks per
//    second, rounded to the nearest tick of start + f x frame time), KeyValueFloat (float32;
//    rotations in degrees, continuous along the track: no 360-degree jumps), linear
//    interpolation. A curve whose value never changes keeps one key.
//  - per skinned mesh a Model "Mesh" at the origin with a Geometry (vertices in bind space,
//    triangles, normals and UVs by vertex), a Deformer "Skin" with one SubDeformer "Cluster" per
//    skin joint (Indexes, Weights, Transform = the joint's inverse bind matrix, TransformLink =
//    its bind matrix) and a BindPose.
// Arrays above 128 bytes are zlib-compressed. Morph targets are not written (a kLossy warning).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mocap/formats/motion_file.h"
#include "mocap/skeleton/clip.h"
#include "mocap/skeleton/euler.h"
#include "mocap/skin/skinned_mesh.h"

namespace mocap::formats {

inline constexpr int64_t kFbxTicksPerSecond = 46186158000;

struct FbxWriteOptions {
  // 7400 or 7500. Unset: 7400, or 7500 (with a note) when the file passes 4 GiB, which 7400's
  // 32-bit record offsets cannot address; 7400 given for such a file is an error.
  std::optional<uint32_t> version;
  bool ascii = false;                       // the ASCII form (for diffing; Blender reads binary only)
  std::vector<EulerOrder> rotation_orders;  // per joint; empty: kXYZ for every joint
  // Per joint, channel names (BVH names) recorded in the user property "mocap_channels", which
  // formats/assimp's reader returns as SourceInfo::channels; empty: none.
  std::vector<std::vector<std::string>> channels;
  std::string creator = "mocapkit";
};

// FBX's RotationOrder enum: eEulerXYZ = 0, eEulerXZY, eEulerYZX, eEulerYXZ, eEulerZXY,
// eEulerZYX = 5, each named like EulerOrder by the axis applied first (eEulerXYZ: R = Rz Ry Rx).
// Note the order differs from EulerOrder's (YZX before YXZ).
int32_t FbxRotationOrder(EulerOrder order);

// FBX's TimeMode for a rate (14, custom, when FBX has none for it).
int32_t FbxTimeMode(const FrameRate& rate);

// The coordinates an FBX output of `skeleton` is written in: its own unit (centimetres when it
// is unknown, with a warning from the writer) and axes (made right-handed: same up and forward).
CoordinateSystem FbxOutputCoordinates(const CoordinateSystem& coords);

// Writes skeleton + clips (+ skinned meshes bound to `skeleton`) to `path` through the current
// all-or-nothing output (mocap/base/atomic_output.h), streamed. Lengths are converted when the
// skeleton's unit is unknown (taken as centimetres) or its axes left-handed.
Diagnostics WriteFbx(const std::string& path, const Skeleton& skeleton, std::span<const Clip> clips,
                     std::span<const skin::SkinnedMesh> skinned_meshes, const FbxWriteOptions& options);

// In-memory variant: the file's bytes (empty after an error).
std::string WriteFbxBytes(const Skeleton& skeleton, std::span<const Clip> clips,
                          std::span<const skin::SkinnedMesh> skinned_meshes, const FbxWriteOptions& options,
                          Diagnostics& diagnostics);

// The channel names recorded per joint (FbxWriteOptions::channels) for `orders`: the source's own
// (SourceInfo::channels) where they denote that order, else position channels where the source
// had them (or the joint is a root or its translation is animated) and the three rotation
// channels listed as the order composes (kXYZ: "Zrotation Yrotation Xrotation").
std::vector<std::vector<std::string>> FbxChannelNames(const Motion& motion, const SaveOptions& options,
                                                      const std::vector<EulerOrder>& orders);

// The per-joint Euler orders SaveOptions asks for: one order for all, the gimbal-safest per joint
// (auto), or each joint's source channels (SourceInfo::channels as BVH names, see
// RotationOrderOfChannels), else kXYZ.
std::vector<EulerOrder> FbxRotationOrders(const Motion& motion, const SaveOptions& options);

// An upper estimate of the bytes WriteFbx writes for `motion` (binary, before compression, or
// ASCII), for output budgets.
uint64_t EstimateFbxBytes(const Motion& motion, bool ascii);

// The .fbx entry point behind SaveMotion (mocap/formats/motion_io.h): SaveOptions::fbx_version,
// fbx_ascii and the rotation orders above.
Diagnostics SaveFbxFile(const std::string& path, const Motion& motion, const SaveOptions& options);

}  // namespace mocap::formats
