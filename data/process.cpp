#include "data/process.hpp"

#include <pthread.h>
#include <signal.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <string>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <stdexcept>

namespace settle::data {

namespace {

// A program to start, everything built before fork(): the child of a multithreaded process (the
// reproduction renders figures from background threads) calls only async-signal-safe functions
// (dup2, close, execve, _exit) before exec.
struct Launch {
  std::string program;
  std::vector<std::string> env_text;
  std::vector<char*> args, envp;
  explicit Launch(const std::vector<std::string>& argv) {
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    // The figure processes run beside simulations: one BLAS thread each. numpy's OpenBLAS
    // otherwise starts a thread per core that spins in sched_yield between calls, and a plot
    // job then costs 5.1 s of CPU instead of 2.9 s (measured on Case 2's report figures), taken
    // from the simulations on the other core. OpenBLAS reads OPENBLAS_NUM_THREADS before
    // OMP_NUM_THREADS: a user's value of either is kept by setting neither.
    for (char** e = environ; *e; ++e) env_text.emplace_back(*e);
    if (!std::getenv("OPENBLAS_NUM_THREADS") && !std::getenv("OMP_NUM_THREADS"))
      for (const char* kv : {"OPENBLAS_NUM_THREADS=1", "OMP_NUM_THREADS=1"}) env_text.emplace_back(kv);
    for (auto& e : env_text) envp.push_back(e.data());
    envp.push_back(nullptr);
    // The program's path is resolved here: the child calls execve, which is async-signal-safe,
    // where execvp's PATH search is not.
    program = argv.empty() ? std::string() : argv[0];
    if (program.find('/') != std::string::npos) return;
    const char* path = std::getenv("PATH");
    const std::string dirs = path ? path : "/usr/local/bin:/usr/bin:/bin";
    for (std::size_t at = 0; at <= dirs.size();) {
      const std::size_t end = std::min(dirs.find(':', at), dirs.size());
      const std::string cand = (end > at ? dirs.substr(at, end - at) : std::string(".")) + "/" + argv[0];
      if (access(cand.c_str(), X_OK) == 0) {
        program = cand;
        return;
      }
      at = end + 1;
    }
  }
  // Start it with `in` as its stdin (-1: inherited) and `out` as its stdout and stderr; -1 when
  // fork fails. The pipes are close-on-exec, so that a child forked by another thread does not
  // hold them open (dup2 clears the flag on this child's own copies).
  pid_t start(int in, int out, const int* close_in_child, int n_close) {
    const pid_t pid = fork();
    if (pid == 0) {
      if (in >= 0) dup2(in, STDIN_FILENO);
      dup2(out, STDOUT_FILENO);
      dup2(out, STDERR_FILENO);
      for (int k = 0; k < n_close; ++k) close(close_in_child[k]);
      execve(program.c_str(), args.data(), envp.data());
      _exit(127);
    }
    return pid;
  }
};

int wait_status(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

int run_capture(const std::vector<std::string>& argv, std::string* out) {
  Launch l(argv);
  int pipefd[2];
  if (pipe2(pipefd, O_CLOEXEC) != 0) return -1;
  const pid_t pid = l.start(-1, pipefd[1], pipefd, 2);
  close(pipefd[1]);
  if (pid < 0) {
    close(pipefd[0]);
    return -1;
  }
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
  return wait_status(pid);
}

// --- JobServer ---------------------------------------------------------------------------

namespace {
constexpr const char* kDone = "\x1esettle-job-done ";
}  // namespace

JobServer::JobServer(std::vector<std::string> argv) : argv_(std::move(argv)) {}

JobServer::~JobServer() { stop(); }

void JobServer::stop() {
  if (pid_ <= 0) return;
  close(in_);  // end of its input: the server returns
  close(out_);
  wait_status(pid_);
  pid_ = -1;
}

bool JobServer::start() {
  Launch l(argv_);
  int to[2], from[2];
  if (pipe2(to, O_CLOEXEC) != 0) return false;
  if (pipe2(from, O_CLOEXEC) != 0) {
    close(to[0]);
    close(to[1]);
    return false;
  }
  const int both[4] = {to[0], to[1], from[0], from[1]};
  pid_ = l.start(to[0], from[1], both, 4);
  close(to[0]);
  close(from[1]);
  if (pid_ < 0) {
    close(to[1]);
    close(from[0]);
    return false;
  }
  in_ = to[1];
  out_ = from[0];
  return true;
}

namespace {
// write() without SIGPIPE when the server has gone: the signal is blocked in this thread for
// the call, and one it raised is taken before the mask is restored.
bool write_all(int fd, const std::string& s) {
  sigset_t pipe_set, old;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old);
  bool ok = true;
  for (std::size_t at = 0; at < s.size();) {
    const ssize_t n = write(fd, s.data() + at, s.size() - at);
    if (n < 0) {
      if (errno == EINTR) continue;
      ok = false;
      break;
    }
    at += static_cast<std::size_t>(n);
  }
  if (!ok && errno == EPIPE) {
    const timespec zero{0, 0};
    sigtimedwait(&pipe_set, nullptr, &zero);
  }
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  return ok;
}

}  // namespace

int JobServer::run(const std::vector<std::string>& args, std::string* out) {
  std::string line;
  try {
    line = nlohmann::json(args).dump() + "\n";
  } catch (const nlohmann::json::exception&) {  // an argument that is not UTF-8: run it alone
    return -1;
  }
  if (pid_ <= 0 && !start()) return -1;
  if (!write_all(in_, line)) {
    stop();
    return -1;
  }
  // Its output up to the line that ends the job.
  std::string got;
  char buf[4096];
  for (;;) {
    const std::size_t end = got.find(kDone);
    if (end != std::string::npos) {
      const std::size_t eol = got.find('\n', end);
      if (eol != std::string::npos) {
        *out += got.substr(0, end);
        const int rc = std::atoi(got.c_str() + end + std::char_traits<char>::length(kDone));
        if (eol + 1 != got.size()) {  // output after the end of a job: the protocol broke
          stop();
          return -1;
        }
        return rc;
      }
    }
    const ssize_t n = read(out_, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {  // the server has gone
      *out += got;
      stop();
      return -1;
    }
    got.append(buf, static_cast<std::size_t>(n));
  }
}

struct JobPool::Impl {
  std::vector<std::string> server_argv, oneshot_argv;
  std::mutex mu;
  std::vector<std::unique_ptr<JobServer>> idle;
  bool servers_work = true;  // false once a server failed: every job runs alone from then on
};

JobPool::JobPool(std::vector<std::string> server_argv, std::vector<std::string> oneshot_argv)
    : impl_(new Impl{std::move(server_argv), std::move(oneshot_argv), {}, {}, true}) {}

JobPool::~JobPool() = default;

int JobPool::run(const std::vector<std::string>& args, std::string* out) {
  std::unique_ptr<JobServer> server;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    if (impl_->servers_work) {
      if (impl_->idle.empty()) {
        server = std::make_unique<JobServer>(impl_->server_argv);
      } else {
        server = std::move(impl_->idle.back());
        impl_->idle.pop_back();
      }
    }
  }
  if (server) {
    std::string got;
    const int rc = server->run(args, &got);
    if (rc >= 0) {
      *out += got;
      std::lock_guard<std::mutex> lock(impl_->mu);
      impl_->idle.push_back(std::move(server));
      return rc;
    }
    std::lock_guard<std::mutex> lock(impl_->mu);
    impl_->servers_work = false;
  }
  std::vector<std::string> argv = impl_->oneshot_argv;
  argv.insert(argv.end(), args.begin(), args.end());
  return run_capture(argv, out);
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

std::string beside_output_problem(const std::string& path, const std::string& marker) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(path, ec);
  if (!fs::exists(st)) return "";
  if (!fs::is_regular_file(fs::status(path, ec))) return fmt::format("{} exists and is not a regular file", path);
  std::string head(marker.size(), '\0');
  std::ifstream in(path, std::ios::binary);
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  if (!in || head != marker)
    return fmt::format("{} exists and is not settle's (it does not begin \"{}\"); settle replaces only its own earlier "
                       "output: remove it or choose another name", path, marker);
  return "";
}

double physical_memory_mb() {
  const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && size > 0 ? static_cast<double>(pages) * static_cast<double>(size) / (1024.0 * 1024.0) : 0.0;
}

std::string output_path_problem(const std::string& out_path, const std::string& input, const std::string& input_noun,
                                const std::string& own_format) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path out(out_path);
  const fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (fs::is_directory(out, ec)) return "is a directory";
  if (!fs::is_directory(dir, ec)) return "its directory " + dir.string() + " does not exist";
  const fs::file_status st = fs::symlink_status(out, ec);
  if (!fs::exists(st)) return "";
  if (fs::equivalent(out, input, ec)) return "is the " + input_noun + " file itself";
  if (!fs::is_regular_file(fs::status(out, ec))) return "exists and is not a regular file";
  const std::string found = settle_file_format(out_path);
  if (found != own_format)
    return fmt::format("exists and is not a {} file ({}); settle replaces only its own earlier output of that kind: "
                       "remove it or choose another name", own_format, found.empty() ? "not a settle HDF5 file" : "it is a " + found + " file");
  return "";
}

}  // namespace settle::data
