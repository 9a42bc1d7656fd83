find_package(benchmark REQUIRED)
add_executable(settle_bench bench_main.cpp)
target_link_libraries(settle_bench PRIVATE settle_data benchmark::benchmark)
target_compile_definitions(settle_bench PRIVATE SETTLE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
