# SPDX-License-Identifier: MIT
file(GLOB MOCAP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mocap/*.cpp)
add_executable(mocap ${MOCAP_CLI_SOURCES})
target_link_libraries(mocap PRIVATE mocap::formats mocap::skeleton CLI11::CLI11 nlohmann_json::nlohmann_json mocap_warnings)
foreach(_module skin retarget)
  if(TARGET mocap::${_module})
    target_link_libraries(mocap PRIVATE mocap::${_module})
  endif()
endforeach()
