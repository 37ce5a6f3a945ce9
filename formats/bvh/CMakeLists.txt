# SPDX-License-Identifier: MIT
mocap_add_library(bvh
  SOURCES src/bvh_reader.cpp src/bvh_canonical.cpp src/bvh_writer.cpp src/bvh_io.cpp
  PUBLIC_DEPS mocap::format_common
  PRIVATE_DEPS FastFloat::fast_float Threads::Threads)
set_source_files_properties(src/bvh_canonical.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
