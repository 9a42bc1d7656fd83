// libFuzzer target: any file given to settle's HDF5 readers (the run file's read_hdf5, the
// tuning record's read_record behind `settle tune --resume`, the campaign file's read_file
// behind `settle campaign --resume` and `merge`) is read or rejected with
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

#include "campaign/run.hpp"
#include "data/h5base.hpp"
#include "data/run.hpp"
#include "tuning/history.hpp"

namespace {

// Open HDF5 identifiers of every kind settle opens (files, groups, datasets, attributes,
// dataspaces, datatypes, property lists). Predefined types and default lists count too, so
// the harness compares against the count before the first input.
std::size_t open_ids() {
  std::size_t n = 0;
  for (H5I_type_t t : {H5I_FILE, H5I_GROUP, H5I_DATASET, H5I_ATTR, H5I_DATASPACE, H5I_DATATYPE,
                       H5I_GENPROP_LST}) {
    hsize_t k = 0;
    if (H5Inmembers(t, &k) >= 0) n += static_cast<std::size_t>(k);
  }
  return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/settle_fuzz_" + std::to_string(::getpid()) + ".h5";
  static const std::size_t baseline = (H5open(), settle::data::h5::silence_hdf5(), open_ids());
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f || std::fwrite(data, 1, size, f) != size || std::fclose(f) != 0) {
    std::fprintf(stderr, "fuzz_hdf5: cannot write %s\n", path.c_str());
    std::abort();
  }
  try {
    (void)settle::data::read_hdf5(path);
  } catch (const settle::data::InputError&) {
  }
  try {
    (void)settle::tuning::read_record(path);
  } catch (const settle::data::InputError&) {
  }
  try {
    (void)settle::campaign::read_file(path);
  } catch (const settle::data::InputError&) {
  }
  std::remove(path.c_str());
  if (open_ids() != baseline) {
    std::fprintf(stderr, "fuzz_hdf5: an HDF5 identifier was left open (%zu, before %zu)\n", open_ids(), baseline);
    std::abort();
  }
  return 0;
}
