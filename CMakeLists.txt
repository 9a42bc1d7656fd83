cmake_minimum_required(VERSION 3.20)
project(settle VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2")
# The libraries go into controller plugins and the Python module (shared objects) as well as
# the executable: position-independent, without interposition so calls inside a library stay
# direct.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)
include(GNUInstallDirs)
set(SETTLE_INCLUDE_INSTALL ${CMAKE_INSTALL_INCLUDEDIR})

option(SETTLE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SETTLE_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(SETTLE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SETTLE_FUZZ "Build the libFuzzer targets (clang only)" OFF)

if(SETTLE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -O1 -g)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SETTLE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SETTLE_FUZZ needs clang (CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(SUNDIALS REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(orocos_kdl REQUIRED)   # liborocos-kdl-dev: no imported target, the library orocos-kdl
find_package(urdfdom REQUIRED)      # liburdfdom-dev (urdfdom::urdfdom_model; console_bridge with it)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(Ceres REQUIRED)
find_package(NLopt REQUIRED)
find_package(Boost 1.74 REQUIRED)   # libboost-dev: Boost.Random (sampling), Boost.Math (statistics)
find_package(MPI REQUIRED COMPONENTS C)  # libopenmpi-dev: campaigns over ranks (campaign/mpi.cpp)

# Version and git revision, recorded in every HDF5 file; the revision is read at every build.
set(SETTLE_REV_CPP ${CMAKE_BINARY_DIR}/generated/git_revision.cpp)
add_custom_target(settle_git_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${SETTLE_REV_CPP}
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${SETTLE_REV_CPP}
  COMMENT "git revision")

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# solver/: the hybrid integrator over CVODES and ARKODE. Knows nothing about robots.
add_library(settle_solver STATIC
  solver/hybrid.cpp
  solver/recorder.cpp
  solver/sliding.cpp
  solver/driver.cpp
  solver/cvodes_driver.cpp
  solver/arkode_driver.cpp
  solver/fixed_step.cpp)
target_include_directories(settle_solver PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}> $<INSTALL_INTERFACE:${SETTLE_INCLUDE_INSTALL}/settle>)
target_link_libraries(settle_solver PUBLIC
  SUNDIALS::cvodes_shared SUNDIALS::arkode_shared SUNDIALS::nvecserial_shared
  SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared
  SUNDIALS::sunnonlinsolfixedpoint_shared SUNDIALS::sunlinsolspgmr_shared Eigen3::Eigen)

# models/: plant, references, disturbances, controllers, closed loops.
# Every controller is one file of models/controllers/ and one line of its list.hpp.
file(GLOB SETTLE_CONTROLLERS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/models/controllers/*.cpp)
add_library(settle_models STATIC
  models/arm.cpp
  models/signals.cpp
  models/registry.cpp
  models/plants.cpp
  models/urdf_arm.cpp
  models/closed_loop.cpp
  models/approach_law.cpp
  ${SETTLE_CONTROLLERS})
target_include_directories(settle_models PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}> $<INSTALL_INTERFACE:${SETTLE_INCLUDE_INSTALL}/settle>)
target_link_libraries(settle_models PUBLIC settle_solver Eigen3::Eigen fmt::fmt)
# Any serial arm from URDF (models/urdf_arm.cpp): urdfdom parses, Orocos KDL gives the dynamics.
target_link_libraries(settle_models PRIVATE orocos-kdl urdfdom::urdfdom_model console_bridge)

# data/: scenario schema, loader and validator, HDF5 writer and reader.
add_library(settle_data STATIC
  data/scenario.cpp
  data/h5io.cpp
  data/h5base.cpp
  data/files.cpp
  data/plugins.cpp
  data/run.cpp
  data/process.cpp
  data/toml_file.cpp
  ${SETTLE_REV_CPP})
add_dependencies(settle_data settle_git_revision)
target_include_directories(settle_data PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}> $<INSTALL_INTERFACE:${SETTLE_INCLUDE_INSTALL}/settle>)
target_link_libraries(settle_data PUBLIC settle_models tomlplusplus::tomlplusplus fmt::fmt HDF5::HDF5 ${CMAKE_DL_LIBS}
                                  PRIVATE nlohmann_json::nlohmann_json)
# Where settle finds its shipped files (tools/, data/scenarios/, data/tuning/): installed, the
# share/settle beside its bin/; in the build tree (the executable in CMAKE_BINARY_DIR), the
# source tree (data/process.cpp).
target_compile_definitions(settle_data PRIVATE SETTLE_SOURCE_DIR="${CMAKE_SOURCE_DIR}" SETTLE_BUILD_DIR="${CMAKE_BINARY_DIR}"
                                              SETTLE_DATA_INSTALL="${CMAKE_INSTALL_DATADIR}/settle")

# verify/: the design-claim checks and their reports (settle verify).
add_library(settle_verify STATIC
  verify/verify.cpp
  verify/checks.cpp
  verify/reproduce.cpp
  verify/outputs.cpp
  verify/view.cpp
  verify/report.cpp)
target_include_directories(settle_verify PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}> $<INSTALL_INTERFACE:${SETTLE_INCLUDE_INSTALL}/settle>)
target_link_libraries(settle_verify PUBLIC settle_data nlohmann_json::nlohmann_json Threads::Threads)

# tuning/: gain auto-tuning over the simulations (settle tune): NLopt and Ceres.
add_library(settle_tuning STATIC
  tuning/spec.cpp
  tuning/evaluate.cpp
  tuning/optimize.cpp
  tuning/history.cpp)
target_include_directories(settle_tuning PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}> $<INSTALL_INTERFACE:${SETTLE_INCLUDE_INSTALL}/settle>)
target_link_libraries(settle_tuning PUBLIC settle_verify Ceres::ceres NLopt::nlopt Threads::Threads)

# campaign/: claims over sets of uncertain inputs (settle campaign; docs/campaign.md).
add_library(settle_campaign STATIC
  campaign/spec.cpp
  campaign/sampling.cpp
  campaign/run.cpp
  campaign/file.cpp
  campaign/falsify.cpp
  campaign/mpi.cpp)
target_include_directories(settle_campaign PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}> $<INSTALL_INTERFACE:${SETTLE_INCLUDE_INSTALL}/settle>)
target_link_libraries(settle_campaign PUBLIC settle_tuning settle_verify Boost::headers Threads::Threads PRIVATE MPI::MPI_C NLopt::nlopt)

if(SETTLE_FUZZ)
  add_subdirectory(fuzz)
endif()

# python/: the module `settle` for Debian's python3 (pybind11; docs/python.md).
option(SETTLE_BUILD_PYTHON "Build the Python module (pybind11)" ON)
if(SETTLE_BUILD_PYTHON)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the python3 the module is built for (Debian's)")
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(settle_python python/settle_module.cpp)
  set_target_properties(settle_python PROPERTIES OUTPUT_NAME settle LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
  target_link_libraries(settle_python PRIVATE settle_verify)
  install(TARGETS settle_python LIBRARY DESTINATION lib/python3/dist-packages)
endif()

add_executable(settle app/main.cpp app/verify_cmd.cpp app/reproduce_cmd.cpp app/tune_cmd.cpp app/campaign_cmd.cpp)
target_link_libraries(settle PRIVATE settle_campaign settle_tuning settle_verify CLI11::CLI11 fmt::fmt)

# ---------------------------------------------------------------------------------------
# Install: the executable, the libraries with their headers and a CMake package
# (find_package(settle CONFIG) gives settle::solver, ::models, ::data, ::verify, ::tuning, ::campaign),
# the figure scripts, the shipped scenarios and tuning files, and the docs.
foreach(lib solver models data verify tuning campaign)
  set_target_properties(settle_${lib} PROPERTIES EXPORT_NAME ${lib})
endforeach()
install(TARGETS settle RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS settle_solver settle_models settle_data settle_verify settle_tuning settle_campaign EXPORT settleTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
foreach(dir solver models models/controllers data verify tuning campaign)
  file(GLOB headers ${CMAKE_SOURCE_DIR}/${dir}/*.hpp)
  install(FILES ${headers} DESTINATION ${SETTLE_INCLUDE_INSTALL}/settle/${dir})
endforeach()
file(GLOB SETTLE_TOOLS ${CMAKE_SOURCE_DIR}/tools/*.py)  # the figure and analysis scripts (not the repository's build scripts)
install(PROGRAMS ${SETTLE_TOOLS} DESTINATION ${CMAKE_INSTALL_DATADIR}/settle/tools)
install(DIRECTORY data/scenarios data/tuning data/campaigns DESTINATION ${CMAKE_INSTALL_DATADIR}/settle/data)
install(FILES verify/report.schema.json DESTINATION ${CMAKE_INSTALL_DATADIR}/settle/verify)
install(DIRECTORY examples DESTINATION ${CMAKE_INSTALL_DATADIR}/settle)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
include(CMakePackageConfigHelpers)
install(EXPORT settleTargets NAMESPACE settle:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/settle)
configure_package_config_file(cmake/settleConfig.cmake.in ${CMAKE_BINARY_DIR}/settleConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/settle)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/settleConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/settleConfig.cmake ${CMAKE_BINARY_DIR}/settleConfigVersion.cmake
              cmake/settle_plugin.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/settle)
include(cmake/settle_plugin.cmake)

if(SETTLE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SETTLE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
