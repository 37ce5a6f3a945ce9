# SPDX-License-Identifier: MIT
mocap_add_library(format_common
  SOURCES src/motion_file.cpp src/writer_coordinates.cpp
  PUBLIC_DEPS mocap::base mocap::skeleton mocap::skin)
