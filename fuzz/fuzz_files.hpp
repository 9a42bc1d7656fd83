// The harness of the file fuzzers (campaign, tuning and URDF files): each input is written to a
// file in a scratch tree laid out as the repository's data/ (campaigns/, tuning/ and
// urdf_input/ for the input, scenarios/ and urdf/ linked to the shipped ones, never written),
// so that a seed's relative paths
// ("../scenarios/paper_case1.toml") resolve as they do for the shipped files; the loader then
// either loads it or throws its documented error with a one-line message, and nothing else (no
// crash, no other exception, no hang).
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace settle_fuzz {

// The path an input of kind `dir` ("campaigns", "tuning", "urdf_input") is written to, as `name`.
inline std::string input_path(const std::string& dir, const std::string& name) {
  namespace fs = std::filesystem;
  static const fs::path root = [] {
    const fs::path r = fs::temp_directory_path() / ("settle_fuzz_files_" + std::to_string(::getpid()));
    fs::create_directories(r / "campaigns");
    fs::create_directories(r / "tuning");
    fs::create_directories(r / "urdf_input");
    std::error_code ec;
    fs::create_directory_symlink(fs::path(SETTLE_SOURCE_DIR) / "data" / "scenarios", r / "scenarios", ec);
    fs::create_directory_symlink(fs::path(SETTLE_SOURCE_DIR) / "data" / "urdf", r / "urdf", ec);
    return r;
  }();
  return (root / dir / name).string();
}

inline std::string write_input(const std::string& dir, const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::string p = input_path(dir, name);
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p;
}

// One line, always: a message with a newline (or none at all) is a defect.
inline void one_line(const std::string& m) {
  if (m.empty() || m.find('\n') != std::string::npos) std::abort();
}

}  // namespace settle_fuzz
