# SPDX-License-Identifier: MIT
# mocap_warnings: INTERFACE target carrying the warning flags for project code only.
add_library(mocap_warnings INTERFACE)
target_compile_options(mocap_warnings INTERFACE -Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wpedantic)
if(MOCAP_WERROR)
  target_compile_options(mocap_warnings INTERFACE -Werror)
endif()
