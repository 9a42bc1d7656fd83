// libFuzzer target: any text given to the campaign loader (settle campaign FILE) either loads or
// throws InputError with a one-line message (fuzz_files.hpp says how the file is laid out).
#include "campaign/spec.hpp"
#include "fuzz_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = settle_fuzz::write_input("campaigns", "fuzz.toml", data, size);
  try {
    (void)settle::campaign::load_spec(path);
  } catch (const settle::data::InputError& e) {
    settle_fuzz::one_line(e.what());
  }
  return 0;
}
