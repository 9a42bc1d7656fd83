// Sliding through the actuator limits (issue 12): the Filippov weights, the saturated relay
// against its closed form and against Siconos, Coulomb sticking, finite-time arrival, the
// sampled-data limit of the shipped systems, and runs that say they cannot be trusted.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cli_helpers.hpp"
#include "data/run.hpp"
#include "data/scenario.hpp"
#include "solver/hybrid.hpp"
#include "solver/sliding.hpp"

namespace {

using settle::data::RunResult;
using settle::data::simulate;
using namespace settle::solver;

std::string scenario(const std::string& name) { return std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/" + name; }

RunResult run(const std::string& name, std::vector<std::string> sets) {
  return simulate(settle::data::load_scenario(scenario(name), sets));
}

// --- the weights --------------------------------------------------------------------------

TEST(SlidingWeights, AffineRatesAreSolvedExactlyInOneStep) {
  // r_v = a + B sigma_v: the weights' mean rate is a + B lambda, so lambda = B^-1 (target - a).
  const double a[2] = {0.3, -0.2}, B[2][2] = {{-2.0, 0.4}, {0.3, -1.5}}, target[2] = {0.01, -0.02};
  double rates[8];
  for (int v = 0; v < 4; ++v)
    for (int i = 0; i < 2; ++i)
      rates[v * 2 + i] = a[i] + B[i][0] * vertex_side(v, 0) + B[i][1] * vertex_side(v, 1);
  const SlideResult r = solve_sliding(2, rates, target);
  ASSERT_EQ(r.status, SlideSolve::Solved);
  const double det = B[0][0] * B[1][1] - B[0][1] * B[1][0];
  const double l0 = ((target[0] - a[0]) * B[1][1] - B[0][1] * (target[1] - a[1])) / det;
  const double l1 = (B[0][0] * (target[1] - a[1]) - B[1][0] * (target[0] - a[0])) / det;
  EXPECT_NEAR(r.lambda[0], l0, 1e-15);
  EXPECT_NEAR(r.lambda[1], l1, 1e-15);
  EXPECT_LE(r.iterations, 2);
  EXPECT_TRUE(r.attractive());
  double wsum = 0;
  for (int v = 0; v < 4; ++v) wsum += r.weights[v];
  EXPECT_NEAR(wsum, 1.0, 1e-15);
}

TEST(SlidingWeights, MultilinearRatesConvergeToTheirRoot) {
  // A coupling term c sigma_0 sigma_1 (a saturated input at some vertices): Newton reaches a
  // residual at round-off of the rates.
  const double target[2] = {0.0, 0.0};
  double rates[8];
  for (int v = 0; v < 4; ++v) {
    const double s0 = vertex_side(v, 0), s1 = vertex_side(v, 1);
    rates[v * 2 + 0] = 0.4 - 2.0 * s0 + 0.5 * s1 + 0.6 * s0 * s1;
    rates[v * 2 + 1] = -0.3 + 0.2 * s0 - 1.7 * s1 - 0.4 * s0 * s1;
  }
  const SlideResult r = solve_sliding(2, rates, target);
  ASSERT_EQ(r.status, SlideSolve::Solved);
  double R[2] = {0, 0};
  for (int v = 0; v < 4; ++v)
    for (int i = 0; i < 2; ++i) R[i] += r.weights[v] * rates[v * 2 + i];
  EXPECT_LT(std::abs(R[0]), 1e-13);
  EXPECT_LT(std::abs(R[1]), 1e-13);
  EXPECT_TRUE(r.attractive());
}

TEST(SlidingWeights, ContradictingSurfacesHaveNoWeights) {
  // Two surfaces whose rates move together but whose targets differ: rank 1, inconsistent.
  double rates[8];
  for (int v = 0; v < 4; ++v) {
    const double m = -(vertex_side(v, 0) + vertex_side(v, 1));
    rates[v * 2 + 0] = m + 0.3;
    rates[v * 2 + 1] = m - 0.3;
  }
  const double target[2] = {0.0, 0.0};
  const SlideResult r = solve_sliding(2, rates, target);
  EXPECT_EQ(r.status, SlideSolve::Singular);
  EXPECT_FALSE(r.attractive());
}

TEST(SlidingWeights, ASwitchThatDoesNotActOnItsSurfaceIsNotASlidingSurface) {
  // Equal rates on both sides (a continuous field across the surface): singular, never held.
  const double rates[2] = {0.7, 0.7}, target[1] = {0.0};
  const SlideResult r = solve_sliding(1, rates, target);
  EXPECT_EQ(r.status, SlideSolve::Singular);
  EXPECT_FALSE(r.attractive());
  // Both sides pointing out: solvable, but not attractive.
  const double out[2] = {1.0, -1.0};
  EXPECT_FALSE(solve_sliding(1, out, target).attractive());
}

// --- the relay through the limit (the first measured case) -----------------------

// s' = -30 + Delta(t) from s(0) = 2 until s reaches 0, Delta = 5 sin t + 0.5 sin(200 pi t):
// s(t) = 2 - 30 t + 5 (1 - cos t) + w (1 - cos(200 pi t)), w = 0.5 / (200 pi).
struct Reaching {
  double T = 0, integral = 0;
};
Reaching saturated_relay_reaching() {
  const double w = 0.5 / (200.0 * M_PI), om = 200.0 * M_PI;
  auto s = [&](double t) { return 2.0 - 30.0 * t + 5.0 * (1.0 - std::cos(t)) + w * (1.0 - std::cos(om * t)); };
  double lo = 0.0, hi = 0.1;  // s' <= -30 + 5.5 < 0: one root, bracketed
  for (int k = 0; k < 200; ++k) (s(0.5 * (lo + hi)) > 0 ? lo : hi) = 0.5 * (lo + hi);
  Reaching r;
  r.T = 0.5 * (lo + hi);
  const double T = r.T;
  r.integral = 2.0 * T - 15.0 * T * T + 5.0 * (T - std::sin(T)) + w * (T - std::sin(om * T) / om);
  return r;
}

TEST(SaturatedRelay, SignTermBeyondTheLimitSlidesWithTheClosedFormIntegral) {
  // approach_fig4 with the exponential law and rho2 = 40 > u_max = 30: u = -30 until s = 0,
  // then sliding (|Delta| <= 5.5 < 30) with u chattering between -30 and +30.
  const RunResult r = run("approach_fig4.toml", {"approach.law=\"exponential\"", "approach.rho2=40.0"});
  ASSERT_EQ(r.summary.status, Status::Ok) << r.summary.message;
  EXPECT_TRUE(r.summary.trusted()) << r.summary.suspicion_report();
  const Reaching ex = saturated_relay_reaching();
  EXPECT_NEAR(r.metrics.iae[0] / ex.integral - 1.0, 0.0, 1e-6) << "integral of |s|, exact " << ex.integral;
  EXPECT_LT(std::abs(r.summary.x_end[0]), 1e-10);
  EXPECT_EQ(r.summary.stats.sliding_entries, 1);
  // The located entry at the analytic reaching time.
  bool found = false;
  for (const auto& e : r.events)
    if (e.kind == "sign_slide") { found = true; EXPECT_NEAR(e.t, ex.T, 1e-9); }
  EXPECT_TRUE(found);
  // |u| = 30 throughout, on the surface too (the mean square of the chattering input).
  EXPECT_NEAR(r.metrics.isv_m[0], 900.0 * 3.0, 1e-6);
}

TEST(SaturatedRelay, WithoutADisturbanceItSlidesInsteadOfGoingZeno) {
  // approach_fig3, exponential, rho1 = 5, rho2 = 40, u_max = 30: s' = -30 until s = 0 at
  // t = 1/15, then s = 0: integral of |s| = 1/15 exactly. It used to stop with zeno at 0.2 s.
  const RunResult r = run("approach_fig3.toml", {"approach.law=\"exponential\"", "approach.rho1=5.0", "approach.rho2=40.0",
                                                 "approach.u_max=30.0"});
  ASSERT_EQ(r.summary.status, Status::Ok) << r.summary.message;
  EXPECT_TRUE(r.summary.trusted()) << r.summary.suspicion_report();
  EXPECT_NEAR(r.metrics.iae[0], 1.0 / 15.0, 1e-10);
  EXPECT_LT(std::abs(r.summary.x_end[0]), 1e-12);
}

TEST(SaturatedRelay, AgreesWithSiconosEventCapturingTimeStepping) {
  // The peer: Siconos' Moreau-Jean time-stepping with the relay law solved as a
  // complementarity problem at every step (tests/siconos_peer.py, python3-siconos). Its
  // error at h = 1e-4 is O(h^2) in the integral here (measured 2e-8 against the closed form).
  const auto peer = settle_test::sh(std::string(SETTLE_PYTHON3) + " " + SETTLE_SOURCE_DIR + "/tests/siconos_peer.py --case relay_sat --h 1e-4");
  ASSERT_EQ(peer.code, 0) << peer.text;
  const auto key = peer.text.find("\"integral_abs_s\": ");
  ASSERT_NE(key, std::string::npos) << peer.text;
  const double siconos = std::stod(peer.text.substr(key + 18));
  const RunResult r = run("approach_fig4.toml", {"approach.law=\"exponential\"", "approach.rho2=40.0"});
  EXPECT_NEAR(r.metrics.iae[0] / siconos - 1.0, 0.0, 2e-6) << "settle " << r.metrics.iae[0] << ", Siconos " << siconos;
  const auto end = peer.text.find("\"max_abs_s_after_1s\": ");
  ASSERT_NE(end, std::string::npos);
  EXPECT_LT(std::stod(peer.text.substr(end + 22)), 1e-12);  // the peer holds s = 0 too
}

// --- Coulomb friction ---------------------------------------------------------------------

std::vector<std::string> passive(double coulomb, double q1, double q2) {
  return {"controller.kind=\"none\"", "disturbance.kind=\"none\"",
          "plant.friction.coulomb=[" + std::to_string(coulomb) + ", " + std::to_string(coulomb) + "]",
          "plant.q0=[" + std::to_string(q1) + ", " + std::to_string(q2) + "]", "solver.t_final=2.0"};
}

TEST(Coulomb, StaticFrictionAboveGravityHoldsTheArm) {
  // At rest where |G| < f_c on both joints: sticking is sliding on q' = 0; the arm must not
  // move and its energy must not change (it used to fall and gain hundreds of joules).
  const RunResult r = run("paper_case1.toml", passive(40.0, 0.3, 0.5));
  ASSERT_EQ(r.summary.status, Status::Ok) << r.summary.message;
  EXPECT_TRUE(r.summary.trusted()) << r.summary.suspicion_report();
  const auto* E = r.trajectory.find("energy");
  ASSERT_NE(E, nullptr);
  for (double e : E->data) EXPECT_NEAR(e, E->data.front(), 1e-9);
  EXPECT_LT(std::abs(r.summary.x_end[2]), 1e-9);
  EXPECT_LT(std::abs(r.summary.x_end[3]), 1e-9);
  EXPECT_EQ(r.summary.stats.events_by_kind.at("coulomb_slide"), 2);
}

TEST(Coulomb, FrictionNeverAddsEnergy) {
  // Friction below gravity: the arm falls, swings and may stick; its mechanical energy never
  // rises (the friction's power -f_c |q'| is never positive), whatever the modes do.
  for (double fc : {2.0, 6.0, 12.0}) {
    const RunResult r = run("paper_case1.toml", passive(fc, 0.3, 0.5));
    ASSERT_EQ(r.summary.status, Status::Ok) << r.summary.message;
    EXPECT_TRUE(r.summary.trusted()) << fc << ": " << r.summary.suspicion_report();
    const auto* E = r.trajectory.find("energy");
    ASSERT_NE(E, nullptr);
    double prev = E->data.front();
    for (double e : E->data) {
      EXPECT_LE(e, prev + 1e-7) << "f_c = " << fc;
      prev = e;
    }
    EXPECT_LT(E->data.back(), E->data.front()) << "f_c = " << fc;
  }
}

// --- finite-time arrival --------------------------------------------------------------------

TEST(Arrival, ExactModelWithoutDisturbanceArrivesAndIsHeld) {
  // Case 1 with the true plant equal to the model and no disturbance: s, then e1 and e2,
  // reach 0 in finite time through the sig powers; held there, the run takes thousands of
  // steps instead of ten million, and its metrics converge under tighter tolerances. With
  // every integrator (the hold is the solver's, not CVODES').
  for (const auto& m : settle::solver::methods()) {
    SCOPED_TRACE(m.name);
    const std::vector<std::string> exact = {"plant.true.m1=0.5", "plant.true.m2=1.5", "plant.true.J1=5.0", "plant.true.J2=5.0",
                                            "disturbance.kind=\"none\"", std::string("solver.method=\"") + m.name + "\""};
    std::vector<std::string> loose = exact;
    loose.push_back("solver.rtol=1e-8");
    loose.push_back("solver.atol=1e-10");
    const RunResult r = run("paper_case1.toml", loose);
    ASSERT_EQ(r.summary.status, Status::Ok) << r.summary.message;
    EXPECT_TRUE(r.summary.trusted()) << r.summary.suspicion_report();
    EXPECT_EQ(r.summary.stats.arrivals, 4);  // s and then the whole joint, on both joints
    EXPECT_LT(r.summary.stats.steps, 50000);
    std::vector<std::string> tight = exact;
    tight.push_back("solver.rtol=1e-10");
    tight.push_back("solver.atol=1e-12");
    const RunResult t = run("paper_case1.toml", tight);
    ASSERT_EQ(t.summary.status, Status::Ok) << t.summary.message;
    // (measured: within 1e-6 relative, except the third-order bs23 at 3e-6)
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(r.metrics.iae[i] / t.metrics.iae[i] - 1.0, 0.0, 5e-6) << i;
      EXPECT_NEAR(r.metrics.isv_m[i] / t.metrics.isv_m[i] - 1.0, 0.0, 5e-6) << i;
    }
    // Held on the reference: e1 at the end is at the integration accuracy, not crawling.
    const auto* e1 = r.trajectory.find("e1");
    ASSERT_NE(e1, nullptr);
    EXPECT_LT(std::abs(e1->data[e1->data.size() - 1]), 1e-7);
    EXPECT_LT(std::abs(e1->data[e1->data.size() - 2]), 1e-7);
  }
}

TEST(Arrival, ADisturbanceKeepsTheArrivalFree) {
  // With the paper's disturbance no arrival is consistent (the held field would leave the
  // band at once): nothing is held, and the run is the same as without arrival holds.
  const RunResult a = run("paper_case1.toml", {"solver.t_final=2.0"});
  const RunResult b = run("paper_case1.toml", {"solver.t_final=2.0", "solver.arrival=false"});
  EXPECT_EQ(a.summary.stats.arrivals, 0);
  // (The arrival roots' crossings still restart the integrator, so the two agree to the
  // integration accuracy, not bit for bit.)
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(a.metrics.iae[i] / b.metrics.iae[i] - 1.0, 0.0, 1e-7);
}

// --- the sampled-data limit ---------------------------------------------------------------

// Richardson for a first-order (zero-order hold) sequence at h, h/2: L = 2 X(h/2) - X(h).
struct Seq {
  double limit, estimate;
};
Seq limit_of(double xh, double xh2) { return {2.0 * xh2 - xh, std::abs(xh2 - xh)}; }

// The scenario in sampled-data mode at h and h/2: the runs, in that order.
std::vector<RunResult> sampled_pair(const std::string& name, const std::vector<std::string>& sets, double h) {
  std::vector<RunResult> out;
  for (double step : {h, h / 2}) {
    std::vector<std::string> s = sets;
    s.push_back("solver.mode=\"sampled\"");
    s.push_back("solver.step=" + std::to_string(step));
    s.push_back("solver.max_events=100000000");
    out.push_back(run(name, s));
    EXPECT_EQ(out.back().summary.status, Status::Ok) << name << " h " << step << ": " << out.back().summary.message;
  }
  return out;
}

TEST(SampledLimit, ApproachLawIsSampledAndConvergesToTheContinuousRun) {
  // Every law, with and without an active output limit: the continuous run equals the h -> 0
  // limit of the sampled-data runs within the sequence's own error estimate.
  struct Case {
    std::string law;
    std::vector<std::string> sets;
  };
  const std::vector<Case> cases = {
      {"exponential", {"approach.rho2=40.0"}},  // the sign term alone beyond u_max
      {"exponential", {}},
      {"cffop", {}},
      {"fast_power", {}},
      {"double_power", {"approach.u_max=0.0"}},
      {"power_rate", {}},
  };
  for (const auto& c : cases) {
    std::vector<std::string> base = c.sets;
    base.push_back("approach.law=\"" + c.law + "\"");
    base.push_back("solver.t_final=1.0");
    const RunResult cont = run("approach_fig4.toml", base);
    ASSERT_EQ(cont.summary.status, Status::Ok) << c.law << cont.summary.message;
    const auto r = sampled_pair("approach_fig4.toml", base, 2e-4);
    const Seq iae = limit_of(r[0].metrics.iae[0], r[1].metrics.iae[0]), isv = limit_of(r[0].metrics.isv_m[0], r[1].metrics.isv_m[0]);
    EXPECT_LE(std::abs(cont.metrics.iae[0] - iae.limit), 3.0 * iae.estimate + 1e-9) << c.law << " IAE " << cont.metrics.iae[0] << " vs " << iae.limit;
    EXPECT_LE(std::abs(cont.metrics.isv_m[0] - isv.limit), 3.0 * isv.estimate + 1e-6 * std::abs(isv.limit))
        << c.law << " ISV " << cont.metrics.isv_m[0] << " vs " << isv.limit;
  }
}

TEST(SampledLimit, AnftsmcWithASaturatingSwitchMatchesTheSampledLimit) {
  // The second measured case: ANFTSMC with k0-hat(0) = 4.2 from a start on the
  // reference, 3 s. Its switching torque alone exceeds the limit on joint 1. Continuous was
  // 480x off (IAE 6.13, saturated throughout); the sampled loop converges to 0.012714.
  const std::vector<std::string> sets = {"controller.kind=\"anftsmc\"", "controller.anftsmc.k0=[4.2, 0.0, 0.0]", "plant.q0=[0.2, 2.0]",
                                         "solver.t_final=3.0"};
  const RunResult cont = run("paper_case1.toml", sets);
  ASSERT_EQ(cont.summary.status, Status::Ok) << cont.summary.message;
  const auto r = sampled_pair("paper_case1.toml", sets, 1e-4);
  const Seq iae = limit_of(r[0].metrics.iae[0], r[1].metrics.iae[0]);
  EXPECT_NEAR(cont.metrics.iae[0] / iae.limit - 1.0, 0.0, 0.01);  // the bar: 1 %
  EXPECT_NEAR(cont.metrics.iae[0] / iae.limit - 1.0, 0.0, 5e-4);  // measured 1e-4
  // Joint 2 stays on the reference (held arrival, within the band 1e3 atol): measured 4.9e-8
  // at the shipped atol 1e-9 (below 1e-8 at atol 1e-10).
  EXPECT_LT(cont.metrics.iae[1], 1e-7);
  // Both switches slide through the saturated joint 1: the run says its sliding motion
  // rests on the assumption of independent chattering.
  ASSERT_FALSE(cont.summary.trusted());
  EXPECT_EQ(cont.summary.suspicions.front().kind, "sliding_coupled");
  // ... and so does its HDF5 file.
  const std::string h5 = ::testing::TempDir() + "/settle_suspect.h5";
  settle::data::write_hdf5(cont, h5);
  const auto back = settle::data::read_hdf5(h5);
  EXPECT_EQ(back.attributes.at("trust"), "suspect");
  EXPECT_NE(back.attributes.at("suspicions").find("sliding_coupled"), std::string::npos);
  std::remove(h5.c_str());
}

// --- runs that cannot be trusted say so ---------------------------------------------------

// x' = -sign_a(x) - sign_b(x): two switches on the same surface x = 0. Their weights are not
// determined (the Jacobian has rank 1) but the sliding field is: x' = 0. The minimum-norm
// weights hold it, and the run is trusted.
class TwinSwitches final : public HybridSystem {
 public:
  TwinSwitches() {
    RootSpec a{"sign_a", 0, "x"}, b{"sign_b", 0, "x"};
    a.filippov = b.filippov = true;
    specs_ = {a, b};
  }
  std::size_t num_states() const override { return 1; }
  std::size_t num_quadratures() const override { return 1; }
  const std::vector<RootSpec>& roots() const override { return specs_; }
  void initial_state(double, double* x) const override { x[0] = 1.0; }
  int rhs(double, const double*, const int* s, double* xd) override { xd[0] = -s[0] - s[1]; return 0; }
  int quadrature_rhs(double, const double* x, const int*, double* q) override { q[0] = std::abs(x[0]); return 0; }
  void root_values(double, const double* x, const int*, double* g) override { g[0] = g[1] = x[0]; }
  void root_rates(double t, const double* x, const int* s, double* gd) override { rhs(t, x, s, gd); gd[1] = gd[0]; }
  std::vector<RootSpec> specs_;
};

TEST(Degenerate, TwoSwitchesOnOneSurfaceHoldItWithMinimumNormWeights) {
  TwinSwitches sys;
  Options o;
  o.t_final = 3.0;
  o.rtol = 1e-12;
  o.atol = 1e-14;
  o.output_dt = 0.0;
  const Summary s = integrate(sys, o);
  ASSERT_EQ(s.status, Status::Ok) << s.message;
  EXPECT_TRUE(s.trusted()) << s.suspicion_report();
  EXPECT_EQ(s.stats.sliding_entries, 2);
  EXPECT_LT(std::abs(s.x_end[0]), 1e-12);
  EXPECT_NEAR(s.quad_end[0], 0.25, 1e-10);  // x = 1 - 2 t until 0.5
}

// Two roots whose sides decide each other's values in a cycle: g_a = +1 with b on its + side,
// else -1; g_b = -1 with a on its + side, else +1. No choice of sides agrees with the values
// (a model whose modes contradict themselves): the run must say so.
class Cycle final : public HybridSystem {
 public:
  Cycle() { specs_ = {{"a", -1, ""}, {"b", -1, ""}}; }
  std::size_t num_states() const override { return 1; }
  std::size_t num_quadratures() const override { return 0; }
  const std::vector<RootSpec>& roots() const override { return specs_; }
  void initial_state(double, double* x) const override { x[0] = 0.0; }
  int rhs(double, const double*, const int* s, double* xd) override { xd[0] = s[0]; return 0; }
  int quadrature_rhs(double, const double*, const int*, double*) override { return 0; }
  void root_values(double, const double*, const int* s, double* g) override {
    g[0] = s[1] > 0 ? 1.0 : -1.0;
    g[1] = s[0] > 0 ? -1.0 : 1.0;
  }
  std::vector<RootSpec> specs_;
};

TEST(Suspect, ModesWithNoFixedPointAreReported) {
  Cycle sys;
  Options o;
  o.t_final = 1.0;
  o.output_dt = 0.0;
  const Summary s = integrate(sys, o);
  ASSERT_FALSE(s.trusted());
  EXPECT_EQ(s.suspicions.front().kind, "side_cycle");
  EXPECT_EQ(s.suspicions.front().t_first, 0.0);
  EXPECT_GE(s.stats.side_cycles, 1);
  EXPECT_NE(s.BriefReport().find("SUSPECT: side_cycle"), std::string::npos);
}

}  // namespace
