# SPDX-License-Identifier: MIT
add_subdirectory(demo)
add_subdirectory(frontend)
add_subdirectory(pictures)
add_subdirectory(view)
file(GLOB MOCAP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mocap/*.cpp)
add_executable(mocap ${MOCAP_CLI_SOURCES})
target_link_libraries(mocap PRIVATE mocap::formats mocap::fbx mocap::bvh mocap::acclaim mocap::gltf mocap::mesh
                      mocap::makehuman mocap::skin mocap::retarget mocap::body mocap::demo mocap::frontend mocap::pictures
                      mocap::view CLI11::CLI11 nlohmann_json::nlohmann_json mocap_warnings)
if(TARGET mocap::assimp)
  target_link_libraries(mocap PRIVATE mocap::assimp)
endif()

# The bash completion script, generated from the CLI definition by the binary itself.
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/mocap.bash
                   COMMAND mocap completion bash > ${CMAKE_CURRENT_BINARY_DIR}/mocap.bash
                   DEPENDS mocap
                   COMMENT "Writing the bash completion of mocap")
add_custom_target(mocap_completion ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/mocap.bash)

include(GNUInstallDirs)
install(TARGETS mocap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/mocap.bash DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
        RENAME mocap)
