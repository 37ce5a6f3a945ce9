# SPDX-License-Identifier: MIT
# The page of `mocap view`: an HTML file that plays motions with three.js, embedded here at build
# time from the npm package that scripts/install-deps.sh puts in build-tools/ (no network is
# needed to open the page). When three.js is missing at configure time the library still builds,
# HasThreeJs() is false and `mocap view` refuses with a message saying so.
set(MOCAP_THREE_JS "${PROJECT_SOURCE_DIR}/build-tools/node_modules/three/build/three.module.min.js"
    CACHE FILEPATH "three.js ES module embedded in the pages of mocap view")
set(_embed ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake)
set(_generated ${CMAKE_CURRENT_BINARY_DIR}/generated)

# mocap_view_embed(SYMBOL INPUT): the generated source ${_generated}/SYMBOL.cpp, rebuilt when INPUT changes.
function(mocap_view_embed symbol input)
  set(_out ${_generated}/${symbol}.cpp)
  add_custom_command(OUTPUT ${_out}
                     COMMAND ${CMAKE_COMMAND} -DINPUT=${input} -DOUTPUT=${_out} -DSYMBOL=${symbol} -P ${_embed}
                     DEPENDS ${input} ${_embed}
                     COMMENT "Embedding ${input}")
endfunction()

file(MAKE_DIRECTORY ${_generated})
mocap_view_embed(viewer_js ${CMAKE_CURRENT_SOURCE_DIR}/src/viewer.js)
if(EXISTS "${MOCAP_THREE_JS}")
  mocap_view_embed(three_js "${MOCAP_THREE_JS}")
else()
  message(WARNING "three.js not found at ${MOCAP_THREE_JS} (run scripts/install-deps.sh, then configure again): "
                  "mocap view will refuse to write pages")
  execute_process(COMMAND ${CMAKE_COMMAND} -DOUTPUT=${_generated}/three_js.cpp -DSYMBOL=three_js -P ${_embed})
endif()

mocap_add_library(view
  SOURCES src/viewer_page.cpp ${_generated}/viewer_js.cpp ${_generated}/three_js.cpp
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
