// settle/models: the scalar approach-law system s' = sat(-rho1 s - rho2 Xi(s)) (eq 44 alone,
// MODEL.md §11 Theorem 2 and §12), as a hybrid system for the solver, and the exact reaching
// time of its nominal law in closed form.
#pragma once

#include <vector>

#include "models/params.hpp"
#include "solver/hybrid.hpp"

namespace settle::models {

class ApproachLawSystem final : public solver::HybridSystem {
 public:
  explicit ApproachLawSystem(const ApproachParams& p);
  std::size_t num_states() const override { return 1; }
  std::size_t num_quadratures() const override { return 1; }  // integral of |s|
  const std::vector<solver::RootSpec>& roots() const override { return roots_; }
  void initial_state(double, double* x) const override { x[0] = p_.s0; }
  std::string state_label(std::size_t) const override { return "s"; }
  int rhs(double t, const double* x, const int* sides, double* xdot) override;
  int quadrature_rhs(double t, const double* x, const int* sides, double* qdot) override;
  void root_values(double t, const double* x, const int* sides, double* g) override;

  // The unsaturated law -rho1 s - rho2 Xi(s) with the Xi branch given.
  double law(double s, bool outer) const;
  const ApproachParams& params() const { return p_; }
  int root_xi() const { return 0; }
  int root_band() const { return root_band_; }
  int root_sat_upper() const { return root_sat_; }

 private:
  ApproachParams p_;
  std::vector<solver::RootSpec> roots_;
  int root_band_ = -1, root_sat_ = -1;
};

// Exact time for the unsaturated nominal law to take |s| from a down to b (a >= b >= 0):
// T = integral_b^a d sigma / (rho1 sigma + rho2 Xi(sigma)), in closed form on each branch.
double cffop_travel_time(const ApproachParams& p, double a, double b);

// Exact reaching time of s' = sat(-rho1 s - rho2 Xi(s)) from s0 to 0, with the output limit
// u_max when it is > 0: the integral of 1 / min(rho1 x + rho2 Xi(x), u_max) over (0, |s0|).
double approach_reaching_time(const ApproachParams& p);

}  // namespace settle::models
