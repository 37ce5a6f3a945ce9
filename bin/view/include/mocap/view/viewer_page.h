// SPDX-License-Identifier: MIT
// The page of `mocap view`: one self-contained HTML file that plays motions (and skinned meshes)
// with three.js. three.js is compiled into this library at build time from the npm package that
// scripts/install-deps.sh installs; the page loads nothing else (no network, no other file).
// No file I/O here: the CLI writes the text through the base library's all-or-nothing outputs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace mocap::view {

// One motion of the page, already in the page's coordinates (+Y up, +Z the way the character
// faces, right-handed, in ViewSpec::unit). Every per-frame array holds the shown frames in order.
struct ViewMotion {
  std::string label;                  // shown above it ("walk.bvh")
  std::vector<std::string> names;     // per joint
  std::vector<int32_t> parents;       // per joint, -1 for roots; parents precede children
  std::vector<int32_t> site_parents;  // per end site, its joint
  std::vector<int64_t> frames;        // per shown frame: the frame's index in the file
  std::vector<double> times_s;        // per shown frame: its time in the file
  std::vector<float> joints;          // shown frame-major, joint, xyz: frames * joints * 3
  std::vector<float> sites;           // frames * site_parents * 3
  std::vector<float> vertices;        // the skinned mesh, frames * vertex_count * 3 (empty: none)
  std::vector<uint32_t> triangles;    // 3 vertex indices per triangle
};

struct ViewSpec {
  std::string title;
  std::string unit;  // "m", or a description ("as written in the file") for the page's legend
  double frame_time_s = 0;  // playback: the time between shown frames
  std::vector<ViewMotion> motions;  // 1 or 2, all with the same number of shown frames
};

// Whether three.js was found at build time; without it no page can be made.
bool HasThreeJs();
// The embedded three.js's version ("160"), or empty.
std::string ThreeJsVersion();

// Bytes of the page's data for `spec` before base64 (the float and index arrays): what the CLI
// bounds.
uint64_t DataBytes(const ViewSpec& spec);

// The page's data as JSON text (README "mocap view"): per motion its label, names, parents,
// site_parents, frames, times and base64 little-endian Float32/Uint32 arrays.
std::string DataJson(const ViewSpec& spec);

// The whole page. False with `error` when there is no three.js or its module cannot be inlined
// (a build of it that does not end in one export{...} statement).
bool ViewerPage(const ViewSpec& spec, std::string& html, std::string& error);

}  // namespace mocap::view
