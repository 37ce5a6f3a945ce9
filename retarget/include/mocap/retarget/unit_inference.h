// SPDX-License-Identifier: MIT
// `--units auto`: the length unit of a humanoid skeleton, inferred from its rest height.
//
// A skeleton is humanoid when Characterize() finds hips, a head or neck, and on each side a leg
// ending in a foot and an arm. Its height is the extent along its up axis of the hips and all
// below them (joint origins and end sites: ankles or toes to the head joint or its tip, about
// 0.85-1.0 of the person's stature), in the rest pose or the first frame, whichever is taller
// (rest poses are not always standing). Each candidate unit (m, dm, cm, mm, in, ft and the CMU ASF unit,
// 1/0.45 inch) turns it into metres; the candidate closest to 1.6 m (in ratio) wins, and it
// must give 0.9 to 2.6 m: anything else is refused, as are non-humanoid skeletons.
#pragma once

#include <optional>
#include <string>

#include "mocap/skeleton/clip.h"

namespace mocap::retarget {

struct UnitGuess {
  double meters_per_unit = 0;
  std::string unit_name;        // "cm", "CMU (1/0.45 in)", ...
  double height_units = 0;      // the rest height it saw, in the file's units
  double height_m = 0;          // the same in metres under the guess
  std::string axis_hint;        // non-empty when the figure is longest along another axis
};

// The guess, or nullopt with `why_not` saying why it refuses.
std::optional<UnitGuess> InferHumanoidUnit(const Motion& motion, std::string& why_not);

}  // namespace mocap::retarget
