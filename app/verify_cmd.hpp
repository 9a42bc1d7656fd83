// settle/app: the `settle verify` command.
#pragma once

#include <string>
#include <vector>

namespace settle::app {

struct VerifyArgs {
  std::string input;                     // scenario TOML or run HDF5
  std::string report_dir;                // "" = verify_<scenario name>
  std::vector<std::string> overrides;    // --set (scenarios only)
  std::vector<std::string> tolerances;   // --tol key=value
  bool strict = false;                   // exit 4 when a check fails
  bool figures = true;
  bool quiet = false;
};

// Returns the process exit code.
int run_verify(const VerifyArgs& a);

}  // namespace settle::app
