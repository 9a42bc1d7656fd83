// Theorem 2 (MODEL.md §11): the simulated reaching time of the scalar CFFOP law equals the
// exact quadrature to 1e-8 relative; and a saturation edge located against its analytic time.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "models/approach_law.hpp"
#include "models/registry.hpp"
#include "solver/hybrid.hpp"

using namespace settle::models;
using settle::solver::Options;

namespace {

// Independent numerical quadrature of T = int_0^a d sigma / (rho1 sigma + rho2 Xi(sigma)):
// composite 20-point Gauss-Legendre; on the inner branch after sigma = u^(1/(1-beta)), which
// removes the endpoint singularity. Nothing here shares code with cffop_travel_time.
double gl_integrate(const std::function<double(double)>& f, double a, double b, int panels) {
  static const double x[10] = {0.0765265211334973, 0.2277858511416451, 0.3737060887154195,
                               0.5108670019508271, 0.6360536807265150, 0.7463319064601508,
                               0.8391169718222188, 0.9122344282513259, 0.9639719272779138,
                               0.9931285991850949};
  static const double w[10] = {0.1527533871307258, 0.1491729864726037, 0.1420961093183820,
                               0.1316886384491766, 0.1181945319615184, 0.1019301198172404,
                               0.0832767415767048, 0.0626720483341091, 0.0406014298003869,
                               0.0176140071391521};
  double sum = 0;
  const double h = (b - a) / panels;
  for (int p = 0; p < panels; ++p) {
    const double m = a + (p + 0.5) * h, r = 0.5 * h;
    for (int k = 0; k < 10; ++k) sum += w[k] * r * (f(m - r * x[k]) + f(m + r * x[k]));
  }
  return sum;
}

double quadrature_time(const ApproachParams& p) {
  const double a = p.s0;
  auto xi_in = [&](double s) { return p.xi_form == XiForm::Paper ? std::pow(s / p.eps, p.beta) : std::pow(s, p.beta); };
  auto xi_out = [&](double s) { return std::pow(p.eps, p.beta - p.alpha) * std::pow(s, p.alpha); };
  const double g = 1.0 / (1.0 - p.beta);
  auto inner = [&](double u) {  // sigma = u^g, d sigma = g u^(g-1) du
    const double s = std::pow(u, g);
    return g * std::pow(u, g - 1) / (p.rho1 * s + p.rho2 * xi_in(s));
  };
  auto outer = [&](double s) { return 1.0 / (p.rho1 * s + p.rho2 * xi_out(s)); };
  const double e = std::min(a, p.eps);
  double T = gl_integrate(inner, 0.0, std::pow(e, 1.0 - p.beta), 200);
  if (a > p.eps) T += gl_integrate(outer, p.eps, a, 200);
  return T;
}

// The approach-law settings of Figures 3 and 4 (MODEL.md §12), without disturbance.
std::vector<ApproachParams> figure_settings(XiForm form) {
  ApproachParams f3;  // Figure 3: rho1 = rho2 = 1, eps 0.5, alpha 2, beta 0.5, s0 = 2
  f3.xi_form = form;
  ApproachParams f4;  // Figure 4 gains: rho1 5, rho2 6, eps 0.2, alpha 2, beta 0.25
  f4.rho1 = 5; f4.rho2 = 6; f4.eps = 0.2; f4.alpha = 2; f4.beta = 0.25; f4.xi_form = form;
  return {f3, f4};
}

// Integrate the scalar system with tight tolerances and no uniform output.
settle::solver::Summary integrate_tight(ApproachLawSystem& sys, double t_final, double rtol,
                                        double atol) {
  Options o;
  o.t_final = t_final;
  o.rtol = rtol;
  o.atol = atol;
  o.output_dt = 0;
  return settle::solver::integrate(sys, o);
}

struct ReachResult { double t_band; double T_sim; long steps; };

ReachResult simulate_reach(ApproachParams p, double band, double rtol) {
  p.band = band;
  ApproachLawSystem sys(p);
  auto sum = integrate_tight(sys, 100.0, rtol, 1e-16);
  EXPECT_EQ(sum.status, settle::solver::Status::Terminated) << sum.message;
  // The band root is located at |s| = band; the tail below it is the exact nominal tail.
  return {sum.t_end, sum.t_end + cffop_travel_time(p, band, 0.0), sum.stats.steps};
}

}  // namespace

TEST(Theorem2, ClosedFormMatchesIndependentQuadrature) {
  for (auto form : {XiForm::Paper, XiForm::Continuous}) {
    for (const auto& p : figure_settings(form)) {
      const double Tc = cffop_travel_time(p, p.s0, 0.0), Tq = quadrature_time(p);
      EXPECT_NEAR(Tc, Tq, 1e-12 * Tq);
    }
  }
}

TEST(Theorem2, SimulatedReachingTimeEqualsQuadrature) {
  for (auto form : {XiForm::Paper, XiForm::Continuous}) {
    for (const auto& p : figure_settings(form)) {
      const double T = quadrature_time(p);
      const auto r = simulate_reach(p, 1e-9, 1e-12);
      EXPECT_NEAR(r.T_sim, T, 1e-8 * T) << "band reached at " << r.t_band;
      // The tail is not negligible at this accuracy: stopping at the band would be wrong.
      EXPECT_GT(T - r.t_band, 1e-7 * T);
    }
  }
}

TEST(Theorem2, XiEventIsLocatedAtTheBranchSurface) {
  ApproachParams p;  // Figure 3
  p.band = 1e-6;
  ApproachLawSystem sys(p);
  auto sum = integrate_tight(sys, 50, 1e-12, 1e-16);
  ASSERT_EQ(sum.status, settle::solver::Status::Terminated);
  ASSERT_GE(sum.events.size(), 2u);
  const auto& e = sum.events.front();
  EXPECT_EQ(e.root, sys.root_xi());
  EXPECT_EQ(e.direction, -1);
  EXPECT_NEAR(e.x[0], p.eps, 1e-12);
  // Time from s0 to eps on the outer branch, in closed form.
  const double t_eps = cffop_travel_time(p, p.s0, p.eps);
  EXPECT_NEAR(e.t, t_eps, 1e-10 * t_eps);
}

TEST(Saturation, ExitTimeMatchesAnalyticCrossing) {
  // s' = sat(-s - Xi(s)), |u| <= 1, s(0) = 2: saturated at -1 until rho1 s + (s/eps)^beta = 1
  // on the inner branch (eps 0.5, beta 0.5): with w = sqrt(s), w^2 + sqrt(2) w - 1 = 0.
  ApproachParams p;
  p.u_max = 1.0;
  p.band = 1e-3;
  ApproachLawSystem sys(p);
  auto sum = integrate_tight(sys, 50, 1e-12, 1e-15);
  ASSERT_EQ(sum.status, settle::solver::Status::Terminated) << sum.message;
  const double w = (-std::sqrt(2.0) + std::sqrt(6.0)) / 2.0, s_star = w * w;
  // Events in order: xi at s = eps (t = 1.5), sat exit at s*, band.
  int found = 0;
  for (const auto& e : sum.events) {
    if (e.root == sys.root_xi()) {
      EXPECT_NEAR(e.t, 2.0 - p.eps, 1e-11);
    }
    if (e.root == sys.root_sat_upper() + 1) {  // the lower edge u + u_max rises through 0
      ++found;
      EXPECT_EQ(e.direction, +1);
      EXPECT_NEAR(e.t, 2.0 - s_star, 1e-11);
      EXPECT_NEAR(e.x[0], s_star, 1e-11);
    }
  }
  EXPECT_EQ(found, 1);
  // After the exit the nominal law takes over: the band time is exit + travel(s*, band).
  EXPECT_NEAR(sum.t_end, 2.0 - s_star + cffop_travel_time(p, s_star, p.band), 1e-9);
}

TEST(Saturation, EntryTimeMatchesAnalyticCrossing) {
  // An unstable law u = s (rho1 = -1, rho2 = 0) from s0 = 0.1 with |u| <= 1: s = 0.1 e^t until
  // it enters saturation at t* = ln 10, then s' = 1.
  ApproachParams p;
  p.rho1 = -1.0;
  p.rho2 = 0.0;
  p.s0 = 0.1;
  p.u_max = 1.0;
  ApproachLawSystem sys(p);
  auto sum = integrate_tight(sys, 4.0, 1e-12, 1e-15);
  ASSERT_EQ(sum.status, settle::solver::Status::Ok) << sum.message;
  int found = 0;
  for (const auto& e : sum.events) {
    if (e.root != sys.root_sat_upper()) continue;
    ++found;
    EXPECT_EQ(e.direction, +1);
    EXPECT_NEAR(e.t, std::log(10.0), 1e-10);  // s grows like e^t: integration error, 2e-11 relative
    EXPECT_NEAR(e.x[0], 1.0, 1e-11);
  }
  EXPECT_EQ(found, 1);
  EXPECT_NEAR(sum.x_end[0], 1.0 + 4.0 - std::log(10.0), 1e-10);
  // integral of |s|: 0.1 (e^{t*} - 1) + the saturated ramp
  const double ts = std::log(10.0), T = 4.0 - ts;
  EXPECT_NEAR(sum.quad_end[0], 0.1 * (10.0 - 1.0) + T + 0.5 * T * T, 1e-9);
}

TEST(Quadratures, ExponentialLawIaeAndIsvMatchClosedForms) {
  // s' = -rho1 s - rho2 sign(s) from s0 > 0, Delta = 0: s = (s0 + c) e^{-rho1 t} - c with
  // c = rho2 / rho1 until it reaches 0 at T = ln(1 + s0 / c) / rho1, then it slides: u
  // chatters between -rho2 and +rho2 with mean 0 (docs/sliding.md). IAE = s0 / rho1 - c T
  // and ISV = integral of u^2 = rho1 s0^2 / 2 + rho2 s0 + rho2^2 (t_f - T) (the tuning
  // tests' analytic problem rests on these).
  ApproachParams p;
  p.law = settle::models::ReachingLaw::Exponential;
  p.rho1 = 1.7;
  p.rho2 = 0.6;
  p.s0 = 1.3;
  ApproachLawSystem sys(p);
  auto sum = integrate_tight(sys, 3.0, 1e-11, 1e-14);
  ASSERT_EQ(sum.status, settle::solver::Status::Ok) << sum.message;
  ASSERT_EQ(sum.quad_end.size(), 2u);
  const double c = p.rho2 / p.rho1, T = std::log(1.0 + p.s0 / c) / p.rho1;
  ASSERT_LT(T, 3.0);
  EXPECT_NEAR(sum.quad_end[0], p.s0 / p.rho1 - c * T, 1e-9);
  EXPECT_NEAR(sum.quad_end[1], p.rho1 * p.s0 * p.s0 / 2 + p.rho2 * p.s0 + p.rho2 * p.rho2 * (3.0 - T), 1e-9);
}

// --- the reaching-law library of the approach-law study (MODEL.md §12) ----------------------

namespace {

const ReachingLaw kExactLaws[] = {ReachingLaw::Cffop, ReachingLaw::Exponential, ReachingLaw::PowerRate,
                                  ReachingLaw::FastPower, ReachingLaw::DoublePower};

// f(sigma) of s' = -sign(s) f(|s|), written out again from MODEL.md §12 (not the model's code).
double law_magnitude(const ApproachParams& p, double x) {
  switch (p.law) {
    case ReachingLaw::Exponential: return p.rho1 * x + p.rho2;
    case ReachingLaw::PowerRate: return p.rho2 * std::pow(x, p.beta);
    case ReachingLaw::FastPower: return p.rho1 * x + p.rho2 * std::pow(x, p.beta);
    case ReachingLaw::DoublePower: return p.rho1 * std::pow(x, p.alpha) + p.rho2 * std::pow(x, p.beta);
    default: return NAN;
  }
}

// T = int_0^a dx / f(x) by Gauss-Legendre after x = u^g (g = 1/(1 - beta); the exponential
// law has no endpoint singularity, g = 1).
double independent_time(const ApproachParams& p) {
  if (p.law == ReachingLaw::Cffop) return quadrature_time(p);
  const double g = p.law == ReachingLaw::Exponential ? 1.0 : 1.0 / (1.0 - p.beta);
  auto f = [&](double u) { return g * std::pow(u, g - 1) / law_magnitude(p, std::pow(u, g)); };
  return gl_integrate(f, 0.0, std::pow(p.s0, 1.0 / g), 400);
}

std::vector<ApproachParams> law_settings(ReachingLaw law) {
  auto v = figure_settings(XiForm::Paper);
  for (auto& p : v) p.law = law;
  return v;
}

}  // namespace

TEST(ReachingLaws, ClosedFormsMatchIndependentQuadrature) {
  for (ReachingLaw law : kExactLaws) {
    for (const auto& p : law_settings(law)) {
      ASSERT_TRUE(has_exact_reaching_time(p));
      const double T = approach_reaching_time(p), Tq = independent_time(p);
      EXPECT_NEAR(T, Tq, 1e-12 * Tq) << reaching_law_name(law) << " rho1 " << p.rho1;
    }
  }
  ApproachParams sta;
  sta.law = ReachingLaw::SuperTwisting;
  EXPECT_FALSE(has_exact_reaching_time(sta));
  EXPECT_TRUE(std::isnan(approach_reaching_time(sta)));
}

TEST(ReachingLaws, ExponentialWithOutputLimitMatchesTheAnalyticTime) {
  // s' = -min(rho1 s + rho2, u_max): saturated down to c = (u_max - rho2)/rho1, then
  // ln(1 + rho1 c / rho2) / rho1.
  ApproachParams p;
  p.law = ReachingLaw::Exponential;
  p.rho1 = 5; p.rho2 = 6; p.u_max = 10; p.s0 = 2;
  const double c = (p.u_max - p.rho2) / p.rho1;
  const double T = (p.s0 - c) / p.u_max + std::log1p(p.rho1 * c / p.rho2) / p.rho1;
  EXPECT_NEAR(approach_reaching_time(p), T, 1e-14);
}

TEST(ReachingLaws, SimulatedReachingTimeEqualsQuadratureAndStaysAtZero) {
  // Each law under Delta = 0, with and without an output limit that is active at the start,
  // run past its reaching time: s reaches 0 at a located sign_slide event, at the exact time,
  // and the Filippov switch holds it there. A law with s' ~ sig^beta(s) near 0 meets the
  // surface tangentially, s ~ (T - t)^(1/(1-beta)), so the crossing of s = 0 itself is located
  // only to about (atol / c)^(1 - beta) (5e-8 relative measured for CFFOP): to 1e-6 here; the
  // band run below checks the reaching time to 1e-8 by locating |s| = 1e-6, where s' is
  // well away from 0, and adding the exact tail below it.
  for (ReachingLaw law : kExactLaws) {
    for (double u_max : {0.0, 10.0}) {
      for (auto p : law_settings(law)) {
        p.u_max = u_max;
        const double T = approach_reaching_time(p);
        ApproachLawSystem sys(p);
        const auto sum = integrate_tight(sys, T + 2.0, 1e-12, 1e-16);
        ASSERT_EQ(sum.status, settle::solver::Status::Ok) << sum.message;
        const settle::solver::Event* slide = nullptr;
        for (const auto& e : sum.events)
          if (e.root == sys.root_sign()) slide = &e;
        ASSERT_NE(slide, nullptr) << reaching_law_name(law);
        EXPECT_EQ(slide->side, 0) << reaching_law_name(law);
        const double tol = law == ReachingLaw::Exponential ? 1e-9 : 1e-6;
        EXPECT_NEAR(slide->t, T, tol * T) << reaching_law_name(law) << " u_max " << u_max << " rho1 " << p.rho1;
        EXPECT_EQ(sum.stats.sliding_entries, 1);
        EXPECT_LT(std::abs(sum.x_end[0]), 1e-14) << reaching_law_name(law);
        EXPECT_LT(sum.stats.steps, 5000) << reaching_law_name(law) << ": no crawl along s = 0";
        // The band and the exact tail.
        p.band = 1e-6;
        ApproachLawSystem banded(p);
        const auto b = integrate_tight(banded, T + 2.0, 1e-12, 1e-16);
        ASSERT_EQ(b.status, settle::solver::Status::Terminated) << b.message;
        EXPECT_NEAR(b.t_end + law_travel_time(p, p.band, 0.0), T, 1e-8 * T) << reaching_law_name(law);
      }
    }
  }
}

TEST(ReachingLaws, SuperTwistingHoldsTheSecondOrderSlidingSet) {
  // Delta = 0: V = k2 |s| + v^2/2 never increases (V' = -k1 k2 |s|^(1/2)); the run crosses
  // s = 0 a few times, reaches V = sta_hold and holds s' = 0, v constant. The hold instant
  // converges under tighter tolerances (a smaller level and atol).
  auto run = [](double rtol, double atol, double hold) {
    ApproachParams p;
    p.law = ReachingLaw::SuperTwisting;
    p.sta_hold = hold;
    ApproachLawSystem sys(p);
    const auto sum = integrate_tight(sys, 4.0, rtol, atol);
    EXPECT_EQ(sum.status, settle::solver::Status::Ok) << sum.message;
    double t_hold = NAN;
    int crossings = 0;
    for (const auto& e : sum.events) {
      if (e.root == sys.root_hold()) t_hold = e.t;
      if (e.root == sys.root_sign()) ++crossings;
    }
    EXPECT_GE(crossings, 3);
    EXPECT_LE(sys.twisting_level(4.0, sum.x_end.data()), hold * (1 + 1e-6));
    return t_hold;
  };
  const double t1 = run(1e-10, 1e-13, 1e-10), t2 = run(1e-12, 1e-15, 1e-12);
  ASSERT_TRUE(std::isfinite(t1) && std::isfinite(t2));
  EXPECT_NEAR(t1, t2, 1e-5 * t2);
  EXPECT_GT(t2, 2.0);  // the first crossings are near 1.04, 2.24, 2.43 s
  EXPECT_LT(t2, 2.6);
}
