// libFuzzer target: any file given to settle's HDF5 readers (the run file's read_hdf5, the
// tuning record's read_record behind `settle tune --resume`) is read or rejected with
// InputError; nothing else (no crash, no sanitizer report, no other exception), and with
// every HDF5 identifier closed again (libhdf5's own leaks on damaged files are suppressed,
// fuzz/lsan.supp, so this is what catches a handle settle forgets to close).
#include <hdf5.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "data/run.hpp"
#include "tuning/history.hpp"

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
  try {
    (void)settle::tuning::read_record(path);
  } catch (const settle::data::InputError&) {
  }
  std::remove(path.c_str());
  if (H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) != 0) {
    std::fprintf(stderr, "fuzz_hdf5: an HDF5 identifier was left open\n");
    std::abort();
  }
  return 0;
}
