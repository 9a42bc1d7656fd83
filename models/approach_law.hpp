// settle/models: the scalar approach-law system s' = sat(u(s)) + Delta(t) of the paper's
// Section 4 (MODEL.md §11 Theorem 2 and §12): CFFOP (eq 44) and the standard reaching laws
// it is compared with, as a hybrid system for the solver, and the exact reaching time of each
// law under Delta = 0 as a quadrature in closed form where one exists.
//
// Every sign(s) and sig^p(s) = |s|^p sign(s) reads sign(s) from one switch on g = s
// (solver::RootSpec::filippov): off the surface it is the side; on it the solver combines the
// two one-sided fields (sign = +1 and -1, each with its own output-limit branch) with the
// weights that hold s' = 0. A continuous finite-time law (CFFOP, the power laws) is
// non-Lipschitz at s = 0, and without the switch an integrator crawls there with ever
// smaller steps; with it the run reaches s = 0 at a located event and stays there, and the
// discontinuous laws (exponential, the super-twisting v') slide without chattering (SOLVER.md
// item 4), even where the sign term alone exceeds the output limit.
//
// Sampled-data mode (SOLVER.md, "Sampled-data"): the law is computed at each sample from the
// state, limited, and held; super-twisting's v advances by one explicit step of -k2 sign(s).
#pragma once

#include <vector>

#include "models/params.hpp"
#include "solver/hybrid.hpp"

namespace settle::models {

// What a run adds to the law's own roots: located levels |s| = level (Threshold, signal "s",
// events "threshold_s") and a divergence criterion |s| = diverge (0: none) that ends the run.
struct ApproachOptions {
  std::vector<Threshold> thresholds;
  double diverge = 0.0;
};

class ApproachLawSystem final : public solver::HybridSystem {
 public:
  explicit ApproachLawSystem(const ApproachParams& p, const ApproachOptions& o = {});
  std::size_t num_states() const override { return twisting() ? 2 : 1; }
  // The integrals of |s| (IAE) and of u^2 (ISV of the applied law, its equivalent value while
  // s slides or super-twisting holds).
  std::size_t num_quadratures() const override { return 2; }
  const std::vector<solver::RootSpec>& roots() const override { return roots_; }
  void initial_state(double, double* x) const override;
  std::string state_label(std::size_t i) const override { return i == 0 ? "s" : "v"; }
  int rhs(double t, const double* x, const int* sides, double* xdot) override;
  int quadrature_rhs(double t, const double* x, const int* sides, double* qdot) override;
  void root_values(double t, const double* x, const int* sides, double* g) override;
  void root_rates(double t, const double* x, const int* sides, double* gdot) override;
  bool supports_sampling() const override { return true; }
  void sample(double t, double* x, const int* sides, double h) override;
  void sample_commit(double* x) override;
  void set_held(bool on) override { sampling_ = on; }

  // The input the system applies at (t, x) in the mode `sides`: the held sample, the
  // equivalent -Delta while super-twisting holds its set, or the limited law.
  double input(double t, const double* x, const int* sides) const;
  // sign(s) in the mode: the side (0 at a sample taken exactly on s = 0).
  double sign_value(const int* sides) const { return static_cast<double>(sides[root_sign()]); }

  // The unsaturated law u at (s, v) with the Xi branch and the value of sign(s) given.
  double law(double s, double v, bool outer, double sign_s) const;
  // The law u at (x, sides) before the output limit (branches and sign(s) from the sides).
  double unlimited(const double* x, const int* sides) const;
  // The applied law sat(u) (the output limit on the branch of the sides) at (t, x, sides).
  double applied(const double* x, const int* sides) const;
  double delta(double t) const;
  double delta_rate(double t) const;     // Delta'(t)
  double delta_rate_bound() const;       // sup |Delta'|
  // Super-twisting's V = k2 |s| + (v + Delta)^2 / 2 (non-increasing under Delta = 0).
  double twisting_level(double t, const double* x) const;
  bool held(const int* sides) const { return !sampling_ && root_hold_ >= 0 && sides[root_hold_] < 0; }
  const ApproachParams& params() const { return p_; }
  bool twisting() const { return p_.law == ReachingLaw::SuperTwisting; }
  int root_sign() const { return 0; }
  int root_xi() const { return root_xi_; }        // -1 unless the law is CFFOP
  int root_band() const { return root_band_; }
  int root_sat_upper() const { return root_sat_; }
  int root_hold() const { return root_hold_; }

 private:
  ApproachParams p_;
  ApproachOptions o_;
  std::vector<solver::RootSpec> roots_;
  int root_xi_ = -1, root_band_ = -1, root_sat_ = -1, root_hold_ = -1, root_thr_ = -1, root_diverge_ = -1;
  bool sampling_ = false;          // sampled-data: the input is the held sample
  double held_u_ = 0.0;            // the held sample of the limited law
  double pending_v_ = 0.0;         // super-twisting: v_{k+1} - v_k, applied at the next sample
};

// Exact time for the unsaturated nominal CFFOP law to take |s| from a down to b (a >= b >= 0):
// T = integral_b^a d sigma / (rho1 sigma + rho2 Xi(sigma)), in closed form on each branch.
double cffop_travel_time(const ApproachParams& p, double a, double b);

// The same for any law but super-twisting: the integral of 1 / f(sigma) over (b, a), where
// s' = -sign(s) f(|s|) is the law under Delta = 0. Closed form for CFFOP, exponential,
// power-rate and fast power; for the double power law (no elementary antiderivative) a
// Gauss-Legendre quadrature after sigma = a u^(1/(1-beta)), which makes the integrand smooth,
// converged to round-off.
double law_travel_time(const ApproachParams& p, double a, double b);

// Whether the law has an exact reaching time under Delta = 0 (all but super-twisting).
bool has_exact_reaching_time(const ApproachParams& p);

// Exact reaching time from s0 to 0 under Delta = 0, with the output limit u_max when it is
// > 0: the integral of 1 / min(f(x), u_max) over (0, |s0|). NaN when the law has none.
double approach_reaching_time(const ApproachParams& p);

}  // namespace settle::models
