# libmyodem: the host library. Its public headers (include/myodem/) are the
# plugin SDK; everything in src/ is private to the host.
add_library(myodem_sdk SHARED
  src/error.cc
  src/params.cc
  src/parallel.cc
  src/model.cc
  src/registry.cc
  src/expression.cc
  src/experiment.cc
  src/contacts.cc
  src/integrator.cc
  src/simulation.cc
  src/static_solver.cc
  src/progress.cc
  src/run_output.cc
  src/schema.cc
  src/plot.cc
  src/state_file.cc
  src/sweep.cc
  src/interrupt.cc
)
set_target_properties(myodem_sdk PROPERTIES
  OUTPUT_NAME myodem EXPORT_NAME sdk
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(myodem_sdk
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(myodem_sdk PUBLIC cxx_std_20)
target_compile_options(myodem_sdk PRIVATE ${MYODEM_KERNEL_FLAGS} -Wall -Wextra)
target_compile_definitions(myodem_sdk PRIVATE
  MYODEM_BUILD_PLUGIN_DIR="${MYODEM_PLUGIN_OUTPUT_DIR}"
  MYODEM_INSTALL_PLUGIN_DIR="${MYODEM_INSTALL_PLUGIN_DIR}"
  MYODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(myodem_sdk
  PRIVATE PkgConfig::ODE LibXml2::LibXml2 muparser::muparser CLI11::CLI11
          nlohmann_json::nlohmann_json Eigen3::Eigen ${CMAKE_DL_LIBS})
target_link_libraries(myodem_sdk PRIVATE Threads::Threads)

# a static-free view of the private headers for the tests
add_library(myodem_host_headers INTERFACE)
target_include_directories(myodem_host_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)

add_executable(myodem app/main.cc)
target_link_libraries(myodem PRIVATE myodem_sdk myodem_host_headers CLI11::CLI11)
set_target_properties(myodem PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

install(TARGETS myodem_sdk EXPORT myodemTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS myodem RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/myodem DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
