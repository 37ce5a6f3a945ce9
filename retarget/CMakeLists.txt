# SPDX-License-Identifier: MIT
file(GLOB MOCAP_RETARGET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
mocap_add_library(retarget
  SOURCES ${MOCAP_RETARGET_SOURCES}
  PUBLIC_DEPS mocap::skeleton mocap::base
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
