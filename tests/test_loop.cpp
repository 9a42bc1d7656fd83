// The closed loop beyond the paper's scenarios: a step reference (a time event), Coulomb
// friction (plant events), and the sampled-data hold.
#include <gtest/gtest.h>

#include <cmath>

#include <fmt/format.h>

#include "data/run.hpp"
#include "data/scenario.hpp"

using namespace settle;

namespace {
data::Scenario scenario(std::vector<std::string> ov, const std::string& name = "paper_case1") {
  return data::load_scenario(std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/" + name + ".toml", ov);
}
}  // namespace

TEST(Loop, StepReferenceStopsAtTheStepAndSwitchesBranches) {
  auto sc = scenario({"reference.kind=\"step\"", "reference.initial=[0.5,1.5]",
                      "reference.final=[0.8,1.2]", "reference.step_time=1.0",
                      "disturbance.kind=\"none\"", "solver.t_final=3"});
  const auto r = data::simulate(sc);
  ASSERT_TRUE(r.summary.ok()) << r.summary.message;
  // e1 jumps by 0.3 at t = 1: the Theta1 branch of both joints switches there, unlocated
  // (a jump in time, not a crossing), and the integrator restarted exactly at the step.
  int at_step = 0;
  for (const auto& e : r.events)
    if (e.kind == "theta1" && std::abs(e.t - 1.0) < 1e-14) { ++at_step; EXPECT_FALSE(e.located); }
  EXPECT_EQ(at_step, 2);
  // Before the step the arm sits on the initial reference: e1 = 0 exactly.
  EXPECT_LT(r.metrics.iae[0], 0.3);
  EXPECT_GT(r.metrics.iae[0], 0.01);
}

TEST(Loop, StepAtFinalTimeEndsCleanly) {
  // The ref_step root fires exactly at t_final: the run ends there, it does not fail.
  auto sc = scenario({"reference.kind=\"step\"", "reference.initial=[0.5,1.5]",
                      "reference.final=[0.8,1.2]", "reference.step_time=0.5",
                      "solver.t_final=0.5"});
  const auto r = data::simulate(sc);
  ASSERT_TRUE(r.summary.ok()) << r.summary.message;
  EXPECT_NEAR(r.summary.t_end, 0.5, 1e-15);
}

TEST(Loop, AsoStartingOnTheBallIsFrozen) {
  // ||zeta(0)|| = zeta0 exactly: the closed ball of eq 25 freezes zeta from the start.
  auto sc = scenario({"controller.aso.zeta_init=[0.005,0.0]", "solver.t_final=0.5"}, "paper_case2_aso");
  const auto r = data::simulate(sc);
  ASSERT_TRUE(r.summary.ok()) << r.summary.message;
  const auto* z = r.trajectory.find("zeta");
  const auto* act = r.trajectory.find("aso_active");
  // (Output rows are interpolated: ARKODE's Hermite interpolant of a constant is constant to
  // round-off.)
  for (std::size_t k = 0; k < r.trajectory.size(); ++k) {
    EXPECT_NEAR(z->data[2 * k], 0.005, 1e-16);
    EXPECT_EQ(z->data[2 * k + 1], 0.0);
    EXPECT_EQ(act->data[k], 0.0);
  }
}

class Coulomb : public ::testing::TestWithParam<const char*> {};

TEST_P(Coulomb, FrictionEventsAndDissipation) {
  auto sc = scenario({"controller.kind=\"none\"", "disturbance.kind=\"none\"",
                      "plant.friction.coulomb=[0.4,0.3]", "plant.friction.viscous=[0.05,0.05]",
                      "plant.q0=[0.3,0.6]", "solver.t_final=8", "solver.rtol=1e-10",
                      "solver.atol=1e-12", std::string("solver.mode=\"") + GetParam() + "\""});
  const auto r = data::simulate(sc);
  ASSERT_TRUE(r.summary.ok()) << r.summary.message;
  const auto* E = r.trajectory.find("energy");
  const auto* qd = r.trajectory.find("qd");
  ASSERT_TRUE(E && qd);
  // Friction only dissipates: energy never rises (to integration accuracy).
  for (std::size_t k = 1; k < r.trajectory.size(); ++k)
    EXPECT_LE(E->data[k], E->data[k - 1] + 1e-8) << "t = " << r.trajectory.t[k];
  EXPECT_LT(E->data.back(), E->data.front() - 0.1);
  // Velocity reversals are located events with q' = 0 there.
  int n = 0;
  for (std::size_t k = 0; k < r.trajectory.size(); ++k) {
    if (r.trajectory.kind[k] != 1) continue;
    for (const auto& e : r.events) {
      if (e.kind != "coulomb" || e.t != r.trajectory.t[k]) continue;
      EXPECT_NEAR(qd->data[2 * k + e.component], 0.0, 1e-9);
      ++n;
    }
  }
  EXPECT_GE(n, 4);
}

// Continuous and sampled-data modes (in sampled mode the plant's surfaces are still located).
INSTANTIATE_TEST_SUITE_P(Modes, Coulomb, ::testing::Values("continuous", "sampled"));

TEST(Loop, SampledModeHoldsTheTorqueBetweenSamples) {
  auto sc = scenario({"solver.mode=\"sampled\"", "solver.step=0.01", "solver.output_rate=1000",
                      "solver.t_final=0.5"});
  const auto r = data::simulate(sc);
  ASSERT_TRUE(r.summary.ok()) << r.summary.message;
  const auto* tc = r.trajectory.find("tau_c");
  const auto& t = r.trajectory.t;
  // Within one 10 ms period tau_c is constant; it changes at the samples. The hold is
  // left-continuous: the row at a sample instant still shows the previous period's value.
  int changes_inside = 0, changes_at_samples = 0;
  for (std::size_t k = 1; k < r.trajectory.size(); ++k) {
    if (r.trajectory.kind[k] != 0 || r.trajectory.kind[k - 1] != 0) continue;
    const bool differs = tc->data[2 * k] != tc->data[2 * k - 2];
    const double period = std::floor((t[k] - 1e-9) / 0.01), prev = std::floor((t[k - 1] - 1e-9) / 0.01);
    if (differs && period == prev) ++changes_inside;
    if (differs && period != prev) ++changes_at_samples;
  }
  EXPECT_EQ(changes_inside, 0);
  EXPECT_GT(changes_at_samples, 10);
  // The controller's states hold z_k through the period too (its update lands at t_{k+1}).
  const auto* I = r.trajectory.find("I");
  for (std::size_t k = 1; k < r.trajectory.size(); ++k) {
    if (r.trajectory.kind[k] != 0 || r.trajectory.kind[k - 1] != 0) continue;
    if (std::floor((t[k] - 1e-9) / 0.01) == std::floor((t[k - 1] - 1e-9) / 0.01)) {
      // (rows between steps are interpolated: a held state is constant to round-off, ~5 ulp)
      EXPECT_NEAR(I->data[2 * k], I->data[2 * k - 2], 1e-14 * std::abs(I->data[2 * k])) << "t = " << t[k];
    }
  }
}

TEST(Loop, FixedStepEventBurstHitsTheEventLimit) {
  auto sc = scenario({"solver.mode=\"rk4\"", "solver.max_events=5"});
  const auto r = data::simulate(sc);
  EXPECT_EQ(r.summary.status, solver::Status::EventLimit) << r.summary.message;
  EXPECT_EQ(r.events.size(), 5u);
  EXPECT_LT(r.summary.t_end, 10.0);
}

TEST(Loop, ExactSurfaceRateMatchesTheTrajectory) {
  // s' and V1' come from the right-hand side; check them against central differences of the
  // recorded trajectory (an independent derivative), away from events and from the zero
  // crossings of e1, e2 and s, where the fractional powers make s' non-smooth.
  auto sc = scenario({"solver.t_final=0.6", "solver.output_rate=20000", "solver.rtol=1e-11",
                                 "solver.atol=1e-13"}, "paper_case2_aso");
  const auto r = data::simulate(sc);
  ASSERT_TRUE(r.summary.ok()) << r.summary.message;
  const auto& tr = r.trajectory;
  const auto *s = tr.find("s"), *sd = tr.find("s_dot"), *V = tr.find("V1"), *Vd = tr.find("V1_dot");
  const auto *e1 = tr.find("e1"), *e2 = tr.find("e2");
  ASSERT_TRUE(s && sd && V && Vd && e1 && e2);
  auto sign_change = [&](const data::Channel* c, std::size_t a, std::size_t b) {
    for (int i = 0; i < 2; ++i)
      if ((c->data[2 * a + i] > 0) != (c->data[2 * b + i] > 0)) return true;
    return false;
  };
  int checked = 0;
  for (std::size_t k = 2; k + 2 < tr.size(); ++k) {
    bool clean = true;
    for (std::size_t j = k - 2; j <= k + 2; ++j) clean = clean && tr.kind[j] == 0;
    if (!clean || sign_change(e1, k - 2, k + 2) || sign_change(e2, k - 2, k + 2) ||
        sign_change(s, k - 2, k + 2))
      continue;
    const double h = tr.t[k + 1] - tr.t[k];
    for (int i = 0; i < 2; ++i) {
      const double fd = (s->data[2 * (k + 1) + i] - s->data[2 * (k - 1) + i]) / (2 * h);
      EXPECT_NEAR(fd, sd->data[2 * k + i], 1e-3 * (1 + std::abs(fd))) << "t = " << tr.t[k];
    }
    const double fdV = (V->data[k + 1] - V->data[k - 1]) / (2 * h);
    EXPECT_NEAR(fdV, Vd->data[k], 1e-3 * (1 + std::abs(fdV))) << "t = " << tr.t[k];
    ++checked;
  }
  EXPECT_GT(checked, 10000);
}

TEST(Loop, ThresholdLevelsAreLocated) {
  // A verifier's settling band |e1_0| = 1e-3 and |s_1| = 1e-2: every crossing is a located
  // event sitting on the level, and the last downward crossing of e1 is a settling time.
  auto sc = scenario({"solver.t_final=3", "solver.rtol=1e-10", "solver.atol=1e-12"});
  const auto r = data::simulate(sc, {{"e1", 0, 1e-3}, {"s", 1, 1e-2}});
  ASSERT_TRUE(r.summary.ok()) << r.summary.message;
  const auto& tr = r.trajectory;
  int e1_hits = 0, s_hits = 0;
  for (std::size_t k = 0; k < tr.size(); ++k) {
    if (tr.kind[k] != 1) continue;
    for (const auto& e : r.events) {
      if (e.t != tr.t[k] || !e.located) continue;
      if (e.kind == "threshold_e1") {
        EXPECT_NEAR(std::abs(tr.find("e1")->data[2 * k]), 1e-3, 1e-12);
        ++e1_hits;
      } else if (e.kind == "threshold_s") {
        EXPECT_NEAR(std::abs(tr.find("s")->data[2 * k + 1]), 1e-2, 1e-11);
        ++s_hits;
      }
    }
  }
  EXPECT_GE(e1_hits, 1);
  EXPECT_GE(s_hits, 1);
  // Adding levels does not change the trajectory beyond the tolerance.
  const auto plain = data::simulate(sc);
  EXPECT_NEAR(r.metrics.iae[0], plain.metrics.iae[0], 1e-7 * plain.metrics.iae[0]);
}

TEST(Loop, RunsAreBitIdentical) {
  // The same scenario twice: every dataset equal to the bit (wall times aside).
  for (const char* mode : {"continuous", "sampled", "rk4"}) {
    auto sc = scenario({"solver.t_final=1", std::string("solver.mode=\"") + mode + "\""}, "paper_case2_aso");
    const auto a = data::simulate(sc), b = data::simulate(sc);
    ASSERT_EQ(a.trajectory.t, b.trajectory.t) << mode;
    ASSERT_EQ(a.trajectory.kind, b.trajectory.kind);
    for (std::size_t c = 0; c < a.trajectory.states.size(); ++c)
      EXPECT_EQ(a.trajectory.states[c].data, b.trajectory.states[c].data) << a.trajectory.states[c].name;
    for (std::size_t c = 0; c < a.trajectory.signals.size(); ++c)
      EXPECT_EQ(a.trajectory.signals[c].data, b.trajectory.signals[c].data) << a.trajectory.signals[c].name;
    EXPECT_EQ(a.summary.quad_end, b.summary.quad_end);
    ASSERT_EQ(a.events.size(), b.events.size());
    for (std::size_t k = 0; k < a.events.size(); ++k) EXPECT_EQ(a.events[k].t, b.events[k].t);
  }
}

// solver.diverge_e1: the run ends at the located instant |e1| of a joint reaches the bound,
// status diverged, at the time the same level is located as a threshold in a run without the
// bound; a start beyond the bound has diverged at t0. Deterministic limits only.
TEST(Loop, ADivergenceBoundEndsTheRunAtItsLocatedCrossing) {
  // Case 1 started on its reference, whose error then rises (the uncertainty and the
  // disturbance) to a peak: a bound halfway is crossed upwards.
  std::vector<std::string> base = {"solver.t_final=2.0", "solver.rtol=1e-10", "solver.atol=1e-12"};
  {
    const auto ref = data::simulate(scenario(base));
    const auto *qr = ref.trajectory.find("q_r"), *qrd = ref.trajectory.find("q_r_dot");
    ASSERT_TRUE(qr && qrd);
    base.push_back(fmt::format("plant.q0=[{:.17g},{:.17g}]", qr->data[0], qr->data[1]));
    base.push_back(fmt::format("plant.qd0=[{:.17g},{:.17g}]", qrd->data[0], qrd->data[1]));
  }
  const auto probe = data::simulate(scenario(base));
  const auto* pe = probe.trajectory.find("e1");
  ASSERT_NE(pe, nullptr);
  double peak = 0, start = 0;
  for (int j = 0; j < 2; ++j) start = std::max(start, std::abs(pe->data[static_cast<std::size_t>(j)]));
  for (double v : pe->data) peak = std::max(peak, std::abs(v));
  ASSERT_GT(peak, 2 * start + 1e-6) << "the error does not rise: no crossing to test";
  const double bound = start + 0.5 * (peak - start);
  const auto free = data::simulate(scenario(base), {{"e1", 0, bound}, {"e1", 1, bound}});
  ASSERT_TRUE(free.summary.ok()) << free.summary.message;
  double first = INFINITY;
  int joint = -1;
  for (const auto& e : free.events)
    if (e.kind == "threshold_e1" && e.direction > 0 && e.t < first) first = e.t, joint = e.component;
  ASSERT_TRUE(std::isfinite(first)) << "no located crossing of the bound to compare with";
  auto with = base;
  with.push_back(fmt::format("solver.diverge_e1={:.17g}", bound));
  const auto cut = data::simulate(scenario(with));
  EXPECT_EQ(cut.summary.status, solver::Status::Diverged) << cut.summary.message;
  EXPECT_NEAR(cut.summary.t_end, first, 1e-9);
  EXPECT_NE(cut.summary.message.find(fmt::format("(component {})", joint + 1)), std::string::npos) << cut.summary.message;
  // The last row is on the bound.
  const auto* e1 = cut.trajectory.find("e1");
  ASSERT_NE(e1, nullptr);
  const std::size_t last = cut.trajectory.size() - 1;
  EXPECT_NEAR(std::abs(e1->data[last * 2 + static_cast<std::size_t>(joint)]), bound, 1e-9);
  // A start beyond the bound: diverged at t0, without a step.
  auto beyond = base;
  beyond.push_back("plant.q0=[1.0,2.8]");
  beyond.push_back("solver.diverge_e1=0.5");
  const auto at0 = data::simulate(scenario(beyond));
  EXPECT_EQ(at0.summary.status, solver::Status::Diverged) << at0.summary.message;
  EXPECT_EQ(at0.summary.t_end, 0.0);
  EXPECT_NE(at0.summary.message.find("diverged at the start"), std::string::npos) << at0.summary.message;
}

// solver.max_rhs_evals stops the run at the same evaluation on every machine: twice the same
// point, status step_limit, and below the budget an unlimited run's numbers unchanged.
TEST(Loop, ARightHandSideBudgetStopsWhereTheInputsSay) {
  const std::vector<std::string> base = {"solver.t_final=1.0", "solver.max_rhs_evals=5000"};
  const auto a = data::simulate(scenario(base)), b = data::simulate(scenario(base));
  EXPECT_EQ(a.summary.status, solver::Status::StepLimit) << a.summary.message;
  EXPECT_NE(a.summary.message.find("solver.max_rhs_evals"), std::string::npos) << a.summary.message;
  EXPECT_EQ(a.summary.t_end, b.summary.t_end);
  EXPECT_EQ(a.metrics.iae, b.metrics.iae);
  EXPECT_LT(a.summary.t_end, 1.0);
  const auto free = data::simulate(scenario({"solver.t_final=1.0"}));
  const auto roomy = data::simulate(scenario({"solver.t_final=1.0", "solver.max_rhs_evals=100000000"}));
  EXPECT_TRUE(roomy.summary.ok());
  EXPECT_EQ(free.metrics.iae, roomy.metrics.iae);
}
