# SPDX-License-Identifier: MIT
# One executable per bench/<name>_bench.cpp (mocap_bench_<name>), so each benchmark may define
# its own main() and allocation hooks. Not part of ctest: run them by hand or through
# scripts/bench_best.py (fastest of N repetitions).
find_package(benchmark REQUIRED)
file(GLOB MOCAP_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
if(NOT TARGET mocap::assimp)
  list(FILTER MOCAP_BENCH_SOURCES EXCLUDE REGEX "/(bvh|fbx)_bench\\.cpp$")  # Assimp is their peer
endif()
foreach(_source ${MOCAP_BENCH_SOURCES})
  get_filename_component(_name ${_source} NAME_WE)
  string(REGEX REPLACE "_bench$" "" _name ${_name})
  add_executable(mocap_bench_${_name} ${_source})
  target_link_libraries(mocap_bench_${_name} PRIVATE mocap::formats mocap::fbx mocap::bvh mocap::acclaim mocap::gltf
                        mocap::mesh mocap::makehuman mocap::skin mocap::retarget mocap::body mocap::skeleton
                        benchmark::benchmark mocap_dep_tbb mocap_warnings)
  if(TARGET mocap::assimp)
    target_link_libraries(mocap_bench_${_name} PRIVATE mocap::assimp mocap_dep_assimp)
  endif()
  file(READ ${_source} _text)
  string(REGEX MATCH "int main\\(|BENCHMARK_MAIN\\(" _has_main "${_text}")
  if(NOT _has_main)
    target_link_libraries(mocap_bench_${_name} PRIVATE benchmark::benchmark_main)
  endif()
  target_compile_definitions(mocap_bench_${_name} PRIVATE MOCAP_SHARED_DIR_DEFAULT="${PROJECT_SOURCE_DIR}/../shared")
endforeach()
