# libFuzzer targets: the scenario loader, the HDF5 readers, and the campaign, tuning and URDF
# file loaders. tools/fuzz.sh runs
# each for a bounded time on the seed corpora in fuzz/corpus/.
add_executable(fuzz_scenario fuzz_scenario.cpp)
target_link_libraries(fuzz_scenario PRIVATE settle_data)
add_executable(fuzz_hdf5 fuzz_hdf5.cpp)
target_link_libraries(fuzz_hdf5 PRIVATE settle_campaign settle_tuning settle_data)
# The campaign, tuning and URDF file loaders (fuzz_files.hpp lays out the scratch tree).
add_executable(fuzz_campaign fuzz_campaign.cpp)
target_link_libraries(fuzz_campaign PRIVATE settle_campaign)
add_executable(fuzz_tuning fuzz_tuning.cpp)
target_link_libraries(fuzz_tuning PRIVATE settle_tuning)
add_executable(fuzz_urdf fuzz_urdf.cpp)
target_link_libraries(fuzz_urdf PRIVATE settle_models)
foreach(target fuzz_scenario fuzz_hdf5 fuzz_campaign fuzz_tuning fuzz_urdf)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
foreach(target fuzz_campaign fuzz_tuning fuzz_urdf)
  target_compile_definitions(${target} PRIVATE SETTLE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endforeach()
