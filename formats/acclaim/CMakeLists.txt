# SPDX-License-Identifier: MIT
# Acclaim ASF (skeleton) and AMC (motion), the CMU database's formats.
mocap_add_library(acclaim
  SOURCES src/asf_amc_text.cpp src/asf_reader.cpp src/amc_reader.cpp src/asf_canonical.cpp
          src/asf_from_canonical.cpp src/asf_writer.cpp src/asf_amc_io.cpp
  PUBLIC_DEPS mocap::format_common)
