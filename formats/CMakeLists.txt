# SPDX-License-Identifier: MIT
# Every .cpp under src/ belongs to the target (globbed so format work does not collide here).
file(GLOB MOCAP_FORMATS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
set(_formats_public mocap::skeleton)
if(TARGET mocap::skin)
  list(APPEND _formats_public mocap::skin)
endif()
mocap_add_library(formats
  SOURCES ${MOCAP_FORMATS_SOURCES}
  PUBLIC_DEPS ${_formats_public}
  PRIVATE_DEPS FastFloat::fast_float nlohmann_json::nlohmann_json mocap_dep_tinygltf mocap_dep_assimp
               mocap_dep_openexr mocap_dep_tbb Threads::Threads)
