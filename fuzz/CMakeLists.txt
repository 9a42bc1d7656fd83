# libFuzzer targets: the scenario loader and the HDF5 reader (issue 6). tools/fuzz.sh runs
# each for a bounded time on the seed corpora in fuzz/corpus/.
foreach(target fuzz_scenario fuzz_hdf5)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE settle_data)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
