# GoogleTest suite, run by ctest. tests/core: the host; tests/plugins: each
# plugin against closed forms; tests/scenarios: whole experiments at a
# coarse resolution; tests/install: the out-of-tree plugin against the
# installed SDK; tests/docs: what the documents reproduce.
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(myodem_test_support STATIC support/test_support.cc)
target_link_libraries(myodem_test_support PUBLIC myodem_sdk myodem_host_headers GTest::gtest)
target_compile_definitions(myodem_test_support PUBLIC
  MYODEM_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MYODEM_TEST_BINARY_DIR="${PROJECT_BINARY_DIR}"
  MYODEM_TEST_EXECUTABLE="$<TARGET_FILE:myodem>")
target_include_directories(myodem_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support
                                                      ${PROJECT_SOURCE_DIR}/plugins)

# myodem_add_test(<name> SOURCES ... [LABELS ...]): one gtest executable
function(myodem_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE myodem_test_support GTest::gtest_main)
  # the kernels' flags: the tests compare their vector and scalar loops bit for bit
  target_compile_options(${name} PRIVATE ${MYODEM_KERNEL_FLAGS})
  add_dependencies(${name} myodem)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT 600)
endfunction()

add_subdirectory(core)
add_subdirectory(plugins)
add_subdirectory(scenarios)
add_subdirectory(install)
add_subdirectory(docs)
