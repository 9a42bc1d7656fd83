// settle/models: the piecewise functions of the paper, with the branch passed in explicitly
// (the solver's mode), never read from the state (SOLVER.md item 1).
#pragma once

#include <cmath>

#include "models/params.hpp"

namespace settle::models {

// sig^a(x) = |x|^a sign(x); sig^a(0) = 0.
inline double sig(double x, double a) { return std::copysign(std::pow(std::abs(x), a), x); }

// Theta(e, omega, sigma, eps), eq 22: inner branch sig^sigma(e) for |e| <= eps, outer branch
// eps^(sigma - omega) sig^omega(e). Continuous at |e| = eps (both give eps^sigma). The branch
// constant is computed once.
struct ThetaLaw {
  double omega = 1.0, sigma = 1.0, k_outer = 1.0;
  ThetaLaw() = default;
  ThetaLaw(double omega_, double sigma_, double eps)
      : omega(omega_), sigma(sigma_), k_outer(std::pow(eps, sigma_ - omega_)) {}
  double operator()(double e, bool outer) const { return outer ? k_outer * sig(e, omega) : sig(e, sigma); }
};
inline double theta(double e, double omega, double sigma, double eps, bool outer) {
  return ThetaLaw(omega, sigma, eps)(e, outer);
}

// Xi(s, alpha, beta, eps), eq 44 (MODEL.md §6). Paper form: inner branch sig^beta(s)/eps^beta,
// which jumps at |s| = eps unless eps = 1; continuous form: inner branch sig^beta(s). Outer
// branch eps^(beta - alpha) sig^alpha(s). The branch constants are computed once.
struct XiLaw {
  double alpha = 1.0, beta = 1.0, k_outer = 1.0, k_inner = 1.0;
  bool paper = true;
  XiLaw() = default;
  XiLaw(double alpha_, double beta_, double eps, XiForm form)
      : alpha(alpha_), beta(beta_), k_outer(std::pow(eps, beta_ - alpha_)),
        k_inner(form == XiForm::Paper ? std::pow(eps, beta_) : 1.0), paper(form == XiForm::Paper) {}
  double operator()(double s, bool outer) const {
    if (outer) return k_outer * sig(s, alpha);
    return paper ? sig(s, beta) / k_inner : sig(s, beta);
  }
};
inline double xi(double s, double alpha, double beta, double eps, bool outer, XiForm form) {
  return XiLaw(alpha, beta, eps, form)(s, outer);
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
