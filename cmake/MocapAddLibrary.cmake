# SPDX-License-Identifier: MIT
# mocap_add_library(NAME SOURCES ... PUBLIC_DEPS ... PRIVATE_DEPS ...)
# Creates mocap_<name> with alias mocap::<name>; the folder's include/ is its only public include dir.
function(mocap_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(mocap_${name} ${ARG_SOURCES})
  add_library(mocap::${name} ALIAS mocap_${name})
  target_compile_features(mocap_${name} PUBLIC cxx_std_20)
  target_include_directories(mocap_${name} PUBLIC
      $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
      $<INSTALL_INTERFACE:include>)
  target_include_directories(mocap_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(mocap_${name}
      PUBLIC ${ARG_PUBLIC_DEPS}
      PRIVATE ${ARG_PRIVATE_DEPS} mocap_warnings)
endfunction()
