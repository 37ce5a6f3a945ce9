# SPDX-License-Identifier: MIT
# Every find_package() of the project, normalized into mocap_dep_* interface targets.
# All of these come from Debian 12 packages installed by scripts/install-deps.sh.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(FastFloat REQUIRED)
find_package(nanoflann REQUIRED)  # KD-trees of registration and deformation transfer (header-only)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # the FBX writer's compressed arrays
find_package(TBB QUIET)
find_package(TinyGLTF QUIET)
if(MOCAP_WITH_ASSIMP)
  find_package(assimp QUIET)
endif()
if(MOCAP_WITH_OPENEXR)
  find_package(OpenEXR QUIET)
endif()

# mocap_dep_interface(NAME CANDIDATE... [DEFINE MACRO]): an INTERFACE target mocap_dep_NAME linking
# the first imported target that exists (Debian's packages name some differently across
# versions), with MACRO=1 defined for its users; a warning when none exists.
function(mocap_dep_interface name)
  cmake_parse_arguments(ARG "" "DEFINE" "" ${ARGN})
  if(TARGET mocap_dep_${name})
    return()
  endif()
  add_library(mocap_dep_${name} INTERFACE)
  foreach(_candidate ${ARG_UNPARSED_ARGUMENTS})
    if(TARGET ${_candidate})
      target_link_libraries(mocap_dep_${name} INTERFACE ${_candidate})
      if(ARG_DEFINE)
        target_compile_definitions(mocap_dep_${name} INTERFACE ${ARG_DEFINE}=1)
      endif()
      return()
    endif()
  endforeach()
  message(WARNING "${name} not found; run scripts/install-deps.sh")
endfunction()

mocap_dep_interface(tinygltf TinyGLTF::TinyGLTF tinygltf::tinygltf tinygltf)
mocap_dep_interface(zlib ZLIB::ZLIB)
if(MOCAP_WITH_ASSIMP)
  mocap_dep_interface(assimp assimp::assimp)
endif()
if(MOCAP_WITH_OPENEXR)
  mocap_dep_interface(openexr OpenEXR::OpenEXR)
endif()

# Highway is optional: without it the skinning jobs run their scalar kernels only.
find_package(hwy 1.0 QUIET)
if(TARGET hwy::hwy AND NOT TARGET mocap_dep_hwy)
  # Highway's headers only: the kernels choose their target themselves (skin/src/skinning_simd.cpp),
  # so libhwy.so, whose static initializers time the clock at every start (5 ms), is not linked.
  add_library(mocap_dep_hwy INTERFACE)
  target_include_directories(mocap_dep_hwy SYSTEM INTERFACE $<TARGET_PROPERTY:hwy::hwy,INTERFACE_INCLUDE_DIRECTORIES>)
  target_compile_definitions(mocap_dep_hwy INTERFACE MOCAP_HAVE_HWY=1)
elseif(NOT TARGET mocap_dep_hwy)
  message(STATUS "Highway (libhwy-dev) not found: the skinning kernels are scalar only")
  add_library(mocap_dep_hwy INTERFACE)
endif()

# TBB is optional: without it the skinning jobs run on std::thread.
if(TARGET TBB::tbb)
  mocap_dep_interface(tbb TBB::tbb DEFINE MOCAP_HAVE_TBB)
elseif(NOT TARGET mocap_dep_tbb)
  add_library(mocap_dep_tbb INTERFACE)
endif()

# stb (Debian libstb-dev: the headers in include/stb, their implementations built into libstb):
# stb_image reads silhouette PNGs, stb_image_write writes rendered views.
find_path(MOCAP_STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb)
find_library(MOCAP_STB_LIBRARY stb)
if(NOT TARGET mocap_dep_stb)
  if(NOT MOCAP_STB_INCLUDE_DIR OR NOT MOCAP_STB_LIBRARY)
    message(FATAL_ERROR "stb (stb_image.h and libstb) not found; run scripts/install-deps.sh")
  endif()
  add_library(mocap_dep_stb INTERFACE)
  target_include_directories(mocap_dep_stb SYSTEM INTERFACE ${MOCAP_STB_INCLUDE_DIR})
  target_link_libraries(mocap_dep_stb INTERFACE ${MOCAP_STB_LIBRARY})
endif()
