// The paper's three scenarios through the whole stack: every mode runs to t_f, the
// continuous mode converges under tighter tolerances, and every located event sits on its
// surface.
#include <gtest/gtest.h>

#include <cmath>

#include "data/run.hpp"
#include "data/scenario.hpp"
#include "models/arm.hpp"

using namespace settle;

namespace {
std::string scenario_path(const std::string& name) {
  return std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/" + name + ".toml";
}
data::RunResult run(const std::string& name, std::vector<std::string> ov = {}) {
  return data::simulate(data::load_scenario(scenario_path(name), ov));
}
// Signal value of joint i at row k.
double at(const data::RunResult& r, const char* sig, std::size_t k, int i) {
  const auto* c = r.trajectory.find(sig);
  EXPECT_NE(c, nullptr) << sig;
  return c ? c->data[k * c->width() + i] : NAN;
}
}  // namespace

class PaperModes : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(PaperModes, RunsToFinalTime) {
  const auto& [name, mode] = GetParam();
  const auto r = run(name, {"solver.mode=\"" + mode + "\"", "solver.output_rate=100"});
  ASSERT_TRUE(r.summary.ok()) << r.summary.message;
  EXPECT_NEAR(r.summary.t_end, 10.0, 1e-9);
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(std::isfinite(r.metrics.iae[i]));
    EXPECT_GT(r.metrics.iae[i], 0.0);
    EXPECT_GT(r.metrics.isv_m[i], 0.0);
    // The applied torque never exceeds the limit.
    const auto* tm = r.trajectory.find("tau_m");
    for (std::size_t k = 0; k < r.trajectory.size(); ++k)
      EXPECT_LE(std::abs(tm->data[2 * k + i]), 30.0 + 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllScenarios, PaperModes,
    ::testing::Combine(::testing::Values("paper_case1", "paper_case2_aso", "paper_case2_no_aso"),
                       ::testing::Values("continuous", "sampled", "rk4")),
    [](const auto& info) { return std::get<0>(info.param) + "_" + std::get<1>(info.param); });

TEST(Paper, Case2SelfConvergence) {
  const auto lo = run("paper_case2_aso", {"solver.rtol=1e-6", "solver.atol=1e-8", "solver.output_rate=0"});
  const auto hi = run("paper_case2_aso", {"solver.rtol=1e-9", "solver.atol=1e-11", "solver.output_rate=0"});
  ASSERT_TRUE(lo.summary.ok()) << lo.summary.message;
  ASSERT_TRUE(hi.summary.ok()) << hi.summary.message;
  for (int i = 0; i < 2; ++i) {
    const double rel = std::abs(lo.metrics.iae[i] - hi.metrics.iae[i]) / hi.metrics.iae[i];
    EXPECT_LT(rel, 3e-4) << "IAE joint " << i << ": " << lo.metrics.iae[i] << " vs " << hi.metrics.iae[i];
    EXPECT_LT(std::abs(lo.metrics.isv_m[i] - hi.metrics.isv_m[i]) / hi.metrics.isv_m[i], 3e-4);
  }
}

TEST(Paper, Case1ConvergesToManyDigits) {
  const auto a = run("paper_case1", {"solver.rtol=1e-8", "solver.atol=1e-10", "solver.output_rate=0"});
  const auto b = run("paper_case1", {"solver.rtol=1e-10", "solver.atol=1e-12", "solver.output_rate=0"});
  ASSERT_TRUE(a.summary.ok() && b.summary.ok());
  for (int i = 0; i < 2; ++i) {
    // Global error of a run at rtol 1e-8 is about 100 rtol: 5-6 digits.
    EXPECT_LT(std::abs(a.metrics.iae[i] - b.metrics.iae[i]), 1e-5 * b.metrics.iae[i]);
    EXPECT_LT(std::abs(a.metrics.isv_m[i] - b.metrics.isv_m[i]), 1e-5 * b.metrics.isv_m[i]);
  }
  // The same events, at the same instants.
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t k = 0; k < a.events.size(); ++k) {
    EXPECT_EQ(a.events[k].kind, b.events[k].kind);
    EXPECT_NEAR(a.events[k].t, b.events[k].t, 1e-6) << a.events[k].kind;
  }
}

TEST(Paper, Case1EventsSitOnTheirSurfaces) {
  const auto r = run("paper_case1", {"solver.rtol=1e-10", "solver.atol=1e-12"});
  ASSERT_TRUE(r.summary.ok());
  const auto& tr = r.trajectory;
  int sat = 0, theta = 0, xi = 0;
  for (std::size_t k = 0; k < tr.size(); ++k) {
    if (tr.kind[k] != 1) continue;  // left limit of an event
    for (const auto& e : r.events) {
      if (e.t != tr.t[k] || !e.located) continue;
      const int i = e.component;
      if (e.kind == "sat_upper" || e.kind == "sat_lower") {
        const double lim = e.kind == "sat_upper" ? 30.0 : -30.0;
        EXPECT_NEAR(at(r, "tau_c", k, i), lim, 1e-7) << "t = " << e.t;
        ++sat;
      } else if (e.kind == "theta1") {
        EXPECT_NEAR(std::abs(at(r, "e1", k, i)), 0.2, 1e-9);
        ++theta;
      } else if (e.kind == "theta2") {
        EXPECT_NEAR(std::abs(at(r, "e2", k, i)), 0.1, 1e-9);
        ++theta;
      } else if (e.kind == "xi") {
        EXPECT_NEAR(std::abs(at(r, "s", k, i)), 0.1, 1e-9);
        ++xi;
      }
    }
  }
  EXPECT_GT(sat, 0);
  EXPECT_GT(theta, 0);
  EXPECT_GT(xi, 0);
}

TEST(Paper, XiJumpInPaperFormAndNoneInContinuousForm) {
  for (const char* form : {"paper", "continuous"}) {
    const auto r = run("paper_case1", {std::string("controller.xi_form=\"") + form + "\""});
    ASSERT_TRUE(r.summary.ok());
    const auto& tr = r.trajectory;
    models::TwoLinkArm nominal(r.scenario.plant.nominal);
    int checked = 0;
    for (std::size_t k = 0; k + 1 < tr.size(); ++k) {
      if (tr.kind[k] != 1 || tr.kind[k + 1] != 2) continue;
      for (const auto& e : r.events) {
        if (e.t != tr.t[k] || e.kind != "xi" || !e.located) continue;
        // Is this joint's tau_c also crossing a saturation edge at this instant?
        const int i = e.component;
        const double jump_xi = at(r, "xi", k + 1, i) - at(r, "xi", k, i);
        models::VecN q(2);
        q << r.trajectory.find("q")->data[2 * k], r.trajectory.find("q")->data[2 * k + 1];
        models::MatN M;
        nominal.mass(q, M);
        const double a4 = r.scenario.controller.params.vec("controller.a4")[i];
        for (int j = 0; j < 2; ++j) {
          const double jump_tau = at(r, "tau_c", k + 1, j) - at(r, "tau_c", k, j);
          EXPECT_NEAR(jump_tau, M(j, i) * a4 * jump_xi, 1e-9 * (1 + std::abs(jump_tau)));
        }
        if (std::string(form) == "paper") {
          // inner 1 vs outer eps^beta = 0.1^(1/3): |jump| = 1 - 0.464
          EXPECT_NEAR(std::abs(jump_xi), 1.0 - std::cbrt(0.1), 1e-9);
        } else {
          EXPECT_NEAR(jump_xi, 0.0, 1e-12);
        }
        ++checked;
      }
    }
    EXPECT_GT(checked, 0) << form;
  }
}
