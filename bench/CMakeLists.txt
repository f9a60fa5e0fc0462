# Kernel benchmarks: one lattice time step (clear forces + BondSpring kernel +
# symplectic Euler) on the BuildLattice lattice in plain arrays. See README.md.
#
# Builds inside the myodem tree (MYODEM_BUILD_BENCH) or on its own:
#   cmake -S bench -B /tmp/benchbuild -G Ninja && ninja -C /tmp/benchbuild
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.22)
  project(myodem_bench LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
  get_filename_component(MYODEM_ROOT ${CMAKE_CURRENT_SOURCE_DIR} DIRECTORY)
else()
  set(MYODEM_ROOT ${PROJECT_SOURCE_DIR})
endif()

find_package(benchmark REQUIRED)

# -march=native makes the numbers machine-specific: off by default
option(MYODEM_BENCH_NATIVE "Compile the benchmarks with -march=native" OFF)

# header-only use of the SDK (myodem::Index) and of the plugin kernels
add_library(myodem_bench_kernels INTERFACE)
target_include_directories(myodem_bench_kernels INTERFACE
  ${MYODEM_ROOT}/core/include ${MYODEM_ROOT}/plugins ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(myodem_bench_kernels INTERFACE cxx_std_20)
target_compile_options(myodem_bench_kernels INTERFACE -O3 -fno-math-errno -ffp-contract=off
  $<$<BOOL:${MYODEM_BENCH_NATIVE}>:-march=native>)

add_executable(bond_kernel_bench bond_kernel_bench.cc)
target_link_libraries(bond_kernel_bench PRIVATE myodem_bench_kernels benchmark::benchmark)

add_executable(myodem_bench_step myodem_bench_step.cc)
target_link_libraries(myodem_bench_step PRIVATE myodem_bench_kernels)

# the shipped kernel against a write-once (CSR) layout (README.md, section 2)
add_executable(layout_compare layout_compare.cc)
target_link_libraries(layout_compare PRIVATE myodem_bench_kernels)

# what a 2-thread loop costs against a serial one, through the host's pool
# and through OpenMP (README.md, "Threads inside a run")
find_package(OpenMP REQUIRED)
add_executable(region_cost region_cost.cc)
target_link_libraries(region_cost PRIVATE myodem_sdk OpenMP::OpenMP_CXX)
target_compile_options(region_cost PRIVATE -O2)
