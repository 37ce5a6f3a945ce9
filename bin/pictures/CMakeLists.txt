# SPDX-License-Identifier: MIT
# The pictures of `mocap plot` and `mocap preview`: rotation curves and skeleton contact sheets
# drawn headless with cairo (Debian libcairo2-dev) into PNG bytes. No file I/O: the CLI writes
# the bytes through the base library's all-or-nothing outputs. The drawing is the module
# mocap_pictures.so (src/pictures_plugin.h), loaded on the first picture.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
mocap_add_library(pictures
  SOURCES src/pictures_host.cpp src/sheet_grid.cpp
  PUBLIC_DEPS mocap::skeleton)
mocap_add_plugin(pictures mocap_pictures
  SOURCES src/canvas.cpp src/plot.cpp src/contact_sheet.cpp src/sheet_grid.cpp
  DEPS mocap::skeleton PkgConfig::CAIRO)
