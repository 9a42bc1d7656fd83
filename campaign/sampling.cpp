// settle/campaign: the samplers (sampling.hpp).
#include "campaign/sampling.hpp"

#include <boost/random/mersenne_twister.hpp>
#include <boost/random/sobol.hpp>
#include <boost/random/uniform_int_distribution.hpp>

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace settle::campaign {

namespace {

// A double in (0, 1) from 64 random bits: the top 53 bits, offset by half a unit so that
// neither end is reached (the normal quantile is infinite there).
double open_unit(std::uint64_t bits) { return (static_cast<double>(bits >> 11) + 0.5) * 0x1p-53; }

// SplitMix64's finaliser: decorrelates neighbouring (seed, i).
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

std::uint64_t sample_seed(std::uint64_t seed, std::size_t i) { return mix(mix(seed) ^ static_cast<std::uint64_t>(i)); }

Design::Design(const Spec& spec) : spec_(spec), n_(spec.samples), d_(spec.inputs.size()) {
  if (spec.sampler == Sampler::LatinHypercube) {
    if (n_ > std::numeric_limits<std::uint32_t>::max()) throw std::invalid_argument("too many samples for a Latin hypercube");
    strata_.resize(n_ * d_);
    boost::random::mt19937_64 g(mix(spec.seed) ^ 0x4c48u);  // the permutations' own stream
    for (std::size_t j = 0; j < d_; ++j) {
      auto* p = strata_.data() + j * n_;
      std::iota(p, p + n_, 0u);
      for (std::size_t k = n_; k > 1; --k) {  // Fisher-Yates with Boost's portable uniform_int
        boost::random::uniform_int_distribution<std::size_t> pick(0, k - 1);
        std::swap(p[k - 1], p[pick(g)]);
      }
    }
  }
}

std::vector<double> Design::unit(std::size_t i) const {
  if (i >= n_) throw std::out_of_range("sample index past the design");
  std::vector<double> u(d_);
  switch (spec_.sampler) {
    case Sampler::MonteCarlo: {
      boost::random::mt19937_64 g(sample_seed(spec_.seed, i));
      for (auto& x : u) x = open_unit(g());
      break;
    }
    case Sampler::LatinHypercube: {
      boost::random::mt19937_64 g(sample_seed(spec_.seed, i));
      for (std::size_t j = 0; j < d_; ++j)
        u[j] = (static_cast<double>(strata_[j * n_ + i]) + open_unit(g())) / static_cast<double>(n_);
      break;
    }
    case Sampler::Sobol: {
      boost::random::sobol q(d_);
      q.seed(static_cast<boost::random::sobol::result_type>(i));  // point i of the sequence
      for (auto& x : u) {
        const double v = static_cast<double>(q()) * 0x1p-64;
        x = std::clamp(v, 0x1p-60, 1 - 0x1p-53);
      }
      break;
    }
    case Sampler::AdaptiveGrid: {
      const std::size_t m = spec_.lattice();
      u[0] = static_cast<double>(i / m) / static_cast<double>(m - 1);
      u[1] = static_cast<double>(i % m) / static_cast<double>(m - 1);
      break;
    }
    case Sampler::Grid: {
      std::size_t rest = i;
      for (std::size_t j = d_; j-- > 0;) {
        const auto m = static_cast<std::size_t>(spec_.inputs[j].points);
        u[j] = static_cast<double>(rest % m) / static_cast<double>(m - 1);
        rest /= m;
      }
      break;
    }
  }
  return u;
}

std::vector<double> Design::values(std::size_t i) const {
  const std::vector<double> u = unit(i);
  std::vector<double> x(d_);
  for (std::size_t j = 0; j < d_; ++j) x[j] = spec_.inputs[j].from_unit(u[j]);
  return x;
}

}  // namespace settle::campaign
