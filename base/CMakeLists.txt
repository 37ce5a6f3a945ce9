# SPDX-License-Identifier: MIT
# The bottom layer: diagnostics (every code range), source locations, limits, file bytes,
# huge-page hints, all-or-nothing outputs, SHA-256, number text, JSON documents with located syntax errors,
# progress reports of long work, loadable modules, the usable core count.
mocap_add_library(base
  SOURCES src/atomic_output.cpp src/diagnostics.cpp src/file_io.cpp src/sha256.cpp src/number_text.cpp
          src/json_document.cpp src/commit_journal.cpp src/huge_pages.cpp src/progress.cpp src/plugin.cpp src/cores.cpp
  PUBLIC_DEPS nlohmann_json::nlohmann_json
  PRIVATE_DEPS FastFloat::fast_float Threads::Threads)
set_source_files_properties(src/plugin.cpp PROPERTIES COMPILE_DEFINITIONS
    "MOCAP_PLUGIN_BUILD_DIR=\"${MOCAP_PLUGIN_OUTPUT_DIR}\";MOCAP_PLUGIN_INSTALL_DIR=\"${MOCAP_PLUGIN_INSTALL_DIR}\"")
target_compile_definitions(mocap_base PUBLIC MOCAP_PLUGIN_VERSION="${PROJECT_VERSION}")
