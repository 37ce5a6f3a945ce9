// SPDX-License-Identifier: MIT
// Built-in humanoid presets: role -> joint name tables (private).
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "mocap/retarget/humanoid_roles.h"

namespace mocap::retarget::internal {

struct Preset {
  std::string name;
  std::vector<std::pair<Role, std::string>> roles;
};

const std::vector<Preset>& Presets();

}  // namespace mocap::retarget::internal
