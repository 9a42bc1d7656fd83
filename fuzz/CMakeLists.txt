# libFuzzer targets: the scenario loader and the HDF5 readers (issue 6). tools/fuzz.sh runs
# each for a bounded time on the seed corpora in fuzz/corpus/.
add_executable(fuzz_scenario fuzz_scenario.cpp)
target_link_libraries(fuzz_scenario PRIVATE settle_data)
add_executable(fuzz_hdf5 fuzz_hdf5.cpp)
target_link_libraries(fuzz_hdf5 PRIVATE settle_campaign settle_tuning settle_data)
foreach(target fuzz_scenario fuzz_hdf5)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
