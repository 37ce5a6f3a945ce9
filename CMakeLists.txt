# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.25)
project(mocapkit VERSION 0.1.0 LANGUAGES CXX)

cmake_policy(SET CMP0077 NEW)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(_mocap_top OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(_mocap_top ON)
endif()
option(MOCAP_BUILD_TESTS "Build the test suite" ${_mocap_top})
option(MOCAP_BUILD_BENCHMARKS "Build Google Benchmark targets" ${_mocap_top})
option(MOCAP_BUILD_FUZZERS "Build libFuzzer targets (clang only)" OFF)
option(MOCAP_WITH_ASSIMP "FBX, Collada and other formats through Assimp (mocap::assimp)" ON)
option(MOCAP_WITH_OPENEXR "OpenEXR vertex-animation textures in mocap::mesh" ON)
option(MOCAP_WERROR "Treat warnings in project code as errors" OFF)
set(MOCAP_SANITIZE "" CACHE STRING "Sanitizers to enable, e.g. address,undefined")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
# The loadable modules (base/plugin.h) are built into one folder beside bin/, as installed.
set(MOCAP_PLUGIN_OUTPUT_DIR ${PROJECT_BINARY_DIR}/lib/mocap)
set(MOCAP_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_FULL_LIBDIR}/mocap)
# The libraries are linked into loadable modules (and the Python extension) as well.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-fno-semantic-interposition)  # PIC without giving up inlining in the libraries
endif()
include(MocapWarnings)
include(Dependencies)
include(MocapAddLibrary)

if(MOCAP_SANITIZE)
  add_compile_options(-fsanitize=${MOCAP_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${MOCAP_SANITIZE})
endif()
if(MOCAP_BUILD_FUZZERS)
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for libFuzzer in every library
endif()

# The folder tree is the layering: base <- skeleton <- skin <- formats/*, skeleton <- retarget,
# skeleton + skin <- body, bin -> all. Each library adds only its own include/ directory, so a
# library can include another's headers only when it links it.
# The Python package (python/): on by default when pybind11 and Debian's Python are found and no
# sanitizer is built in (an instrumented module cannot be loaded into an uninstrumented python3).
set(_mocap_python_default OFF)
if(NOT MOCAP_SANITIZE AND NOT MOCAP_BUILD_FUZZERS)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)  # Debian's, with its NumPy and pytest
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module QUIET)
  find_package(pybind11 CONFIG QUIET)
  if(Python_FOUND AND pybind11_FOUND)
    set(_mocap_python_default ON)
  endif()
endif()
option(MOCAP_BUILD_PYTHON "Build the Python package mocapkit (pybind11)" ${_mocap_python_default})
if(MOCAP_BUILD_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
endif()

add_subdirectory(base)
add_subdirectory(skeleton)
add_subdirectory(skin)
add_subdirectory(retarget)
add_subdirectory(formats)
add_subdirectory(body)
add_subdirectory(bin)
if(MOCAP_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(MOCAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MOCAP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(MOCAP_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
