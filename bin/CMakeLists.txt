# SPDX-License-Identifier: MIT
add_subdirectory(demo)
file(GLOB MOCAP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mocap/*.cpp)
add_executable(mocap ${MOCAP_CLI_SOURCES})
target_link_libraries(mocap PRIVATE mocap::formats mocap::fbx mocap::bvh mocap::acclaim mocap::gltf mocap::mesh
                      mocap::makehuman mocap::skin mocap::retarget mocap::body mocap::demo
                      CLI11::CLI11 nlohmann_json::nlohmann_json mocap_warnings)
if(TARGET mocap::assimp)
  target_link_libraries(mocap PRIVATE mocap::assimp)
endif()
