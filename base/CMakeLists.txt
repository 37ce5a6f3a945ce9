# SPDX-License-Identifier: MIT
# The bottom layer: diagnostics (every code range), source locations, limits, file bytes,
# all-or-nothing outputs, SHA-256, number text.
mocap_add_library(base
  SOURCES src/atomic_output.cpp src/diagnostics.cpp src/file_io.cpp src/sha256.cpp src/number_text.cpp)
