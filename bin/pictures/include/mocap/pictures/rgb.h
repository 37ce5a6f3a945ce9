// SPDX-License-Identifier: MIT
// A colour of the pictures, components in [0, 1].
#pragma once

namespace mocap::pictures {

struct Rgb {
  double r = 0, g = 0, b = 0;
};

}  // namespace mocap::pictures
