# SPDX-License-Identifier: MIT
# What every front end of the suite does the same way around the libraries: loading a motion
# with the unit and axis options, the exit-code classes of diagnostics, converting to an
# output's coordinates, comparing two motions in one unit. The `mocap` CLI and the Python
# package (python/) both use it, so that a file gives the same result and the same error
# through either.
mocap_add_library(frontend
  SOURCES src/exit_codes.cpp src/coordinates.cpp src/diff_report.cpp src/mesh_rig.cpp
  PUBLIC_DEPS mocap::formats mocap::gltf mocap::skin nlohmann_json::nlohmann_json
  PRIVATE_DEPS mocap::fbx mocap::retarget mocap::makehuman mocap::mesh)
if(TARGET mocap::assimp)
  target_link_libraries(mocap_frontend PRIVATE mocap::assimp)
endif()
