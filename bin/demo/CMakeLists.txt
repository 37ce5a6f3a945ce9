# SPDX-License-Identifier: MIT
# The bundled default motion (a procedural walk) that `mocap demo` writes and tests use.
mocap_add_library(demo
  SOURCES src/demo_motion.cpp
  PUBLIC_DEPS mocap::format_common)
