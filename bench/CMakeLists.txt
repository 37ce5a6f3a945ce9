# SPDX-License-Identifier: MIT
# One executable per bench/<name>_bench.cpp (mocap_bench_<name>), so each benchmark may define
# its own main() and allocation hooks. Not part of ctest: run them by hand or from scripts/bench.sh.
find_package(benchmark REQUIRED)
file(GLOB MOCAP_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(_source ${MOCAP_BENCH_SOURCES})
  get_filename_component(_name ${_source} NAME_WE)
  string(REGEX REPLACE "_bench$" "" _name ${_name})
  add_executable(mocap_bench_${_name} ${_source})
  # tinygltf before Assimp on the link line: Assimp (and the draco it pulls in) exports symbols
  # that Debian's shared tinygltf also defines, and whichever library comes first wins the
  # interposition; with Assimp first, glTF reading frees memory it did not allocate.
  target_link_libraries(mocap_bench_${_name} PRIVATE mocap::formats mocap::skeleton benchmark::benchmark
                        mocap_dep_tinygltf mocap_dep_assimp mocap_dep_tbb mocap_warnings)
  foreach(_module skin retarget)
    if(TARGET mocap::${_module})
      target_link_libraries(mocap_bench_${_name} PRIVATE mocap::${_module})
    endif()
  endforeach()
  file(READ ${_source} _text)
  string(REGEX MATCH "int main\\(|BENCHMARK_MAIN\\(" _has_main "${_text}")
  if(NOT _has_main)
    target_link_libraries(mocap_bench_${_name} PRIVATE benchmark::benchmark_main)
  endif()
  target_compile_definitions(mocap_bench_${_name} PRIVATE MOCAP_SHARED_DIR_DEFAULT="${PROJECT_SOURCE_DIR}/../shared")
endforeach()
