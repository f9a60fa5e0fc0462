# myodem_add_plugin(<name> SOURCES <file>... [LIBRARIES <lib>...])
#
# Builds a myodem plugin library: a MODULE (a dlopen-able .so) that links only
# the SDK. Symbols are hidden except the entry point written with
# MYODEM_PLUGIN_LIBRARY. In the myodem source tree the library lands in the
# build's plugin folder (searched by the host by default); out of tree it lands
# in ${CMAKE_BINARY_DIR}/plugins, for MYODEM_PLUGIN_PATH or <Experiment
# plugin_path="...">.
function(myodem_add_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "myodem_add_plugin(${name}): no SOURCES given")
  endif()
  add_library(${name} MODULE ${ARG_SOURCES})
  if(TARGET myodem_sdk)
    target_link_libraries(${name} PRIVATE myodem_sdk ${ARG_LIBRARIES})
  else()
    target_link_libraries(${name} PRIVATE myodem::sdk ${ARG_LIBRARIES})
  endif()
  target_compile_features(${name} PRIVATE cxx_std_20)
  target_compile_options(${name} PRIVATE -fno-math-errno -ffp-contract=off)
  if(NOT DEFINED MYODEM_PLUGIN_OUTPUT_DIR)
    set(MYODEM_PLUGIN_OUTPUT_DIR ${CMAKE_BINARY_DIR}/plugins)
  endif()
  set_target_properties(${name} PROPERTIES
    PREFIX "" OUTPUT_NAME "${name}"
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${MYODEM_PLUGIN_OUTPUT_DIR})
  if(DEFINED MYODEM_INSTALL_PLUGIN_DIR)
    install(TARGETS ${name} LIBRARY DESTINATION ${MYODEM_INSTALL_PLUGIN_DIR})
  endif()
endfunction()
