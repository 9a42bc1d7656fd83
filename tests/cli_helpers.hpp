// Helpers for tests that run the real settle executable.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace settle_test {

struct Out {
  int code;
  std::string text;  // stdout and stderr together
};

inline Out sh(const std::string& cmd) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string text;
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) text += buf;
  const int st = p ? pclose(p) : -1;
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, text};
}

inline std::string bin() { return SETTLE_BINARY; }
inline std::string scen(const char* n) { return std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/" + n + ".toml"; }

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace settle_test
