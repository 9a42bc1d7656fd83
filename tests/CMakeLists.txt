find_package(GTest REQUIRED)
# Debian's python3 (with python3-h5py), not whatever python3 comes first on PATH.
set(SETTLE_PYTHON3 "/usr/bin/python3" CACHE FILEPATH "python3 with h5py and matplotlib")

# Core tests need only the solver and models; the others the whole library.
function(settle_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SETTLE_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                             SETTLE_BINARY="$<TARGET_FILE:settle>"
                                             SETTLE_PYTHON3="${SETTLE_PYTHON3}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()
include(GoogleTest)

settle_test(test_models SOURCES test_functions.cpp test_arm.cpp LIBS settle_models)
settle_test(test_solver SOURCES test_approach.cpp test_solver.cpp LIBS settle_models)
settle_test(test_data SOURCES test_scenario.cpp test_h5io.cpp test_registry.cpp LIBS settle_data nlohmann_json::nlohmann_json)
settle_test(test_paper SOURCES test_paper.cpp test_cli.cpp test_loop.cpp test_baselines.cpp LIBS settle_data)
settle_test(test_bad_input SOURCES test_bad_input.cpp test_golden.cpp LIBS settle_data)
settle_test(test_sliding SOURCES test_sliding.cpp LIBS settle_data)
settle_test(test_verify SOURCES test_verify.cpp test_reproduce.cpp LIBS nlohmann_json::nlohmann_json settle_solver)
settle_test(test_tuning SOURCES test_tuning.cpp LIBS settle_tuning)
settle_test(test_urdf SOURCES test_urdf.cpp LIBS settle_data)

# Controller plugins: the example of examples/computed_torque, built here as it would be
# against the installed package, and plugins that fail in each documented way.
settle_add_plugin(computed_torque ${CMAKE_SOURCE_DIR}/examples/computed_torque/computed_torque.cpp)
set(SETTLE_BAD_PLUGINS "")
foreach(bad ABI NOT_A_PLUGIN DECLARE_THROWS NAME FACTORY_THROWS COMMAND_THROWS COMMAND_THROWS_AT_START)
  string(TOLOWER ${bad} low)
  settle_add_plugin(bad_${low} plugins/bad_plugins.cpp)
  target_compile_definitions(bad_${low} PRIVATE BAD_${bad})
  list(APPEND SETTLE_BAD_PLUGINS bad_${low})
endforeach()
settle_test(test_plugin SOURCES test_plugin.cpp LIBS settle_data)
add_dependencies(test_plugin computed_torque ${SETTLE_BAD_PLUGINS})
target_compile_definitions(test_plugin PRIVATE SETTLE_PLUGIN_DIR="${CMAKE_CURRENT_BINARY_DIR}")

# The installed package, used with the source and build trees out of reach (tools/test_install.sh).
# (Not in the sanitizer build: a plugin built against its installed, instrumented libraries
# would need the sanitizer's flags, which the package does not carry.)
if(NOT SETTLE_SANITIZE)
  add_test(NAME install.PrefixRunsWithoutTheSourceTree COMMAND ${CMAKE_SOURCE_DIR}/tools/test_install.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(install.PrefixRunsWithoutTheSourceTree PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
endif()

# The Python module under Debian's python3, and the notebook-style example that plots a run.
if(SETTLE_BUILD_PYTHON)
  add_test(NAME python.Module COMMAND ${SETTLE_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/test_python.py ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  add_test(NAME python.NotebookExamplePlotsARun
           COMMAND ${SETTLE_PYTHON3} ${CMAKE_SOURCE_DIR}/examples/python/notebook.py ${CMAKE_CURRENT_BINARY_DIR}/notebook.png)
  set_tests_properties(python.Module python.NotebookExamplePlotsARun PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MPLBACKEND=Agg" TIMEOUT 300)
endif()
settle_test(test_checks SOURCES test_checks.cpp LIBS settle_verify)
settle_test(test_reproduce_lib SOURCES test_reproduce_lib.cpp LIBS settle_verify)
settle_test(test_campaign SOURCES test_campaign.cpp LIBS settle_campaign)
add_dependencies(test_campaign settle)
settle_test(test_hardening SOURCES test_hardening.cpp LIBS settle_data)
add_dependencies(test_hardening settle)
# The benchmarks' lean peer against settle's closed loop (bench/lean_case1.hpp).
find_package(Boost 1.74 REQUIRED)
settle_test(test_peer SOURCES test_peer.cpp LIBS settle_data Boost::headers)
