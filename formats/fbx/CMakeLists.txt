# SPDX-License-Identifier: MIT
# Binary (7400, 7500) and ASCII FBX writer of our own; reading FBX stays with mocap::assimp.
mocap_add_library(fbx
  SOURCES src/fbx_encode.cpp src/fbx_scene.cpp src/fbx_io.cpp
  PUBLIC_DEPS mocap::format_common mocap::skin
  PRIVATE_DEPS mocap_dep_zlib)
