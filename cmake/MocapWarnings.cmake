# SPDX-License-Identifier: MIT
# mocap_warnings: INTERFACE target carrying the warning flags for project code only.
add_library(mocap_warnings INTERFACE)
target_compile_options(mocap_warnings INTERFACE -Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wpedantic)
# GCC 12 reports -Wrestrict false positives inside libstdc++'s std::string at -O2
# (GCC bug 105329), triggered by ordinary string assignment in our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(mocap_warnings INTERFACE -Wno-restrict)
endif()
if(MOCAP_WERROR)
  target_compile_options(mocap_warnings INTERFACE -Werror)
endif()
