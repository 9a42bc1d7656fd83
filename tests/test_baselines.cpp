// The Case 1 baselines of BASELINES.md: each one's nominal identity (with the exact model, no
// disturbance and no saturation, s' from the closed loop equals the law's target) and their
// sliding on s = 0 through the Filippov switch, with no chattering of the integrator.
#include <gtest/gtest.h>

#include <cmath>

#include "data/run.hpp"
#include "data/scenario.hpp"

using namespace settle;

namespace {

// Case 1 made exact: true = nominal, no disturbance, an actuator limit never reached; the arm
// starts moving, so that s(0) != 0 (at rest s(0) = e1'(0) = 0: on the surface from the start).
data::Scenario nominal_case1(const std::string& kind, double t_final) {
  return data::load_scenario(std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/paper_case1.toml",
                             {"controller.kind=\"" + kind + "\"", "plant.true.m1=0.5", "plant.true.m2=1.5",
                              "plant.true.J1=5.0", "plant.true.J2=5.0", "disturbance.kind=\"none\"",
"plant.tau_max=[1e6, 1e6]", "plant.qd0=[0.5, -0.5]", "solver.t_final=" + std::to_string(t_final),
                              "solver.rtol=1e-10", "solver.atol=1e-12"});
}

const double* col(const data::RunResult& r, const std::string& name) {
  const auto* ch = r.trajectory.find(name);
  EXPECT_NE(ch, nullptr) << name;
  return ch ? ch->data.data() : nullptr;
}

int count(const data::RunResult& r, const std::string& kind) {
  int k = 0;
  for (const auto& e : r.events) k += e.kind == kind;
  return k;
}

}  // namespace

TEST(Baselines, AfnitsmcNominalIdentity) {
  // s' = -k-hat sign(s) on every row: off the surface with sign = its side, on it with the
  // equivalent value, which the exact model makes 0 (so s' = 0 there).
  const auto r = data::simulate(nominal_case1("afnitsmc", 3.0));
  ASSERT_TRUE(r.summary.ok()) << r.summary.message;
  const double *sdot = col(r, "s_dot"), *sgn = col(r, "xi"), *k = col(r, "k_hat"), *s = col(r, "s");
  ASSERT_TRUE(sdot && sgn && k && s);
  double worst = 0.0, worst_slide = 0.0;
  for (std::size_t i = 0; i < r.trajectory.size(); ++i) {
    for (int j = 0; j < 2; ++j) {
      const double target = -k[2 * i + j] * sgn[2 * i + j];
      worst = std::max(worst, std::abs(sdot[2 * i + j] - target) / std::max(1.0, std::abs(target)));
      if (std::abs(sgn[2 * i + j]) < 1.0) worst_slide = std::max(worst_slide, std::abs(sgn[2 * i + j]));
    }
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(worst_slide, 1e-6) << "the exact model needs no switching once s = 0";
  // Both joints reach s = 0 at a located event and slide to the end.
  EXPECT_EQ(count(r, "sign_slide"), 2);
  EXPECT_EQ(count(r, "sign_leave"), 0);
  const std::size_t last = r.trajectory.size() - 1;
  EXPECT_LT(std::abs(s[2 * last]), 1e-9);
  EXPECT_LT(std::abs(s[2 * last + 1]), 1e-9);
  // Reaching s_i = 0 in finite time: |s_i| falls at the rate k-hat_i >= k0 = 0.5.
  for (const auto& e : r.events) {
    if (e.kind == "sign_slide") {
      EXPECT_LT(e.t, 0.5 / 0.5 + 1e-9) << "joint " << e.component;
    }
  }
}

TEST(Baselines, AnftsmcNominalIdentity) {
  // s' = -k2 lambda2 |e'|^(lambda2-1) rho sign(s) with e = q - q_r.
  const auto r = data::simulate(nominal_case1("anftsmc", 3.0));
  ASSERT_TRUE(r.summary.ok()) << r.summary.message;
  const auto& P = r.scenario.controller.params;
  const double an_k2 = P.number("controller.anftsmc.k2"), an_lambda2 = P.number("controller.anftsmc.lambda2");
  const double *sdot = col(r, "s_dot"), *sgn = col(r, "sign_s"), *rho = col(r, "rho"), *e1d = col(r, "e1_dot");
  ASSERT_TRUE(sdot && sgn && rho && e1d);
  // Once a joint's finite-time arrival holds, its switch holds e1' = 0 and its powers are
  // evaluated on the equilibrium (issue 12): the identity is the free joint's.
  double held_from[2] = {INFINITY, INFINITY};
  for (const auto& e : r.events)
    if (e.kind == "arrival" && e.component >= 0 && e.component < 2) held_from[e.component] = std::min(held_from[e.component], e.t);
  double worst = 0.0;
  for (std::size_t i = 0; i < r.trajectory.size(); ++i) {
    for (int j = 0; j < 2; ++j) {
      if (r.trajectory.t[i] >= held_from[j]) continue;
      const double ed = -e1d[2 * i + j];  // e' = q' - q_r'
      const double target = -an_k2 * an_lambda2 * std::pow(std::abs(ed), an_lambda2 - 1.0) * rho[i] * sgn[2 * i + j];
      worst = std::max(worst, std::abs(sdot[2 * i + j] - target) / std::max(1.0, std::abs(target)));
    }
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GE(count(r, "sign_slide"), 1);
}

TEST(Baselines, AdaptiveGainsAreStatesAndGrowWithS) {
  // k-hat' = gamma |s| and k_j-hat' = gamma_j ||s|| ||x||^j: non-decreasing states from
  // their initial values.
  for (const char* kind : {"afnitsmc", "anftsmc"}) {
    const auto r = data::simulate(nominal_case1(kind, 1.0));
    ASSERT_TRUE(r.summary.ok()) << r.summary.message;
    const std::string name = std::string(kind) == "afnitsmc" ? "k_hat" : "rho_hat";
    const auto* ch = r.trajectory.find(name);
    ASSERT_NE(ch, nullptr) << kind;
    const int w = ch->rows * ch->cols;
    for (std::size_t i = 1; i < r.trajectory.size(); ++i)
      for (int j = 0; j < w; ++j) ASSERT_GE(ch->data[w * i + j], ch->data[w * (i - 1) + j] - 1e-12) << kind;
    EXPECT_GT(ch->data[w * (r.trajectory.size() - 1)], ch->data[0]) << kind;
  }
}

TEST(Baselines, SampledModeChattersContinuousModeDoesNot) {
  // AFNITSMC on Case 1 (true = 1.2 nominal, disturbance eq 47): the continuous run slides on
  // s = 0 with a handful of events; the 1 ms digital controller switches sign every few
  // samples (the physical chattering of SOLVER.md item 4).
  const std::string f = std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/paper_case1.toml";
  const auto c = data::simulate(data::load_scenario(f, {"controller.kind=\"afnitsmc\"", "solver.t_final=2"}));
  const auto s = data::simulate(data::load_scenario(f, {"controller.kind=\"afnitsmc\"", "solver.t_final=2", "solver.mode=\"sampled\""}));
  ASSERT_TRUE(c.summary.ok()) << c.summary.message;
  ASSERT_TRUE(s.summary.ok()) << s.summary.message;
  EXPECT_GE(count(c, "sign_slide"), 2);
  EXPECT_LT(c.events.size(), 200u);
  // Sign changes of tau_sw in the sampled run: the held sign flips between samples.
  const auto* sg = s.trajectory.find("xi");
  ASSERT_NE(sg, nullptr);
  int flips = 0;
  for (std::size_t i = 1; i < s.trajectory.size(); ++i) flips += sg->data[2 * i] * sg->data[2 * (i - 1)] < 0;
  EXPECT_GT(flips, 100);
}

TEST(Baselines, StartOnTheSurfaceConvergesUnderTighterTolerances) {
  // Case 1 starts at rest, so s(0) = 0 on both joints while joint 1 is saturated: the sign
  // switches sit on their surfaces at t0 and cross at round-off. Their sides come from the
  // flow, not from the sign of g at 1e-16, so the run does not depend on the tolerances
  // (before: IAE of joint 1 moved by 2e-3 relative between rtol 1e-8 and 1e-9; now IAE agrees
  // to 1e-6 and ISV to 1e-5).
  const std::string f = std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/paper_case1.toml";
  for (const char* kind : {"afnitsmc", "anftsmc"}) {
    auto run = [&](const char* rtol, const char* atol) {
      return data::simulate(data::load_scenario(f, {std::string("controller.kind=\"") + kind + "\"", "solver.t_final=1.0",
                                                    std::string("solver.rtol=") + rtol, std::string("solver.atol=") + atol}));
    };
    // rtol 1e-9 / atol 1e-11 is the setting at which the side rules used to alternate at t0.
    const auto b = run("1e-10", "1e-12");
    ASSERT_TRUE(b.summary.ok()) << kind;
    for (const auto& tol : {std::pair<const char*, const char*>{"1e-8", "1e-10"}, {"1e-9", "1e-11"}}) {
      const auto a = run(tol.first, tol.second);
      ASSERT_TRUE(a.summary.ok()) << kind;
      for (int j = 0; j < 2; ++j) {
        EXPECT_NEAR(a.metrics.iae[j], b.metrics.iae[j], 1e-6 * b.metrics.iae[j]) << kind << " rtol " << tol.first << " joint " << j + 1;
        // measured 2.7e-6 (AFNITSMC, whose sign leaves and re-enters at 100 Hz while k-hat adapts)
        EXPECT_NEAR(a.metrics.isv_m[j], b.metrics.isv_m[j], 1e-5 * b.metrics.isv_m[j]) << kind << " rtol " << tol.first << " joint " << j + 1;
      }
      // tau_m never exceeds the actuator limit (a saturation side left inconsistent would).
      const auto* tm = a.trajectory.find("tau_m");
      ASSERT_NE(tm, nullptr);
      for (double v : tm->data) ASSERT_LE(std::abs(v), 30.0 + 1e-9) << kind << " rtol " << tol.first;
    }
  }
}
