// settle/campaign: falsification, the search for the input that most violates a claim (issue 16).
//
// NLopt's global method (GN_ISRES, GN_DIRECT_L or GN_CRS2_LM) searches the inputs' box (in the
// unit cube of their inverse CDFs; a normal input within mean +- 3 sd) for the smallest
// robustness of the chosen claim, then a local method (LN_BOBYQA by default) polishes from the
// worst point found, the two within one budget of simulations. Monte Carlo on the same budget
// (the campaign's seed) is the comparison: does the search find a worse case, and with fewer
// simulations to the first violation?
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "campaign/spec.hpp"

namespace settle::campaign {

struct SearchTrace {
  std::string method;              // "GN_ISRES + LN_BOBYQA", "monte_carlo"
  std::size_t d = 0;
  std::vector<double> u, x;        // k x d, in the order simulated
  std::vector<double> robustness;  // k: the claim's robustness (NaN: not applicable)
  std::vector<std::int8_t> status; // k: as /samples/status
  std::vector<std::int8_t> phase;  // k: 0 global, 1 polish (Monte Carlo: 0)
  static constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::size_t worst = kNone;            // the smallest robustness
  std::size_t first_violation = kNone;  // the first simulation with robustness < 0
  std::string stop_reason;
  std::size_t size() const { return robustness.size(); }
};

struct Falsification {
  SearchTrace search, monte_carlo;
  bool interrupted = false;
};

// Both searches (the Monte Carlo one on the campaign's threads). Throws data::InputError when
// the campaign has no [falsify] table.
Falsification falsify(const Spec& spec, int threads, const std::function<void(const std::string&)>& progress = {});

// falsify.h5: both traces with the campaign and the base scenario (docs/campaign.md). Written
// complete or not at all.
void write_falsification(const std::string& path, const Spec& spec, const Falsification& f);

// The worst input found, as a runnable scenario: the base scenario resolved at that input, with
// a header saying where it comes from, which begins with kCounterexampleMarker.
std::string counterexample_toml(const Spec& spec, const Falsification& f);
inline constexpr const char* kCounterexampleMarker = "# The worst case settle campaign --falsify found";

// The terminal comparison of the two searches.
std::string falsification_table(const Spec& spec, const Falsification& f);

}  // namespace settle::campaign
