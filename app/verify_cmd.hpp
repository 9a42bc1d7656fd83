// settle/app: the `settle verify` command.
#pragma once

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
};

// Returns the process exit code. With `keep`, the report is moved there (when one was made).
int run_verify(const VerifyArgs& a, verify::Report* keep = nullptr);

}  // namespace settle::app
