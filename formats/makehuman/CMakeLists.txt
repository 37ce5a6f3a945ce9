# SPDX-License-Identifier: MIT
mocap_add_library(makehuman
  SOURCES src/makehuman_import.cpp src/makehuman_target.cpp
  PUBLIC_DEPS mocap::base mocap::skin
  PRIVATE_DEPS mocap::mesh nlohmann_json::nlohmann_json)
