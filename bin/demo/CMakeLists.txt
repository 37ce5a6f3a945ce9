# SPDX-License-Identifier: MIT
# The bundled default motion (a procedural walk) that `mocap demo` writes and tests use, and the
# simple procedural character it can be skinned to.
mocap_add_library(demo
  SOURCES src/demo_motion.cpp src/demo_character.cpp
  PUBLIC_DEPS mocap::format_common mocap::skin)
