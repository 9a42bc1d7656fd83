// settle/campaign: where each sample lies in the unit cube (issue 16).
//
// Every sampler gives sample i a point u in the unit cube that depends only on (seed, i) and
// the campaign, never on the order samples run in or on which thread, rank or shard runs them:
// that is what makes a campaign bit-identical on 1 or 2 threads, on MPI ranks and as merged
// shards. Each input then maps its coordinate through its inverse CDF (Input::from_unit).
//   monte_carlo      a Mersenne twister (Boost.Random mt19937_64) seeded from (seed, i);
//   latin_hypercube  one stratum per sample and input, the strata permuted per input by a
//                    generator seeded from the seed, jittered inside by sample i's generator;
//   sobol            Boost.Random's Sobol sequence (Joe-Kuo directions), point i + 1 (its
//                    leading zero point is skipped by Boost);
//   grid             the full grid, inputs varying last-fastest, ends included.
#pragma once

#include <cstdint>
#include <vector>

#include "campaign/spec.hpp"

namespace settle::campaign {

class Design {
 public:
  explicit Design(const Spec& spec);
  std::size_t size() const { return n_; }
  std::size_t dimension() const { return d_; }
  // The unit point of sample i (coordinates in (0, 1); a grid's in [0, 1]).
  std::vector<double> unit(std::size_t i) const;
  // The input values of sample i.
  std::vector<double> values(std::size_t i) const;

 private:
  const Spec& spec_;
  std::size_t n_ = 0, d_ = 0;
  std::vector<std::uint32_t> strata_;  // latin_hypercube: strata_[j * n + i], sample i's stratum in input j
};

// The generator of a sample's own draws: deterministic in (seed, i).
std::uint64_t sample_seed(std::uint64_t seed, std::size_t i);

}  // namespace settle::campaign
