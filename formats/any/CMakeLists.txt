# SPDX-License-Identifier: MIT
# mocap::formats: LoadMotion / SaveMotion over the format libraries in this build.
set(_formats mocap::bvh mocap::acclaim mocap::gltf mocap::fbx)
if(TARGET mocap::assimp)
  list(APPEND _formats mocap::assimp)
endif()
mocap_add_library(formats
  SOURCES src/motion_io.cpp
  PUBLIC_DEPS mocap::format_common
  PRIVATE_DEPS ${_formats})
