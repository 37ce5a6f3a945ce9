# SPDX-License-Identifier: MIT
# libFuzzer targets (MOCAP_BUILD_FUZZERS=ON, clang only). The top-level CMakeLists adds
# -fsanitize=fuzzer-no-link to every library so coverage reaches the parsers; combine with
# MOCAP_SANITIZE=address,undefined. scripts/fuzz.sh builds them and runs each on its seeds.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MOCAP_BUILD_FUZZERS needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

# Each target links only the format library it exercises.
set(_library_bvh mocap::bvh)
set(_library_asf_amc mocap::acclaim)
set(_library_gltf mocap::gltf)
set(_library_cache mocap::mesh)
set(_library_ply mocap::mesh)
set(_library_makehuman mocap::makehuman)
set(_library_makehuman_target mocap::makehuman)
set(_library_joint_map mocap::retarget)
set(_library_scape mocap::body)
set(_library_camera mocap::body)
set(_library_silhouette mocap::body)
set(_library_body_files mocap::body)
# Round trips: read -> write -> read must agree (round_trip.h).
set(_library_bvh_round_trip mocap::bvh)
set(_library_asf_amc_round_trip mocap::acclaim)
set(_library_gltf_round_trip mocap::gltf)
set(_targets bvh asf_amc gltf cache ply makehuman makehuman_target joint_map scape camera silhouette body_files bvh_round_trip asf_amc_round_trip gltf_round_trip)
# The VAT sidecar reader is part of mocap::mesh only with OpenEXR.
if(MOCAP_WITH_OPENEXR)
  set(_library_vat_sidecar mocap::mesh)
  list(APPEND _targets vat_sidecar)
endif()
foreach(_target ${_targets})
  add_executable(mocap_fuzz_${_target} ${_target}_fuzz.cpp)
  target_link_libraries(mocap_fuzz_${_target} PRIVATE ${_library_${_target}} mocap_warnings)
  target_link_options(mocap_fuzz_${_target} PRIVATE -fsanitize=fuzzer)
endforeach()
