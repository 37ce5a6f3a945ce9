# SPDX-License-Identifier: MIT
file(GLOB MOCAP_SKIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
mocap_add_library(skin
  SOURCES ${MOCAP_SKIN_SOURCES}
  PUBLIC_DEPS mocap::skeleton mocap::base
  PRIVATE_DEPS mocap_dep_tbb mocap_dep_hwy Threads::Threads)
# skinning_simd.cpp includes itself once per Highway target (HWY_TARGET_INCLUDE), by this path.
target_include_directories(mocap_skin PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
