# SPDX-License-Identifier: MIT
# Assimp interchange. The program links the host side; the code that needs Assimp is the
# module mocap_assimp.so, loaded on the first import or export (src/assimp_plugin.h).
mocap_add_library(assimp
  SOURCES src/assimp_host.cpp
  PUBLIC_DEPS mocap::format_common mocap::skin)
target_compile_definitions(mocap_assimp INTERFACE MOCAP_HAVE_ASSIMP=1)
mocap_add_plugin(assimp mocap_assimp
  SOURCES src/assimp_io.cpp
  DEPS mocap::format_common mocap::skin mocap_dep_assimp)
