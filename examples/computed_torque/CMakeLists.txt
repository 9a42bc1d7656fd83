# A settle controller plugin, built against the installed package:
#   cmake -S examples/computed_torque -B build-ct -DCMAKE_PREFIX_PATH=/path/to/prefix
#   cmake --build build-ct
#   settle simulate --plugin build-ct/libcomputed_torque.so examples/computed_torque/computed_torque.toml
cmake_minimum_required(VERSION 3.20)
project(settle_computed_torque LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(settle CONFIG REQUIRED)
# settle_add_plugin: a MODULE library with the settle plugin conventions (settleConfig.cmake).
settle_add_plugin(computed_torque computed_torque.cpp)
