# SPDX-License-Identifier: MIT
mocap_add_library(assimp
  SOURCES src/assimp_io.cpp
  PUBLIC_DEPS mocap::format_common mocap::skin
  PRIVATE_DEPS mocap_dep_assimp)
target_compile_definitions(mocap_assimp INTERFACE MOCAP_HAVE_ASSIMP=1)
