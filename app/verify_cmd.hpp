// settle/app: the `settle verify` command.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace settle::verify {
struct Report;
}

namespace settle::app {

struct VerifyArgs {
  std::string input;                     // scenario TOML or run HDF5
  std::string report_dir;                // "" = verify_<scenario name>
  std::vector<std::string> overrides;    // --set (scenarios only)
  std::vector<std::string> tolerances;   // --tol key=value
  bool strict = false;                   // exit 4 when a check fails
  bool figures = true;
  bool quiet = false;
  bool table = true;                     // print the terminal table and the files written
  // When set, the figures and the report files are made by the task given to it (which
  // returns the exit code that part would have), and run_verify returns once the run file is
  // written: the reproduction renders one experiment's figures (a Python process) while it
  // simulates the next. The task touches no HDF5 file of settle's process.
  std::function<void(std::function<int()>)> finish_later;
};

// Returns the process exit code. With `keep`, the report is moved there (when one was made).
int run_verify(const VerifyArgs& a, verify::Report* keep = nullptr);

}  // namespace settle::app
