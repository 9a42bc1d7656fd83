// settle/app: the `settle campaign` command (docs/campaign.md).
#pragma once

#include <string>
#include <vector>

namespace settle::app {

struct CampaignArgs {
  std::string campaign;      // the campaign file
  std::string out;           // campaign.h5 ("" = campaign.h5)
  // --resume [FILE]: continue the samples FILE holds (FILE "" = the output file), writing -o
  // (default: FILE itself).
  bool resume = false;
  std::string resume_from;
  int threads = 0;           // 0: every core
  long max_samples = 0;      // run at most this many samples now (0: all)
  std::string shard;         // "k/N" (0 <= k < N): only the samples i with i % N == k
  bool quiet = false;
  bool figures = true;       // STEM.map / .ecdf / .hist beside the file
  bool falsify = false;      // the [falsify] search against Monte Carlo on the same budget
  bool verify_counterexample = true;  // --falsify: verify the worst case found
  // `settle campaign merge -o OUT CAMPAIGN SHARD.h5...`
  bool merge = false;
  std::vector<std::string> inputs;
};

// Returns the process exit code (0 ok, 1 other error, 2 bad input, 130 / 143 interrupted with
// a complete, resumable file).
int run_campaign(const CampaignArgs& a);

}  // namespace settle::app
