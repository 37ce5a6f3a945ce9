# SPDX-License-Identifier: MIT
# OBJ and PLY meshes and per-frame vertex caches; the OpenEXR textures only with MOCAP_WITH_OPENEXR,
# their images through the module mocap_exr.so (src/exr_plugin.h), loaded on first use.
set(_sources src/cache_binary.cpp src/cache_obj.cpp src/ply.cpp)
set(_private)
if(MOCAP_WITH_OPENEXR)
  list(APPEND _sources src/cache_vat.cpp)
  list(APPEND _private nlohmann_json::nlohmann_json)
endif()
mocap_add_library(mesh
  SOURCES ${_sources}
  PUBLIC_DEPS mocap::base mocap::skin
  PRIVATE_DEPS ${_private})
if(MOCAP_WITH_OPENEXR)
  target_compile_definitions(mocap_mesh PUBLIC MOCAP_HAVE_OPENEXR=1)
  mocap_add_plugin(exr mocap_mesh SOURCES src/exr_plugin.cpp DEPS mocap::base mocap_dep_openexr)
endif()
