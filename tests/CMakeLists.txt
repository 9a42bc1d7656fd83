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
settle_test(test_bad_input SOURCES test_bad_input.cpp LIBS settle_data)
settle_test(test_sliding SOURCES test_sliding.cpp LIBS settle_data)
settle_test(test_verify SOURCES test_verify.cpp test_reproduce.cpp LIBS nlohmann_json::nlohmann_json settle_solver)
settle_test(test_tuning SOURCES test_tuning.cpp LIBS settle_tuning)
