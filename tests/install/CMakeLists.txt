# install tests: the installed SDK as a user sees it. The test installs the
# build into a prefix under this folder of the build tree (no root), builds
# examples/constant_pull against it with find_package(myodem), and runs the
# installed myodem on the example experiment with MYODEM_PLUGIN_PATH set.
# See out_of_tree_plugin.sh. It runs after a full build (it installs what was
# built and fails, saying so, if the build is incomplete).
find_program(MYODEM_BASH bash REQUIRED)
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(MYODEM_INSTALL_TEST_PYTHON ${Python3_EXECUTABLE})
else()
  set(MYODEM_INSTALL_TEST_PYTHON python3)
endif()

add_test(NAME install.out_of_tree_plugin
  COMMAND ${MYODEM_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/out_of_tree_plugin.sh
          ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/out_of_tree_plugin
          ${CMAKE_COMMAND}
          ${CMAKE_GENERATOR}
          ${CMAKE_MAKE_PROGRAM}
          ${CMAKE_CXX_COMPILER}
          ${MYODEM_INSTALL_TEST_PYTHON})
set_tests_properties(install.out_of_tree_plugin PROPERTIES
  LABELS install
  TIMEOUT 120
  # `cmake --install` writes install_manifest.txt into the build folder
  RESOURCE_LOCK myodem_install)
