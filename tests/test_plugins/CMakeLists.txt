# Plugin libraries for tests/core/test_plugin_loading.cc: one good plugin and
# several deliberately broken ones. Each lands in its own folder
# ${CMAKE_BINARY_DIR}/test_plugins/<case>/, never in the build's plugin folder
# (so the normal search path never sees them), and none is installed.
set(MYODEM_TEST_PLUGIN_ROOT ${CMAKE_BINARY_DIR}/test_plugins)

# myodem_test_plugin(<target> <case> <output name> SOURCES ... [SDK])
function(myodem_test_plugin target case output)
  cmake_parse_arguments(ARG "SDK" "" "SOURCES" ${ARGN})
  add_library(${target} MODULE ${ARG_SOURCES})
  if(ARG_SDK)
    target_link_libraries(${target} PRIVATE myodem_sdk)
  endif()
  target_compile_features(${target} PRIVATE cxx_std_20)
  set_target_properties(${target} PROPERTIES
    PREFIX "" OUTPUT_NAME "${output}"
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${MYODEM_TEST_PLUGIN_ROOT}/${case})
endfunction()

# a valid plugin: ConstantForce
myodem_test_plugin(myodem_test_plugin_good good ConstantForce SOURCES constant_force.cc SDK)
# a plain shared library with one function and no entry point
myodem_test_plugin(myodem_test_plugin_no_entry no_entry plain SOURCES plain.cc)
# an entry point written by hand that reports another SDK ABI version
myodem_test_plugin(myodem_test_plugin_abi abi abi_mismatch SOURCES abi_mismatch.cc SDK)
# registers a second plugin named BondSpring
myodem_test_plugin(myodem_test_plugin_duplicate duplicate duplicate_bondspring SOURCES duplicate.cc SDK)
# references a function that no library defines: dlopen(RTLD_NOW) fails
myodem_test_plugin(myodem_test_plugin_unresolved unresolved unresolved SOURCES unresolved.cc SDK)
target_link_options(myodem_test_plugin_unresolved PRIVATE -Wl,--unresolved-symbols=ignore-all)

# throws in init or in the force phase (an Error, a std::exception, an int, in run_tasks)
myodem_test_plugin(myodem_test_plugin_throwing throwing Throwing SOURCES throwing.cc SDK)
# its registration function throws
myodem_test_plugin(myodem_test_plugin_throwing_registration throwing_registration throwing_registration
                   SOURCES throwing_registration.cc SDK)
# a wrong parameter table, four ways: bad_table_1 .. bad_table_4
foreach(bad 1 2 3 4)
  myodem_test_plugin(myodem_test_plugin_bad_table_${bad} bad_table_${bad} BadTable SOURCES bad_table.cc SDK)
  target_compile_definitions(myodem_test_plugin_bad_table_${bad} PRIVATE MYODEM_BAD_TABLE=${bad})
  list(APPEND MYODEM_BAD_TABLE_TARGETS myodem_test_plugin_bad_table_${bad})
endforeach()

add_custom_target(myodem_test_plugins DEPENDS ${MYODEM_BAD_TABLE_TARGETS}
  myodem_test_plugin_good myodem_test_plugin_no_entry myodem_test_plugin_abi
  myodem_test_plugin_duplicate myodem_test_plugin_unresolved myodem_test_plugin_throwing
  myodem_test_plugin_throwing_registration)
set(MYODEM_TEST_PLUGIN_ROOT ${MYODEM_TEST_PLUGIN_ROOT} PARENT_SCOPE)
