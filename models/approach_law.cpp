#include "models/approach_law.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "models/functions.hpp"

namespace settle::models {

ApproachLawSystem::ApproachLawSystem(const ApproachParams& p, const ApproachOptions& o) : p_(p), o_(o) {
  if (twisting() && !(p_.sta_hold > 0))
    throw std::invalid_argument("approach.sta_hold must be > 0 for the super-twisting system");
  solver::RootSpec sg{"sign", 0, "s (sign(s) of the law; Filippov sliding on s = 0)"};
  sg.filippov = true;
  roots_.push_back(sg);
  if (p_.law == ReachingLaw::Cffop) {
    solver::RootSpec xi{"xi", 0, "|s| - eps (Xi branch)"};
    xi.tie_side = -1;  // inner branch for |s| <= eps (eq 44)
    root_xi_ = static_cast<int>(roots_.size());
    roots_.push_back(xi);
  }
  if (p_.u_max > 0) {
    root_sat_ = static_cast<int>(roots_.size());
    roots_.push_back({"sat_upper", 0, "u - u_max"});
    roots_.push_back({"sat_lower", 0, "u + u_max"});
  }
  // The second-order sliding set of super-twisting: the sign switch in v' does not enter s'
  // (relative degree 2), so first-order Filippov sliding cannot hold s = 0; the set
  // s = s' = 0 is held instead, with the equivalent value Delta'/k2 of sign(s), which lies in
  // (-1, 1) only while |Delta'| < k2: without that margin there is no hold.
  if (twisting() && delta_rate_bound() < p_.k2) {
    solver::RootSpec r{"sta_hold", 0, "k2 |s| + (v + Delta)^2 / 2 - sta_hold (second-order sliding set reached)"};
    r.latched = true;
    r.latch_side = -1;
    r.tie_side = -1;
    root_hold_ = static_cast<int>(roots_.size());
    roots_.push_back(r);
  }
  if (p_.band > 0) {
    solver::RootSpec r{"band", 0, "|s| - band (reaching band, terminal)"};
    r.terminal = true;
    r.plant = true;  // a level of the state: located between samples too
    root_band_ = static_cast<int>(roots_.size());
    roots_.push_back(r);
  }
  root_thr_ = static_cast<int>(roots_.size());
  for (const auto& th : o_.thresholds) {
    if (th.signal != "s" || th.component != 0 || !(th.level > 0))
      throw std::invalid_argument("a threshold of the approach-law system is |s| = level > 0, component 0");
    solver::RootSpec r{"threshold_s", 0, fmt::format("|s| - {:g} (verification level)", th.level)};
    r.plant = true;  // a level of the state: located between samples too
    roots_.push_back(r);
  }
  if (o_.diverge > 0) {
    solver::RootSpec r{"diverged", 0, fmt::format("|s| reached solver.diverge_e1 = {:g}", o_.diverge)};
    r.terminal = r.diverges = r.plant = true;
    root_diverge_ = static_cast<int>(roots_.size());
    roots_.push_back(r);
  }
}

void ApproachLawSystem::initial_state(double, double* x) const {
  x[0] = p_.s0;
  if (twisting()) x[1] = p_.v0;
}

double ApproachLawSystem::law(double s, double v, bool outer, double sign_s) const {
  const double a = std::abs(s);
  switch (p_.law) {
    case ReachingLaw::Cffop:  // -rho1 s - rho2 Xi(s) (eq 44)
      return -p_.rho1 * s - p_.rho2 * std::abs(xi(a, p_.alpha, p_.beta, p_.eps, outer, p_.xi_form)) * sign_s;
    case ReachingLaw::Exponential: return -p_.rho1 * s - p_.rho2 * sign_s;
    case ReachingLaw::PowerRate: return -p_.rho2 * std::pow(a, p_.beta) * sign_s;
    case ReachingLaw::FastPower: return -p_.rho1 * s - p_.rho2 * std::pow(a, p_.beta) * sign_s;
    case ReachingLaw::DoublePower:
      return -(p_.rho1 * std::pow(a, p_.alpha) + p_.rho2 * std::pow(a, p_.beta)) * sign_s;
    case ReachingLaw::SuperTwisting: return -p_.k1 * std::sqrt(a) * sign_s + v;
  }
  return 0.0;
}

double ApproachLawSystem::unlimited(const double* x, const int* sides) const {
  const bool outer = root_xi_ >= 0 && sides[root_xi_] > 0;
  return law(x[0], twisting() ? x[1] : 0.0, outer, sign_value(sides));
}

double ApproachLawSystem::applied(const double* x, const int* sides) const {
  const double u = unlimited(x, sides);
  return root_sat_ >= 0 ? sat_branch(u, p_.u_max, sides[root_sat_], sides[root_sat_ + 1]) : u;
}

double ApproachLawSystem::delta(double t) const {
  if (p_.disturbance == ApproachDisturbance::Figure4)
    return 5.0 * std::sin(t) + 0.5 * std::sin(200.0 * M_PI * t);  // MODEL.md §12
  return 0.0;
}

double ApproachLawSystem::delta_rate(double t) const {
  if (p_.disturbance == ApproachDisturbance::Figure4)
    return 5.0 * std::cos(t) + 100.0 * M_PI * std::cos(200.0 * M_PI * t);
  return 0.0;
}

double ApproachLawSystem::delta_rate_bound() const {
  return p_.disturbance == ApproachDisturbance::Figure4 ? 5.0 + 100.0 * M_PI : 0.0;
}

double ApproachLawSystem::twisting_level(double t, const double* x) const {
  const double w = x[1] + delta(t);
  return p_.k2 * std::abs(x[0]) + 0.5 * w * w;
}

double ApproachLawSystem::input(double t, const double* x, const int* sides) const {
  if (sampling_) return held_u_;
  if (held(sides)) return -delta(t);
  return applied(x, sides);
}

int ApproachLawSystem::rhs(double t, const double* x, const int* sides, double* xdot) {
  if (held(sides)) {  // s = s' = 0 held: s' = 0, v' = -k2 (Delta' / k2)
    xdot[0] = 0.0;
    xdot[1] = -delta_rate(t);
    return 0;
  }
  xdot[0] = input(t, x, sides) + delta(t);
  if (twisting()) xdot[1] = sampling_ ? 0.0 : -p_.k2 * sign_value(sides);
  return 0;
}

int ApproachLawSystem::quadrature_rhs(double t, const double* x, const int* sides, double* qdot) {
  qdot[0] = std::abs(x[0]);
  const double u = input(t, x, sides);
  qdot[1] = u * u;
  return 0;
}

void ApproachLawSystem::sample(double t, double* x, const int* sides, double h) {
  // The limited law from the state at the sample (its branches settled from the state by the
  // solver), held until the next one.
  const bool was = sampling_;
  sampling_ = false;
  held_u_ = applied(x, sides);
  sampling_ = was;
  pending_v_ = twisting() ? -h * p_.k2 * sign_value(sides) : 0.0;
}

void ApproachLawSystem::sample_commit(double* x) {
  if (twisting()) x[1] += pending_v_;
  pending_v_ = 0.0;
}

void ApproachLawSystem::root_values(double t, const double* x, const int* sides, double* g) {
  g[root_sign()] = x[0];
  if (root_xi_ >= 0) g[root_xi_] = std::abs(x[0]) - p_.eps;
  if (root_sat_ >= 0) {
    const double u = unlimited(x, sides);
    g[root_sat_] = u - p_.u_max;
    g[root_sat_ + 1] = u + p_.u_max;
  }
  if (root_band_ >= 0) g[root_band_] = std::abs(x[0]) - p_.band;
  if (root_hold_ >= 0) g[root_hold_] = twisting_level(t, x) - p_.sta_hold;
  for (std::size_t k = 0; k < o_.thresholds.size(); ++k)
    g[root_thr_ + static_cast<int>(k)] = std::abs(x[0]) - o_.thresholds[k].level;
  if (root_diverge_ >= 0) g[root_diverge_] = std::abs(x[0]) - o_.diverge;
}

void ApproachLawSystem::root_rates(double t, const double* x, const int* sides, double* gdot) {
  double xd[2] = {0.0, 0.0};
  rhs(t, x, sides, xd);
  gdot[root_sign()] = xd[0];  // g = s
}

// ------------------------------------------------------------------------------------------
// Exact reaching times.
namespace {
// integral_lo^hi d sigma / (rho1 sigma + k sigma^beta), 0 <= lo <= hi, 0 <= beta < 1: with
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
// integral_lo^hi d sigma / (rho1 sigma^alpha + rho2 sigma^beta): with sigma = u^m,
// m = 1/(1 - beta), d sigma / sigma^beta = m du and the integrand m / (rho2 + rho1 u^(m(alpha -
// beta))) is smooth on [0, 1]-scaled panels: composite 10-point Gauss-Legendre on 64 panels.
double double_power_integral(double rho1, double rho2, double alpha, double beta, double lo, double hi) {
  static constexpr std::array<double, 5> xg = {0.1488743389816312, 0.4333953941292472, 0.6794095682990244,
                                               0.8650633666889845, 0.9739065285171717};
  static constexpr std::array<double, 5> wg = {0.2955242247147529, 0.2692667193099963, 0.2190863625159820,
                                               0.1494513491505806, 0.0666713443086881};
  const double m = 1.0 / (1.0 - beta), p = m * (alpha - beta);
  const double ul = std::pow(lo, 1.0 - beta), uh = std::pow(hi, 1.0 - beta);
  const int panels = 64;
  const double hpan = (uh - ul) / panels;
  double sum = 0.0;
  for (int k = 0; k < panels; ++k) {
    const double c = ul + (k + 0.5) * hpan, r = 0.5 * hpan;
    for (std::size_t j = 0; j < xg.size(); ++j)
      for (double sgn : {-1.0, 1.0}) {
        const double u = c + sgn * r * xg[j];
        sum += wg[j] * r * m / (rho2 + rho1 * std::pow(u, p));
      }
  }
  return sum;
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

bool has_exact_reaching_time(const ApproachParams& p) { return p.law != ReachingLaw::SuperTwisting; }

double law_travel_time(const ApproachParams& p, double a, double b) {
  if (!(a >= b && b >= 0)) throw std::invalid_argument("law_travel_time needs a >= b >= 0");
  switch (p.law) {
    case ReachingLaw::Cffop: return cffop_travel_time(p, a, b);
    case ReachingLaw::Exponential: return inner_integral(p.rho1, p.rho2, 0.0, b, a);
    case ReachingLaw::PowerRate: return inner_integral(0.0, p.rho2, p.beta, b, a);
    case ReachingLaw::FastPower: return inner_integral(p.rho1, p.rho2, p.beta, b, a);
    case ReachingLaw::DoublePower: return double_power_integral(p.rho1, p.rho2, p.alpha, p.beta, b, a);
    case ReachingLaw::SuperTwisting: break;
  }
  throw std::invalid_argument("the super-twisting law has no closed-form reaching time");
}

double approach_reaching_time(const ApproachParams& p) {
  if (!has_exact_reaching_time(p)) return std::numeric_limits<double>::quiet_NaN();
  const double a = std::abs(p.s0);
  if (!(p.u_max > 0)) return law_travel_time(p, a, 0.0);
  // s' = -sign(s) min(f(|s|), u_max): |s| falls monotonically, so T = integral_0^a dx /
  // min(f(x), u_max). f increases on each branch (CFFOP's jumps at eps in the paper form), so
  // each branch splits once into a nominal and a saturated piece.
  const ApproachLawSystem sys(p);
  auto f = [&](double x, bool outer) { return -sys.law(x, 0.0, outer, 1.0); };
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
    if (c > lo) T += law_travel_time(p, c, lo);
    T += (hi - c) / p.u_max;
  };
  if (p.law == ReachingLaw::Cffop) {
    piece(0.0, std::min(a, p.eps), false);
    piece(p.eps, a, true);
  } else {
    piece(0.0, a, false);
  }
  return T;
}

}  // namespace settle::models
