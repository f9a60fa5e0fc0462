cmake_minimum_required(VERSION 3.22)
project(myodem VERSION 0.1.0 LANGUAGES CXX)

# myodem: a DEM host (core/) and the plugins that model the active
# muscle-tendon complex (plugins/). See README.md.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MYODEM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MYODEM_BUILD_BENCH "Build the Google Benchmark kernels" ON)

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

# where everything lands in the build tree
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(MYODEM_PLUGIN_OUTPUT_DIR ${CMAKE_BINARY_DIR}/plugins)
set(MYODEM_INSTALL_PLUGIN_DIR ${CMAKE_INSTALL_LIBDIR}/myodem/plugins)

find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
find_package(LibXml2 REQUIRED)
find_package(muparser REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Boost REQUIRED)
# the host's worker threads (core/src/parallel.cc)
set(THREADS_PREFER_PTHREAD_FLAG ON)
find_package(Threads REQUIRED)

# kernels: no errno from sqrt so the arithmetic can vectorise; no FMA
# contraction (with -march=native or -mfma GCC would fuse a * b + c in some
# loops and not others: the scalar and vector kernels would round apart)
set(MYODEM_KERNEL_FLAGS -fno-math-errno -ffp-contract=off)

include(MyodemPlugin)

add_subdirectory(core)
add_subdirectory(plugins)

if(MYODEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MYODEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# the installed SDK: headers, libmyodem, the cmake package
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/myodemConfig.cmake.in
  ${CMAKE_BINARY_DIR}/myodemConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/myodem)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/myodemConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/myodemConfig.cmake
              ${CMAKE_BINARY_DIR}/myodemConfigVersion.cmake
              cmake/MyodemPlugin.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/myodem)
install(EXPORT myodemTargets NAMESPACE myodem::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/myodem)
