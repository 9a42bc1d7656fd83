// Helpers for tests that run the real settle executable.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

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

// Run settle with `args` (output discarded), send `sig` after `after_ms`, and return its exit
// status (-1 when it did not exit normally).
inline int run_interrupted(const std::vector<std::string>& args, int after_ms, int sig = SIGINT) {
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    std::vector<char*> argv = {const_cast<char*>(SETTLE_BINARY)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    freopen("/dev/null", "w", stdout);
    freopen("/dev/null", "w", stderr);
    execv(SETTLE_BINARY, argv.data());
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(after_ms));
  kill(pid, sig);
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// This test process's own scratch directory (settle_test_<stem>_<pid> in the temporary
// directory), made on first use and removed with everything in it when the process exits.
inline const std::filesystem::path& scratch_dir(const std::string& stem) {
  struct Dir {
    std::filesystem::path path;
    explicit Dir(const std::string& s)
        : path(std::filesystem::temp_directory_path() / ("settle_test_" + s + "_" + std::to_string(::getpid()))) {
      std::filesystem::remove_all(path);
      std::filesystem::create_directories(path);
    }
    ~Dir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Dir d(stem);
  return d.path;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace settle_test
