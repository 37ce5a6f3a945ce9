# SPDX-License-Identifier: MIT
# Body models: deformation gradients now; SCAPE, registration and reshaping build on them.
mocap_add_library(body
  SOURCES src/deformation_gradient.cpp src/training_set.cpp
  PUBLIC_DEPS mocap::skeleton mocap::skin)
