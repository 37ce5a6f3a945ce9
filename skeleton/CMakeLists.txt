# SPDX-License-Identifier: MIT
mocap_add_library(skeleton
  SOURCES src/conventions.cpp src/euler.cpp src/skeleton.cpp src/frame_rate.cpp src/clip.cpp
          src/local_to_model_job.cpp src/resample.cpp src/motion_diff.cpp src/coordinate_system.cpp
  PUBLIC_DEPS mocap::base Eigen3::Eigen)
