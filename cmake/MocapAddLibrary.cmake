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

# mocap_add_plugin(NAME SOURCES ... DEPS ...)
# The loadable module mocap_NAME.so (base/plugin.h), built into MOCAP_PLUGIN_OUTPUT_DIR and
# installed into <libdir>/mocap. Only its entry point is exported: the static libraries linked
# into it keep their symbols to themselves (--exclude-libs), so they never clash with the
# program's copies. `host` is the library whose code loads it: whatever links `host` is built
# after the module.
function(mocap_add_plugin name host)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(mocap_${name}_plugin MODULE ${ARG_SOURCES})
  set_target_properties(mocap_${name}_plugin PROPERTIES
      PREFIX "" OUTPUT_NAME mocap_${name}
      LIBRARY_OUTPUT_DIRECTORY ${MOCAP_PLUGIN_OUTPUT_DIR}
      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_compile_features(mocap_${name}_plugin PRIVATE cxx_std_20)
  target_include_directories(mocap_${name}_plugin PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(mocap_${name}_plugin PRIVATE ${ARG_DEPS} mocap_warnings)
  target_link_options(mocap_${name}_plugin PRIVATE -Wl,--exclude-libs,ALL)
  if(NOT MOCAP_SANITIZE AND NOT MOCAP_BUILD_FUZZERS)  # their runtimes come with the program
    target_link_options(mocap_${name}_plugin PRIVATE -Wl,--no-undefined)
  endif()
  add_dependencies(${host} mocap_${name}_plugin)
  install(TARGETS mocap_${name}_plugin LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/mocap)
endfunction()
