// The paper's piecewise functions: sig, sat, Theta continuity, Xi's jump (MODEL.md §4, §6).
#include <gtest/gtest.h>

#include <cmath>

#include "models/functions.hpp"
#include "models/registry.hpp"
#include "models/signals.hpp"

using namespace settle::models;

TEST(Functions, SigIsSignedPower) {
  EXPECT_DOUBLE_EQ(sig(-8.0, 1.0 / 3.0), -2.0);
  EXPECT_DOUBLE_EQ(sig(9.0, 0.5), 3.0);
  EXPECT_EQ(sig(0.0, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(sig(-2.0, 2.0), -4.0);
}

TEST(Functions, SatClipsAndBranchIsExplicit) {
  EXPECT_EQ(sat(31.0, 30.0), 30.0);
  EXPECT_EQ(sat(-45.0, 30.0), -30.0);
  EXPECT_EQ(sat(12.5, 30.0), 12.5);
  // The branch, not the value, decides in the mode-locked form.
  EXPECT_EQ(sat_branch(29.0, 30.0, +1, +1), 30.0);
  EXPECT_EQ(sat_branch(-29.0, 30.0, -1, -1), -30.0);
  EXPECT_EQ(sat_branch(31.0, 30.0, -1, +1), 31.0);
}

TEST(Functions, ThetaIsContinuousWithSlopeJump) {
  for (double eps : {0.2, 0.1, 1.0, 3.0}) {
    for (auto [omega, sigma] : {std::pair{1.2, 1.0 / 3.0}, std::pair{1.5, 0.5}}) {
      const double in = theta(eps, omega, sigma, eps, false);
      const double out = theta(eps, omega, sigma, eps, true);
      EXPECT_NEAR(in, out, 1e-15 * std::abs(in));
      EXPECT_NEAR(in, std::pow(eps, sigma), 1e-15);
      EXPECT_NEAR(theta(-eps, omega, sigma, eps, true), -in, 1e-15);
      // one-sided slopes: sigma eps^(sigma-1) inside, omega eps^(sigma-1) outside
      const double h = 1e-7 * eps;
      const double slope_in = (in - theta(eps - h, omega, sigma, eps, false)) / h;
      const double slope_out = (theta(eps + h, omega, sigma, eps, true) - out) / h;
      EXPECT_NEAR(slope_in, sigma * std::pow(eps, sigma - 1), 1e-5 * std::abs(slope_in));
      EXPECT_NEAR(slope_out, omega * std::pow(eps, sigma - 1), 1e-5 * std::abs(slope_out));
    }
  }
}

TEST(Functions, XiPaperFormJumpsContinuousFormDoesNot) {
  const double eps = 0.1, beta = 1.0 / 3.0, alpha = 2.5;  // Table 1
  const double in_p = xi(eps, alpha, beta, eps, false, XiForm::Paper);
  const double out = xi(eps, alpha, beta, eps, true, XiForm::Paper);
  EXPECT_NEAR(in_p, 1.0, 1e-15);
  EXPECT_NEAR(out, std::cbrt(0.1), 1e-15);  // 0.464...
  EXPECT_GT(in_p - out, 0.5);
  const double in_c = xi(eps, alpha, beta, eps, false, XiForm::Continuous);
  EXPECT_NEAR(in_c, out, 1e-15);
  // With eps = 1 the paper form is continuous too.
  EXPECT_NEAR(xi(1.0, alpha, beta, 1.0, false, XiForm::Paper), xi(1.0, alpha, beta, 1.0, true, XiForm::Paper), 1e-15);
  EXPECT_NEAR(xi(-0.05, alpha, beta, eps, false, XiForm::Paper), -std::cbrt(0.5), 1e-15);
}

TEST(Signals, PaperReferenceStartsAtRestAndDerivativesAreExact) {
  ReferenceConfig rp;
  rp.info = static_cast<const ReferenceInfo*>(reference_family().find("paper_eq46"));
  const auto ref = rp.make(2);
  const Reference& r = *ref;
  VecN q, qd, qdd;
  r.eval(0.0, q, qd, qdd, false);
  EXPECT_NEAR(q[0], 0.2, 1e-15);
  EXPECT_NEAR(q[1], 2.0, 1e-15);
  EXPECT_NEAR(qd.norm(), 0.0, 1e-15);
  for (double t : {0.3, 1.7, 6.0}) {
    const double h = 1e-5;
    VecN a, ad, add, b, bd, bdd;
    r.eval(t - h, a, ad, add, false);
    r.eval(t + h, b, bd, bdd, false);
    r.eval(t, q, qd, qdd, false);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR((b[i] - a[i]) / (2 * h), qd[i], 1e-9);
      EXPECT_NEAR((bd[i] - ad[i]) / (2 * h), qdd[i], 1e-9);
    }
  }
}

TEST(Signals, PaperDisturbanceIsEq47) {
  DisturbanceConfig dp;
  dp.info = static_cast<const DisturbanceInfo*>(disturbance_family().find("paper_eq47"));
  Disturbance d(dp.terms(2), 2);
  VecN tau;
  for (double t : {0.0, 0.123, 2.5, 9.99}) {
    d.eval(t, tau);
    EXPECT_NEAR(tau[0], 2 * std::sin(t) + 0.5 * std::sin(200 * M_PI * t), 1e-12);
    EXPECT_NEAR(tau[1], 2 * std::cos(2 * t) + 0.5 * std::sin(200 * M_PI * t), 1e-12);
  }
}
