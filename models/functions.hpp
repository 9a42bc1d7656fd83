// settle/models: the piecewise functions of the paper, with the branch passed in explicitly
// (the solver's mode), never read from the state (SOLVER.md item 1).
#pragma once

#include <cmath>

#include "models/params.hpp"

namespace settle::models {

// sig^a(x) = |x|^a sign(x); sig^a(0) = 0.
inline double sig(double x, double a) { return std::copysign(std::pow(std::abs(x), a), x); }

// Theta(e, omega, sigma, eps), eq 22: inner branch sig^sigma(e) for |e| <= eps, outer branch
// eps^(sigma - omega) sig^omega(e). Continuous at |e| = eps (both give eps^sigma).
inline double theta(double e, double omega, double sigma, double eps, bool outer) {
  return outer ? std::pow(eps, sigma - omega) * sig(e, omega) : sig(e, sigma);
}

// Xi(s, alpha, beta, eps), eq 44 (MODEL.md §6). Paper form: inner branch sig^beta(s)/eps^beta,
// which jumps at |s| = eps unless eps = 1; continuous form: inner branch sig^beta(s).
inline double xi(double s, double alpha, double beta, double eps, bool outer, XiForm form) {
  if (outer) return std::pow(eps, beta - alpha) * sig(s, alpha);
  return form == XiForm::Paper ? sig(s, beta) / std::pow(eps, beta) : sig(s, beta);
}

// Saturation with the branch given: side_upper > 0: +tau_max, side_lower < 0: -tau_max.
inline double sat_branch(double u, double umax, int side_upper, int side_lower) {
  if (side_upper > 0) return umax;
  if (side_lower < 0) return -umax;
  return u;
}

// sat() read from the value (fixed-step and reference computations).
inline double sat(double u, double umax) { return u > umax ? umax : (u < -umax ? -umax : u); }

}  // namespace settle::models
