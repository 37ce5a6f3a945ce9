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

# One gtest executable per module: tests/<module>/*_test.cpp -> mocap_<module>_tests.
function(mocap_add_module_tests module)
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  if(NOT _sources)
    return()
  endif()
  add_executable(mocap_${module}_tests ${_sources})
  target_link_libraries(mocap_${module}_tests PRIVATE mocap_test_common ${ARGN})
  add_dependencies(mocap_${module}_tests mocap)
  gtest_discover_tests(mocap_${module}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

mocap_add_module_tests(skeleton mocap::skeleton)
mocap_add_module_tests(formats mocap::formats mocap::skeleton)
mocap_add_module_tests(cli mocap::formats mocap::skeleton)
if(TARGET mocap::skin)
  mocap_add_module_tests(skin mocap::skin mocap::formats mocap::skeleton)
endif()
if(TARGET mocap::retarget)
  mocap_add_module_tests(retarget mocap::retarget mocap::formats mocap::skeleton)
endif()
