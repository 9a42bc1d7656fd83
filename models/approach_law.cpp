#include "models/approach_law.hpp"

#include <cmath>
#include <stdexcept>

#include "models/functions.hpp"

namespace settle::models {

ApproachLawSystem::ApproachLawSystem(const ApproachParams& p) : p_(p) {
  solver::RootSpec xi{"xi", 0, "|s| - eps (Xi branch)"};
  xi.tie_side = -1;  // inner branch for |s| <= eps (eq 44)
  roots_.push_back(xi);
  if (p_.u_max > 0) {
    root_sat_ = static_cast<int>(roots_.size());
    roots_.push_back({"sat_upper", 0, "u - u_max"});
    roots_.push_back({"sat_lower", 0, "u + u_max"});
  }
  if (p_.band > 0) {
    solver::RootSpec r{"band", 0, "|s| - band (reaching band, terminal)"};
    r.terminal = true;
    root_band_ = static_cast<int>(roots_.size());
    roots_.push_back(r);
  }
}

double ApproachLawSystem::law(double s, bool outer) const {
  return -p_.rho1 * s - p_.rho2 * xi(s, p_.alpha, p_.beta, p_.eps, outer, p_.xi_form);
}

int ApproachLawSystem::rhs(double, const double* x, const int* sides, double* xdot) {
  const double u = law(x[0], sides[0] > 0);
  xdot[0] = root_sat_ >= 0 ? sat_branch(u, p_.u_max, sides[root_sat_], sides[root_sat_ + 1]) : u;
  return 0;
}

int ApproachLawSystem::quadrature_rhs(double, const double* x, const int*, double* qdot) {
  qdot[0] = std::abs(x[0]);
  return 0;
}

void ApproachLawSystem::root_values(double, const double* x, const int* sides, double* g) {
  g[0] = std::abs(x[0]) - p_.eps;
  if (root_sat_ >= 0) {
    const double u = law(x[0], sides[0] > 0);
    g[root_sat_] = u - p_.u_max;
    g[root_sat_ + 1] = u + p_.u_max;
  }
  if (root_band_ >= 0) g[root_band_] = std::abs(x[0]) - p_.band;
}

namespace {
// integral_lo^hi d sigma / (rho1 sigma + k sigma^beta), 0 <= lo <= hi, beta < 1: with
// u = sigma^(1-beta) it is ln((rho1 u + k)) / (rho1 (1 - beta)) between the limits.
double inner_integral(double rho1, double k, double beta, double lo, double hi) {
  const double ul = std::pow(lo, 1.0 - beta), uh = std::pow(hi, 1.0 - beta);
  if (rho1 == 0.0) return (uh - ul) / (k * (1.0 - beta));
  return std::log1p(rho1 * (uh - ul) / (rho1 * ul + k)) / (rho1 * (1.0 - beta));
}
// integral_lo^hi d sigma / (rho1 sigma + c sigma^alpha), 0 < lo <= hi, alpha > 1: with
// u = sigma^(alpha-1) it is ln(u / (rho1 + c u)) / ((alpha - 1) rho1) between the limits.
double outer_integral(double rho1, double c, double alpha, double lo, double hi) {
  if (alpha == 1.0) return std::log(hi / lo) / (rho1 + c);
  const double ul = std::pow(lo, alpha - 1.0), uh = std::pow(hi, alpha - 1.0);
  if (rho1 == 0.0) return (1.0 / ul - 1.0 / uh) / (c * (alpha - 1.0));
  return (std::log(uh / ul) - std::log((rho1 + c * uh) / (rho1 + c * ul))) / ((alpha - 1.0) * rho1);
}
}  // namespace

double cffop_travel_time(const ApproachParams& p, double a, double b) {
  if (!(a >= b && b >= 0)) throw std::invalid_argument("cffop_travel_time needs a >= b >= 0");
  if (!(p.beta > 0 && p.beta < 1)) throw std::invalid_argument("cffop_travel_time needs 0 < beta < 1");
  const double k = p.xi_form == XiForm::Paper ? p.rho2 / std::pow(p.eps, p.beta) : p.rho2;
  const double c = p.rho2 * std::pow(p.eps, p.beta - p.alpha);
  double T = 0.0;
  // inner part [b, min(a, eps)]
  if (b < p.eps) T += inner_integral(p.rho1, k, p.beta, b, std::min(a, p.eps));
  // outer part [max(b, eps), a]
  if (a > p.eps) T += outer_integral(p.rho1, c, p.alpha, std::max(b, p.eps), a);
  return T;
}

double approach_reaching_time(const ApproachParams& p) {
  const double a = std::abs(p.s0);
  if (!(p.u_max > 0)) return cffop_travel_time(p, a, 0.0);
  // s' = -sign(s) min(f(|s|), u_max) with f(x) = rho1 x + rho2 Xi(x): |s| falls monotonically,
  // so T = integral_0^a dx / min(f(x), u_max). f increases on each branch (it jumps at eps in
  // the paper form), so each branch splits once into a nominal and a saturated piece.
  const ApproachLawSystem sys(p);
  auto f = [&](double x, bool outer) { return -sys.law(x, outer); };
  double T = 0.0;
  auto piece = [&](double lo, double hi, bool outer) {
    if (!(hi > lo)) return;
    double c;  // f < u_max on (lo, c), f >= u_max on [c, hi]
    if (f(hi, outer) <= p.u_max) c = hi;
    else if (f(lo, outer) >= p.u_max) c = lo;
    else {
      double l = lo, h = hi;
      for (int k = 0; k < 200 && h - l > 0; ++k) {
        const double m = 0.5 * (l + h);
        if (m <= l || m >= h) break;
        (f(m, outer) < p.u_max ? l : h) = m;
      }
      c = 0.5 * (l + h);
    }
    if (c > lo) T += cffop_travel_time(p, c, lo);
    T += (hi - c) / p.u_max;
  };
  piece(0.0, std::min(a, p.eps), false);
  piece(p.eps, a, true);
  return T;
}

}  // namespace settle::models
