# SPDX-License-Identifier: MIT
# Body models: deformation gradients and the SCAPE core (conventions, model, solve, evaluation,
# .scape files); training, registration and reshaping build on them; cameras, silhouettes (PNG
# through stb, their compressed data checked with zlib first), measurements and fitting to
# silhouettes.
file(GLOB MOCAP_BODY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
mocap_add_library(body
  SOURCES ${MOCAP_BODY_SOURCES}
  PUBLIC_DEPS mocap::skeleton mocap::skin
  PRIVATE_DEPS nanoflann::nanoflann mocap_dep_stb mocap_dep_zlib)
