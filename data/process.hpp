// settle/data: the programs settle runs (the Python figure scripts) and the shipped files it reads.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace settle::data {

// Run argv (no shell), capturing stdout and stderr together. Returns the exit status, or -1
// when the program could not be started.
int run_capture(const std::vector<std::string>& argv, std::string* out);

// A long-lived process that runs jobs one after another: a figure script's `--serve` mode, which
// saves starting Python and importing matplotlib, numpy and h5py for every figure job (0.65 s
// each on this machine). A job is its argument vector, written as one JSON array on a line; its
// output runs to a line "\x1esettle-job-done RC". Started at the first job; its input is closed
// (and it is waited for) when the object goes. Not thread-safe: one job at a time (JobPool).
class JobServer {
 public:
  explicit JobServer(std::vector<std::string> argv);
  ~JobServer();
  JobServer(const JobServer&) = delete;
  JobServer& operator=(const JobServer&) = delete;
  // The job's exit status, its output appended to `out`; -1 when the server could not be
  // started or has gone (it is then stopped; the next job starts it again).
  int run(const std::vector<std::string>& args, std::string* out);

 private:
  bool start();
  void stop();
  std::vector<std::string> argv_;
  int pid_ = -1, in_ = -1, out_ = -1;
};

// Jobs of one program over servers (`server_argv`, each running one job at a time: as many
// servers as jobs run at once), or, when a server fails, as a process of their own
// (`oneshot_argv` + args, run_capture). Thread-safe.
class JobPool {
 public:
  JobPool(std::vector<std::string> server_argv, std::vector<std::string> oneshot_argv);
  ~JobPool();
  int run(const std::vector<std::string>& args, std::string* out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The interpreter with h5py and matplotlib: $SETTLE_PYTHON3, else /usr/bin/python3 (Debian's,
// where python3-h5py and python3-matplotlib install), else python3 on the PATH.
std::string python3();

// The directory of settle's shipped files (tools/, data/scenarios/, data/tuning/):
// $SETTLE_DATA_DIR, else the installed PREFIX/share/settle beside the executable's bin/, else
// (the executable of the build tree) the source tree. Throws std::runtime_error when none is.
std::string shipped_dir();
// A script of tools/: $<env_name> when set, else shipped_dir()/tools/<file>.
std::string tool_script(const char* env_name, const std::string& file);

// The figures a plot script reported: every "wrote PATH.png" line of its output whose
// PATH.svg exists too (the scripts write each figure as PNG and SVG).
std::vector<std::string> written_figures(const std::string& out);

// Why an output file cannot be written at `out` ("" when it can): it is a directory, its
// directory does not exist, it is the input file itself (`input_noun`, e.g. "scenario"), or
// it exists and is not settle's own output of the kind it would be replaced with (an HDF5
// file whose root attribute `format` is `own_format`, e.g. "settle-run"). Checked before any
// work is spent on the output: settle replaces nothing but its own earlier output.
std::string output_path_problem(const std::string& out, const std::string& input, const std::string& input_noun,
                                const std::string& own_format);

// Why a text file that settle writes beside its main output (tune's STEM.best.toml and
// STEM.summary.md, falsify's STEM.counterexample.toml) cannot replace what is at `path` ("" when
// it can): it exists and is not a regular file, or does not begin with `marker`, the start of
// what settle writes there. Checked before any work, as output_path_problem.
std::string beside_output_problem(const std::string& path, const std::string& marker);

// The root attribute `format` of a settle HDF5 file ("settle-run", "settle-tune",
// "settle-campaign", ...); "" for anything else (no file, not HDF5, no such attribute).
std::string settle_file_format(const std::string& path);

// This machine's physical memory [MiB] (0 when unknown).
double physical_memory_mb();

// The last non-empty line of a program's output (for one-line error messages).
std::string last_line(const std::string& out);

}  // namespace settle::data
