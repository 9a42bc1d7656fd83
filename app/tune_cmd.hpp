// settle/app: the `settle tune` command (docs/tuning.md).
#pragma once

#include <string>

namespace settle::app {

struct TuneArgs {
  std::string tuning;        // the tuning file
  std::string out;           // tune.h5 ("" = tune.h5, or the --resume file)
  std::string resume;        // a tune.h5 to continue
  int pareto = 0;            // > 0: trace the IAE-ISV front with this many weight points
  bool figures = true;
  bool quiet = false;
};

// Returns the process exit code (0 ok, 1 other error / no feasible point, 2 bad input,
// 3 the starting gains fail, 130 / 143 interrupted with a complete, resumable record).
int run_tune(const TuneArgs& a);

}  // namespace settle::app
