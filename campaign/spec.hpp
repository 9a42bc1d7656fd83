// settle/campaign: the campaign file (docs/campaign.md), its loader and validator (issue 16).
//
// A campaign names a base scenario and the uncertain inputs: numeric scenario keys (a scalar, a
// vector as a whole, or one component), each with a distribution, or bounds for a grid. A
// sampler (seeded Monte Carlo, Latin hypercube, Sobol, full grid) gives every sample a point of
// the unit cube, and each input maps its coordinate through its inverse CDF. Every sample is one
// simulation, measured (IAE, ITAE, ISV, located settling times of |e1| and |s|, the peak |e1|
// after a time, the saturated fraction, the status) and judged by the claims, each a predicate
// with a signed robustness. An error is one line "FILE:LINE: KEY: what was expected"
// (data::InputError, exit 2), before anything runs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "data/scenario.hpp"
#include "data/toml_file.hpp"
#include "tuning/spec.hpp"

namespace settle::campaign {

enum class Distribution { Uniform, Normal, TruncatedNormal, LogUniform };
const char* to_string(Distribution d);

// One uncertain input (KeyRef: the key, the component or the whole vector, the key's width).
struct Input : data::KeyRef {
  Distribution distribution = Distribution::Uniform;
  double low = 0, high = 0;   // uniform, log-uniform, truncated normal: the support
  double mean = 0, sd = 0;    // normal, truncated normal
  int points = 0;             // grid: points along this input
  int line = 0;               // of its [[input]] table
  // The value at unit coordinate u in (0, 1) (the inverse CDF; u in [0, 1] for bounded ones).
  double from_unit(double u) const;
  std::string describe() const;  // e.g. "uniform(0.5, 1.5)"
};

enum class Sampler { MonteCarlo, LatinHypercube, Sobol, Grid, AdaptiveGrid };
const char* to_string(Sampler s);

// A claim about every sample: a predicate with a robustness, the signed margin to its
// violation (>= 0: holds), as in signal temporal logic.
struct Claim {
  enum class Kind {
    ErrorAfter,      // max |e1| (every joint; |s| on the approach-law model) at t >= after is <= max
    SettlesBy,       // the located settling time of |signal| into its band is <= by
    SaturatedBelow,  // max over joints of the saturated time fraction is <= max
    ReachesByEq36,   // V1 settles into measures.v1_band no later than eq 36's bound (Theorem 1, the ASO)
    StatusOk,        // the run reached t_final with status ok
    Check,           // a verify check that needs only the run itself passes
  } kind = Kind::StatusOk;
  std::string name;
  double after = 0, max = 0, by = 0;
  std::string signal = "e1";  // SettlesBy: "e1" or "s"
  std::string check;          // Check: its id
  int line = 0;
  std::string describe() const;
  std::string kind_name() const;
};

// Falsification ([falsify]): NLopt's global search over the inputs' box for the input that
// minimises a claim's robustness, then a local polish from the worst point, under one budget of
// simulations; set against Monte Carlo on the same budget.
struct Falsify {
  bool present = false;
  std::size_t claim = 0;                                   // the claim whose robustness is minimised
  tuning::Algorithm algorithm = tuning::Algorithm::GnIsres;  // GN_ISRES, GN_DIRECT_L or GN_CRS2_LM
  bool polish = true;
  tuning::Algorithm polish_algorithm = tuning::Algorithm::LnBobyqa;
  std::size_t budget = 200;   // simulations in all
  double polish_share = 0.25; // of the budget, for the polish
  bool stop_at_violation = false;
};

struct Spec {
  std::string path, text;  // the campaign file and its text
  std::string name, description;
  std::string base_path;   // the base scenario, absolute or relative to the working directory
  std::vector<std::string> base_overrides;
  data::Scenario base;
  std::vector<Input> inputs;
  Sampler sampler = Sampler::MonteCarlo;
  std::size_t samples = 0;  // the number of samples (grid: the product of the points; adaptive
                            // grid: the finest lattice, of which only the points near the
                            // claim's boundary are run)
  // adaptive_grid (two inputs): `points` per input at level 0, then `levels` halvings of the
  // spacing in the cells whose corners disagree on claim `map_claim`.
  int levels = 0;
  std::size_t map_claim = 0;
  std::size_t lattice() const;  // points per input of the finest lattice
  std::uint64_t seed = 1;
  double max_memory_mb = 1024;
  // Measures: the bands of the located settling times (verify's tracking.e1, tracking.s and
  // reaching.band), and the time after which the peak |e1| is taken.
  double e1_band = 0.01, s_band = 0.01, peak_after = 0;
  double v1_band = 1e-4;  // the band of V1's located reaching time (verify's reaching.band)
  std::vector<Claim> claims;
  double confidence = 0.95;
  Falsify falsify;

  bool approach() const { return base.model == data::Model::ApproachLaw; }
  int joints() const { return approach() ? 1 : base.plant.joints; }
  // The base scenario with the inputs at x (one value per input).
  data::Scenario scenario(const std::vector<double>& x) const;
  std::vector<std::string> overrides(const std::vector<double>& x) const;
  // An adaptive grid drawn coarser (points per input at level 0, levels), recorded in `text`.
  void coarsen(int points, int levels);
};

// The verify checks a campaign claim may name: the ones that need no run but the sample's own.
const std::vector<std::string>& single_run_checks();

// Throws data::InputError, one line naming the file, the line and the key.
Spec load_spec(const std::string& path);

}  // namespace settle::campaign
