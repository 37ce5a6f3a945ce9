# SPDX-License-Identifier: MIT
find_package(GTest REQUIRED)
include(GoogleTest)

set(MOCAP_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "Shared test data (data/ and oracles/)")

add_library(mocap_test_common INTERFACE)
target_include_directories(mocap_test_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_compile_definitions(mocap_test_common INTERFACE
  MOCAP_SHARED_DIR_DEFAULT="${MOCAP_SHARED_DIR}"
  MOCAP_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  MOCAP_CLI_PATH="$<TARGET_FILE:mocap>"
  MOCAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(mocap_test_common INTERFACE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json mocap_warnings)
# The test code itself is compiled at -O1 in optimized builds (the libraries under test keep the
# build type's flags): about a quarter less compile time for the test executables, which are more
# than half of the build, at no cost in what the tests check.
target_compile_options(mocap_test_common INTERFACE $<$<CONFIG:Release>:-O1>)

# One gtest executable per library, its tests in the folder that mirrors the library's:
# tests/<folder>/*_test.cpp -> mocap_<name>_tests, linked with that library (and, where a test
# reads shared files as fixtures, the format library that reads them).
function(mocap_add_module_tests name folder)
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
  if(NOT TARGET mocap::assimp)
    list(FILTER _sources EXCLUDE REGEX "/assimp_[^/]*_test\\.cpp$")
  endif()
  if(NOT _sources)
    message(FATAL_ERROR "tests/${folder} has no *_test.cpp")
  endif()
  add_executable(mocap_${name}_tests ${_sources})
  target_link_libraries(mocap_${name}_tests PRIVATE mocap_test_common ${ARGN})
  gtest_discover_tests(mocap_${name}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

mocap_add_module_tests(base base mocap::base)
add_dependencies(mocap_base_tests mocap_pictures_plugin)  # plugin_test.cpp loads the build tree's module
mocap_add_module_tests(skeleton skeleton mocap::skeleton)
mocap_add_module_tests(skin skin mocap::skin)
mocap_add_module_tests(retarget retarget mocap::retarget mocap::formats mocap::makehuman)
mocap_add_module_tests(body body mocap::body mocap::makehuman mocap::mesh mocap_dep_zlib)  # zlib: PNGs built by hand
mocap_add_module_tests(bvh formats/bvh mocap::bvh)
# Its reference composition must round as the library's does (built with -ffp-contract=off):
# fused multiply-adds (-march=native, aarch64) would make the bit-for-bit test fail on a right library.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/formats/bvh/bvh_canonical_test.cpp
                            TARGET_DIRECTORY mocap_bvh_tests PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
mocap_add_module_tests(acclaim formats/acclaim mocap::acclaim)
mocap_add_module_tests(gltf formats/gltf mocap::gltf)
mocap_add_module_tests(mesh formats/mesh mocap::mesh)
mocap_add_module_tests(makehuman formats/makehuman mocap::makehuman mocap::mesh)
# The FBX writer: its bytes by a strict decoder of the tests' own (and zlib), read back by Assimp's
# importer directly and, when `blender` is on PATH, by Blender's.
set(_fbx_test_deps mocap::fbx mocap::formats mocap::bvh mocap::acclaim mocap::demo mocap_dep_zlib)
if(TARGET mocap::assimp)
  list(APPEND _fbx_test_deps mocap::assimp mocap_dep_assimp)
endif()
mocap_add_module_tests(fbx formats/fbx ${_fbx_test_deps})
target_include_directories(mocap_fbx_tests PRIVATE ${PROJECT_SOURCE_DIR}/formats/fbx/src)  # the encoder's own API
# Conversions between formats, through the dispatcher.
set(_all_formats mocap::formats mocap::bvh mocap::acclaim mocap::gltf mocap::demo)
if(TARGET mocap::assimp)
  list(APPEND _all_formats mocap::assimp)
endif()
mocap_add_module_tests(formats formats ${_all_formats})
# The command-line tool, run as a process.
mocap_add_module_tests(cli cli ${_all_formats} mocap::mesh mocap::makehuman mocap::skin mocap::body)
add_dependencies(mocap_cli_tests mocap)
# plot_preview_test.cpp decodes the CLI's PNGs with stb_image, not with cairo that wrote them.
target_link_libraries(mocap_cli_tests PRIVATE mocap_dep_stb)
# The read-back tests (readback_*_test.cpp, assimp_readback_test.cpp) read the CLI's outputs with
# Assimp's own importers and OpenEXR's own API, not through our format libraries.
if(TARGET mocap::assimp)
  target_link_libraries(mocap_cli_tests PRIVATE mocap_dep_assimp)
endif()
if(MOCAP_WITH_OPENEXR)
  target_link_libraries(mocap_cli_tests PRIVATE mocap_dep_openexr)
endif()
# The symbol test (no_shell_test.cpp) lists the binary's symbols with the toolchain's nm.
target_compile_definitions(mocap_cli_tests PRIVATE MOCAP_NM_PATH="${CMAKE_NM}" MOCAP_BUILD_DIR="${CMAKE_BINARY_DIR}")

# `mocap skin` to each vertex cache in memory independent of the frame count: peak RSS of a run
# on N and on 8 N frames (tests/cli/skin_cache_memory_test.py; Debian's python3, 77 = no shared
# data). Not under a sanitizer, whose shadow memory and quarantine are not the program's.
find_program(MOCAP_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(MOCAP_PYTHON3 AND NOT MOCAP_SANITIZE)
  add_test(NAME cli.SkinCacheMemory
           COMMAND ${MOCAP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cli/skin_cache_memory_test.py $<TARGET_FILE:mocap>
                   ${MOCAP_SHARED_DIR})
  set_tests_properties(cli.SkinCacheMemory PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
elseif(NOT MOCAP_PYTHON3)
  message(WARNING "/usr/bin/python3 not found: the memory test of mocap skin (cli.SkinCacheMemory) is not registered")
endif()

# The Python package: each tests/python/test_*.py is one ctest test run by Debian's pytest on the
# package as built (PYTHONPATH at <build>/python), beside the CLI it is compared with.
if(MOCAP_BUILD_PYTHON)
  file(GLOB _python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(_test ${_python_tests})
    get_filename_component(_name ${_test} NAME_WE)
    add_test(NAME python.${_name}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${_test}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python.${_name} PROPERTIES TIMEOUT 900
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MOCAP_CLI=$<TARGET_FILE:mocap>;MOCAP_SHARED_DIR_DEFAULT=${MOCAP_SHARED_DIR};MOCAP_BUILD_DIR=${CMAKE_BINARY_DIR};MOCAP_SOURCE_DIR=${PROJECT_SOURCE_DIR};MOCAP_PYTHON=${Python_EXECUTABLE};MOCAP_CMAKE=${CMAKE_COMMAND}")
  endforeach()
endif()

# The page of `mocap view` in a real browser (tests/view/view_test.mjs): Debian's chromium driven
# by puppeteer-core from build-tools/ (scripts/install-deps.sh installs both; without them the
# test fails, it does not skip). It also runs under MOCAP_SANITIZE: only the mocap process that
# writes the page is instrumented, the browser is Debian's. Exit 77 (skipped) only when the
# shared data is absent, as the gtests that need ../shared skip.
find_program(MOCAP_NODE node)
if(MOCAP_NODE)
  add_test(NAME view.browser
           COMMAND ${MOCAP_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/view/view_test.mjs $<TARGET_FILE:mocap> ${MOCAP_SHARED_DIR}/data
                   ${PROJECT_SOURCE_DIR}/build-tools/node_modules)
  set_tests_properties(view.browser PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
else()
  message(WARNING "node not found: the browser test of mocap view (view.browser) is not registered")
endif()

# The farm: tests/slurm/slurm_test.sh starts a one-node Slurm (munged, slurmctld, slurmd on
# localhost, its own configuration in a temporary folder) and runs scripts/slurm-array.sh as an
# array job; skipped (77) where Slurm is not installed. Run alone: it starts daemons and uses both
# cores. Not in a sanitizer build: the test checks the scheduler and the shard script, which an
# instrumented mocap does not exercise more, and its array job would only take longer there.
find_program(MOCAP_BASH bash)
if(MOCAP_BASH AND NOT MOCAP_SANITIZE)
  add_test(NAME slurm.array_job COMMAND ${MOCAP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_test.sh)
  # The script bounds its own steps (daemons up 70 s, local batch and array job 180 s each) below
  # this, so that it always stops its daemons itself.
  set_tests_properties(slurm.array_job PROPERTIES TIMEOUT 480 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
    ENVIRONMENT "MOCAP=$<TARGET_FILE:mocap>;MOCAP_SHARED_DIR_DEFAULT=${MOCAP_SHARED_DIR}")
endif()
