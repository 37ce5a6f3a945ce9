# SPDX-License-Identifier: MIT
file(GLOB MOCAP_SKIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
mocap_add_library(skin
  SOURCES ${MOCAP_SKIN_SOURCES}
  PUBLIC_DEPS mocap::skeleton mocap::base
  PRIVATE_DEPS mocap_dep_tbb Threads::Threads)
