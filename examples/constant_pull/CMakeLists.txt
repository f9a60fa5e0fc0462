# An out-of-tree myodem plugin: the ConstantPull dead load.
#
#   cmake --install build --prefix ~/myodem          # once, in the myodem tree
#   cmake -S examples/constant_pull -B build-plugin -DCMAKE_PREFIX_PATH=~/myodem
#   cmake --build build-plugin                       # -> build-plugin/plugins/ConstantPull.so
#   MYODEM_PLUGIN_PATH=$PWD/build-plugin/plugins ~/myodem/bin/myodem run \
#       examples/constant_pull/fiber_creep.xml
cmake_minimum_required(VERSION 3.22)
project(constant_pull LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# myodem::sdk (headers + libmyodem) and myodem_add_plugin()
find_package(myodem 0.1 REQUIRED)

# a MODULE library ConstantPull.so in ${CMAKE_BINARY_DIR}/plugins
myodem_add_plugin(ConstantPull SOURCES constant_pull.cc)
