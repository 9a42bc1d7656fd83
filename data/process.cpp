#include "data/process.hpp"

#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <fmt/core.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

namespace settle::data {

int run_capture(const std::vector<std::string>& argv, std::string* out) {
  // The argument vector is built before fork(): the child of a multithreaded process (the
  // reproduction renders figures from a background thread) calls only async-signal-safe
  // functions before exec.
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  // The figure processes run beside simulations: one BLAS thread each. numpy's OpenBLAS
  // otherwise starts a thread per core that spins in sched_yield between calls, and a plot job
  // then costs 5.1 s of CPU instead of 2.9 s (measured on Case 2's report figures), taken from
  // the simulations on the other core. A value the user set is kept.
  std::vector<std::string> env_text;
  for (char** e = environ; *e; ++e) env_text.emplace_back(*e);
  // (OpenBLAS reads OPENBLAS_NUM_THREADS before OMP_NUM_THREADS: a user's OMP_NUM_THREADS alone
  // is kept by setting neither.)
  if (!std::getenv("OPENBLAS_NUM_THREADS") && !std::getenv("OMP_NUM_THREADS"))
    for (const char* kv : {"OPENBLAS_NUM_THREADS=1", "OMP_NUM_THREADS=1"}) env_text.emplace_back(kv);
  std::vector<char*> envp;
  for (auto& e : env_text) envp.push_back(e.data());
  envp.push_back(nullptr);
  // The program's path is resolved here too: the child calls execve, which is
  // async-signal-safe, where execvp's PATH search is not.
  std::string program = argv.empty() ? std::string() : argv[0];
  if (program.find('/') == std::string::npos) {
    const char* path = std::getenv("PATH");
    std::string dirs = path ? path : "/usr/local/bin:/usr/bin:/bin";
    for (std::size_t at = 0; at <= dirs.size();) {
      const std::size_t end = std::min(dirs.find(':', at), dirs.size());
      const std::string cand = (end > at ? dirs.substr(at, end - at) : std::string(".")) + "/" + argv[0];
      if (access(cand.c_str(), X_OK) == 0) {
        program = cand;
        break;
      }
      at = end + 1;
    }
  }
  // Close-on-exec, so that a child forked by another thread does not hold this pipe's write
  // end open (dup2 onto stdout and stderr clears the flag for this child's own copies).
  int pipefd[2];
  if (pipe2(pipefd, O_CLOEXEC) != 0) return -1;
  const pid_t pid = fork();
  if (pid < 0) {
    close(pipefd[0]);
    close(pipefd[1]);
    return -1;
  }
  if (pid == 0) {
    dup2(pipefd[1], STDOUT_FILENO);
    dup2(pipefd[1], STDERR_FILENO);
    close(pipefd[0]);
    close(pipefd[1]);
    execve(program.c_str(), args.data(), envp.data());
    _exit(127);
  }
  close(pipefd[1]);
  char buf[4096];
  ssize_t n;
  while ((n = read(pipefd[0], buf, sizeof buf)) != 0) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    out->append(buf, static_cast<std::size_t>(n));
  }
  close(pipefd[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

namespace {
std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}
}  // namespace

std::string python3() {
  return env_or("SETTLE_PYTHON3", std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3");
}

std::string shipped_dir() {
  namespace fs = std::filesystem;
  static const std::string dir = []() -> std::string {
    if (const char* v = std::getenv("SETTLE_DATA_DIR"); v && *v) return v;
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
      // Installed: PREFIX/bin/settle beside PREFIX/share/settle.
      const fs::path share = exe.parent_path().parent_path() / SETTLE_DATA_INSTALL;
      if (fs::is_directory(share / "data" / "scenarios", ec)) return share.string();
      // The build tree's executable reads the source tree (and only that executable does).
      if (fs::equivalent(exe.parent_path(), SETTLE_BUILD_DIR, ec)) return SETTLE_SOURCE_DIR;
    }
    throw std::runtime_error(fmt::format("cannot find settle's shipped files (looked for {} beside {}; install settle with "
                                         "cmake --install, or set SETTLE_DATA_DIR)",
                                         SETTLE_DATA_INSTALL, ec ? "the executable" : exe.parent_path().string()));
  }();
  return dir;
}

std::string tool_script(const char* env_name, const std::string& file) {
  if (const char* v = std::getenv(env_name); v && *v) return v;
  return shipped_dir() + "/tools/" + file;
}

std::vector<std::string> written_figures(const std::string& out) {
  std::vector<std::string> pngs;
  std::size_t pos = 0;
  while ((pos = out.find("wrote ", pos)) != std::string::npos) {
    const auto end = out.find('\n', pos);
    const std::filesystem::path p = out.substr(pos + 6, end == std::string::npos ? std::string::npos : end - pos - 6);
    pos = end == std::string::npos ? out.size() : end;
    if (p.extension() == ".png" && std::filesystem::exists(std::filesystem::path(p).replace_extension(".svg")))
      pngs.push_back(p.string());
  }
  return pngs;
}

std::string last_line(const std::string& out) {
  const auto nl = out.find_last_not_of('\n');
  std::string last = nl == std::string::npos ? out : out.substr(0, nl + 1);
  if (const auto p = last.rfind('\n'); p != std::string::npos) last = last.substr(p + 1);
  return last;
}

std::string output_path_problem(const std::string& out_path, const std::string& input, const std::string& input_noun) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path out(out_path);
  const fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (fs::is_directory(out, ec)) return "is a directory";
  if (!fs::is_directory(dir, ec)) return "its directory " + dir.string() + " does not exist";
  if (fs::exists(out, ec) && fs::equivalent(out, input, ec)) return "is the " + input_noun + " file itself";
  return "";
}

}  // namespace settle::data
