// libFuzzer target: any file given to the HDF5 run reader is read or rejected with
// InputError; nothing else (no crash, no other exception).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "data/run.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/settle_fuzz_" + std::to_string(::getpid()) + ".h5";
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  try {
    (void)settle::data::read_hdf5(path);
  } catch (const settle::data::InputError&) {
  }
  std::remove(path.c_str());
  return 0;
}
