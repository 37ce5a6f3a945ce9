// SPDX-License-Identifier: MIT
// A simple procedural character for the bundled walk: one closed capsule per bone (joint to
// child joint, joint to end site), tapered, in the skeleton's rest pose and unit, skinned
// smoothly (each capsule follows the bone's joint, blending half-way into the neighbouring
// joint over the quarter of the bone next to each joint, so that elbows and knees bend
// without gaps). For the demo skeleton (GenerateDemoWalk) the radii make a figure; any other
// skeleton gets radii of a fifth of each bone's length. Normals are area-weighted.
#pragma once

#include "mocap/skeleton/skeleton.h"
#include "mocap/skin/skinned_mesh.h"

namespace mocap::demo {

struct DemoCharacterOptions {
  int segments = 12;       // vertices around each capsule
  int rings = 10;          // rings along each capsule's straight part
  int cap_rings = 4;       // rings over each rounded end (plus a pole)
};

// The character bound to `skeleton` (binding joints = skeleton joints, inverse binds from the
// rest pose). Empty mesh for a skeleton without bones.
skin::SkinnedMesh MakeDemoCharacter(const Skeleton& skeleton, const DemoCharacterOptions& options = {});

}  // namespace mocap::demo
