# SPDX-License-Identifier: MIT
# The Python package `mocapkit` (pybind11 + NumPy) over the suite's libraries. The package is
# assembled in <build>/python/mocapkit, importable with PYTHONPATH=<build>/python, and installed
# by `cmake --install <build> --component python --prefix PREFIX` into
# PREFIX/${MOCAP_PYTHON_INSTALL_DIR} (a virtual environment's prefix is its folder).
pybind11_add_module(mocap_python MODULE
  src/module.cpp src/errors.cpp src/motion.cpp src/mesh.cpp)
set_target_properties(mocap_python PROPERTIES
  OUTPUT_NAME _mocapkit
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/mocapkit)
target_link_libraries(mocap_python PRIVATE mocap::frontend mocap::formats mocap::retarget mocap::mesh mocap::skin
                      mocap_warnings)
if(TARGET mocap::assimp)
  target_link_libraries(mocap_python PRIVATE mocap::assimp)
endif()

# The pure-Python part and the type stubs, copied beside the module at build time.
set(MOCAP_PYTHON_FILES __init__.py __init__.pyi _errors.py _results.py py.typed)
set(_copied)
foreach(f ${MOCAP_PYTHON_FILES})
  add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/mocapkit/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/mocapkit/${f}
                             ${CMAKE_CURRENT_BINARY_DIR}/mocapkit/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mocapkit/${f})
  list(APPEND _copied ${CMAKE_CURRENT_BINARY_DIR}/mocapkit/${f})
endforeach()
add_custom_target(mocap_python_files ALL DEPENDS ${_copied})
add_dependencies(mocap_python mocap_python_files)

set(MOCAP_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages"
    CACHE STRING "Where `cmake --install --component python` puts the mocapkit package, under the prefix")
install(TARGETS mocap_python LIBRARY DESTINATION ${MOCAP_PYTHON_INSTALL_DIR}/mocapkit COMPONENT python)
# The modules the extension loads (base/plugin.h) go beside it, where it looks first.
foreach(_plugin mocap_assimp_plugin mocap_exr_plugin)
  if(TARGET ${_plugin})
    install(TARGETS ${_plugin} LIBRARY DESTINATION ${MOCAP_PYTHON_INSTALL_DIR}/mocapkit COMPONENT python)
  endif()
endforeach()
foreach(f ${MOCAP_PYTHON_FILES})
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/mocapkit/${f} DESTINATION ${MOCAP_PYTHON_INSTALL_DIR}/mocapkit
          COMPONENT python)
endforeach()
