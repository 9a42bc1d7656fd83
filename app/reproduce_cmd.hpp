// settle/app: the `settle reproduce` command: every experiment of the paper's Sections 4 and
// 5, verified, with the paper's figures redrawn, the index tables and one index.html.
#pragma once

#include <string>

namespace settle::app {

struct ReproduceArgs {
  std::string out = "reproduce";  // output directory (replaced as a whole when complete)
  bool quick = false;             // shortened arm runs (t_final 2 s), no per-run figures
  bool figures = true;            // render the paper figures (and per-run figures unless quick)
  bool quiet = false;             // no progress lines
  std::string fair;               // a ranking.csv of tools/fair_compare.py to include ("" = none)
};

// Returns the process exit code: 0 when every experiment ran (whatever its checks found),
// 2 bad arguments, 3 an experiment could not be simulated, 1 an output could not be written,
// 130 / 143 interrupted (nothing is left at --out but what was there before).
int run_reproduce(const ReproduceArgs& a);

}  // namespace settle::app
