# SPDX-License-Identifier: MIT
mocap_add_library(gltf
  SOURCES src/gltf_reader.cpp src/gltf_uri.cpp src/gltf_sample.cpp src/gltf_writer.cpp
  PUBLIC_DEPS mocap::format_common mocap::skin
  PRIVATE_DEPS mocap_dep_tinygltf nlohmann_json::nlohmann_json)
