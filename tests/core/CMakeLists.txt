# core tests: the host (XML reader and its errors, plugin loading, the CLI,
# determinism). The broken and good test plugins of tests/test_plugins/ are
# built into ${CMAKE_BINARY_DIR}/test_plugins/<case>/.
add_subdirectory(../test_plugins ${CMAKE_CURRENT_BINARY_DIR}/test_plugins)

myodem_add_test(test_xml_errors SOURCES test_xml_errors.cc LABELS core)
target_link_libraries(test_xml_errors PRIVATE nlohmann_json::nlohmann_json)

myodem_add_test(test_plugin_loading SOURCES test_plugin_loading.cc LABELS core)
add_dependencies(test_plugin_loading myodem_test_plugins)
target_compile_definitions(test_plugin_loading PRIVATE
  MYODEM_TEST_PLUGIN_ROOT="${MYODEM_TEST_PLUGIN_ROOT}")

myodem_add_test(test_cli SOURCES test_cli.cc LABELS core)
target_link_libraries(test_cli PRIVATE LibXml2::LibXml2)
add_dependencies(test_cli myodem_test_plugins)
target_compile_definitions(test_cli PRIVATE MYODEM_TEST_PLUGIN_ROOT="${MYODEM_TEST_PLUGIN_ROOT}")

myodem_add_test(test_determinism SOURCES test_determinism.cc LABELS core)

myodem_add_test(test_sweep SOURCES test_sweep.cc LABELS core)
target_link_libraries(test_sweep PRIVATE nlohmann_json::nlohmann_json)

myodem_add_test(test_integrator SOURCES test_integrator.cc LABELS core)
target_include_directories(test_integrator PRIVATE ${PROJECT_SOURCE_DIR}/core/src)

myodem_add_test(test_parallel SOURCES test_parallel.cc LABELS core)
