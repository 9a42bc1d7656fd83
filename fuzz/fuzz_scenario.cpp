// libFuzzer target: any text given to the scenario loader either loads or throws
// InputError with a one-line message; nothing else (no crash, no other exception, no hang).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "data/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto sc = settle::data::parse_scenario(text, "fuzz.toml");
    // What loads must reload from its own resolved text.
    (void)settle::data::parse_scenario(sc.resolved_toml, "resolved.toml");
  } catch (const settle::data::InputError& e) {
    const std::string m = e.what();
    if (m.empty() || m.find('\n') != std::string::npos) std::abort();  // one line, always
  }
  return 0;
}
