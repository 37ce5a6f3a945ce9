# SPDX-License-Identifier: MIT
# OBJ and PLY meshes and per-frame vertex caches; the OpenEXR textures only with MOCAP_WITH_OPENEXR.
set(_sources src/cache_binary.cpp src/cache_obj.cpp src/ply.cpp)
set(_private)
if(MOCAP_WITH_OPENEXR)
  list(APPEND _sources src/cache_vat.cpp)
  list(APPEND _private mocap_dep_openexr nlohmann_json::nlohmann_json)
endif()
mocap_add_library(mesh
  SOURCES ${_sources}
  PUBLIC_DEPS mocap::base mocap::skin
  PRIVATE_DEPS ${_private})
if(MOCAP_WITH_OPENEXR)
  target_compile_definitions(mocap_mesh PUBLIC MOCAP_HAVE_OPENEXR=1)
endif()
