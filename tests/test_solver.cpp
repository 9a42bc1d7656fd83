// The hybrid integrator on small systems with known answers: simultaneous events, the Zeno
// guard, sampled-data with zero-order hold, fixed-step Euler/RK4, failures that report.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>

#include "solver/hybrid.hpp"

using namespace settle::solver;

namespace {

// x' = 1 with roots x - 1 and 2x - 2 (the same instant) and x - 2.5.
class Ramp final : public HybridSystem {
 public:
  Ramp() { specs_ = {{"a", 0, ""}, {"b", 1, ""}, {"c", 2, ""}}; }
  std::size_t num_states() const override { return 1; }
  std::size_t num_quadratures() const override { return 1; }
  const std::vector<RootSpec>& roots() const override { return specs_; }
  void initial_state(double, double* x) const override { x[0] = 0; }
  int rhs(double, const double*, const int*, double* xd) override { xd[0] = 1; return 0; }
  int quadrature_rhs(double, const double* x, const int*, double* q) override { q[0] = x[0]; return 0; }
  void root_values(double, const double* x, const int*, double* g) override {
    g[0] = x[0] - 1; g[1] = 2 * x[0] - 2; g[2] = x[0] - 2.5;
  }
  std::vector<RootSpec> specs_;
};

// x' = -side: a sliding surface of a root that is not declared a switch and has no exact
// rate (before issue 12 the mode-locked field crossed it back and forth: Zeno).
class Chatter final : public HybridSystem {
 public:
  Chatter() { specs_ = {{"sign", 0, ""}}; }
  std::size_t num_states() const override { return 1; }
  std::size_t num_quadratures() const override { return 0; }
  const std::vector<RootSpec>& roots() const override { return specs_; }
  void initial_state(double, double* x) const override { x[0] = 1; }
  int rhs(double, const double*, const int* s, double* xd) override { xd[0] = -s[0]; return 0; }
  int quadrature_rhs(double, const double*, const int*, double*) override { return 0; }
  void root_values(double, const double* x, const int*, double* g) override { g[0] = x[0]; }
  std::vector<RootSpec> specs_;
};

// x' = -sign(x) + 2 sign(y), y' = -2 sign(x) - sign(y): on every surface the two one-sided
// fields agree in direction (a crossing, never sliding), and |x| + |y| falls at rate 2, so the
// trajectory spirals into the origin at t = (|x0| + |y0|) / 2 through infinitely many
// crossings: a genuine Zeno point.
class Spiral final : public HybridSystem {
 public:
  Spiral() { specs_ = {{"x", 0, ""}, {"y", 1, ""}}; }
  std::size_t num_states() const override { return 2; }
  std::size_t num_quadratures() const override { return 0; }
  const std::vector<RootSpec>& roots() const override { return specs_; }
  void initial_state(double, double* x) const override { x[0] = 1.0; x[1] = 0.5; }
  int rhs(double, const double*, const int* s, double* xd) override {
    xd[0] = -s[0] + 2.0 * s[1];
    xd[1] = -2.0 * s[0] - s[1];
    return 0;
  }
  int quadrature_rhs(double, const double*, const int*, double*) override { return 0; }
  void root_values(double, const double* x, const int*, double* g) override { g[0] = x[0]; g[1] = x[1]; }
  std::vector<RootSpec> specs_;
};

// x' = -sign(x) + a sin t with sign() a Filippov switch (SOLVER.md item 4). For |a| < 1 the
// surface x = 0 is attractive for ever: once reached, x stays 0 with the equivalent value
// lambda = a sin t. For a = 2 the run leaves the surface where |2 sin t| = 1.
class SignSine final : public HybridSystem {
 public:
  SignSine(double a, double x0) : a_(a), x0_(x0) {
    RootSpec r{"sign", 0, "x"};
    r.filippov = true;
    specs_ = {r};
  }
  std::size_t num_states() const override { return 1; }
  std::size_t num_quadratures() const override { return 1; }
  const std::vector<RootSpec>& roots() const override { return specs_; }
  void initial_state(double, double* x) const override { x[0] = x0_; }
  int rhs(double t, const double*, const int* s, double* xd) override {
    xd[0] = -s[0] + a_ * std::sin(t);
    return 0;
  }
  int quadrature_rhs(double, const double* x, const int*, double* q) override { q[0] = std::abs(x[0]); return 0; }
  void root_values(double, const double* x, const int*, double* g) override { g[0] = x[0]; }
  void root_rates(double t, const double* x, const int* s, double* gd) override { rhs(t, x, s, gd); }
  std::vector<RootSpec> specs_;
  double a_, x0_;
};

// x' = -k sign(x) + 0.5 sin t with k = 1 before t = 2 and 0.1 after (a time root): the
// surface that held before the step cannot hold after it (|lambda| = 5 |sin t| > 1).
class SignGainStep final : public HybridSystem {
 public:
  SignGainStep() {
    RootSpec r{"sign", 0, "x"};
    r.filippov = true;
    specs_ = {r, {"step", -1, "t - 2"}};
  }
  std::size_t num_states() const override { return 1; }
  std::size_t num_quadratures() const override { return 0; }
  const std::vector<RootSpec>& roots() const override { return specs_; }
  void initial_state(double, double* x) const override { x[0] = 0.0; }
  int rhs(double t, const double*, const int* s, double* xd) override {
    xd[0] = -(s[1] > 0 ? 0.1 : 1.0) * s[0] + 0.5 * std::sin(t);
    return 0;
  }
  int quadrature_rhs(double, const double*, const int*, double*) override { return 0; }
  void root_values(double t, const double* x, const int*, double* g) override { g[0] = x[0]; g[1] = t - 2.0; }
  void root_rates(double t, const double* x, const int* s, double* gd) override { rhs(t, x, s, gd); }
  std::vector<RootSpec> specs_;
};

// Tight tolerances, no uniform output.
Options tight(double t_final) {
  Options o;
  o.t_final = t_final;
  o.rtol = 1e-12;
  o.atol = 1e-14;
  o.output_dt = 0.0;
  return o;
}

// Observes the rows: the largest |x| after a time, and the sliding value recorded.
class MaxAfter final : public Observer {
 public:
  explicit MaxAfter(double t0) : t0_(t0) {}
  void on_row(double t, const double* x, const double*, const ModeView&, int) override {
    if (t > t0_) worst = std::max(worst, std::abs(x[0]));
    ++rows;
  }
  double t0_, worst = 0.0;
  long rows = 0;
};

// Plant x' = u, controller u = -k x sampled with zero-order hold; also a controller state
// z' = x advanced by explicit Euler at the samples. Exact: x_{j+1} = (1 - k h) x_j.
class SampledP final : public HybridSystem {
 public:
  explicit SampledP(double k) : k_(k) {}
  std::size_t num_states() const override { return 2; }
  std::size_t num_quadratures() const override { return 1; }
  const std::vector<RootSpec>& roots() const override { return specs_; }
  void initial_state(double, double* x) const override { x[0] = 1; x[1] = 0; }
  int rhs(double, const double* x, const int*, double* xd) override {
    xd[0] = held_ ? u_ : -k_ * x[0];
    xd[1] = held_ ? 0.0 : x[0];
    return 0;
  }
  int quadrature_rhs(double, const double* x, const int*, double* q) override { q[0] = std::abs(x[0]); return 0; }
  void root_values(double, const double*, const int*, double*) override {}
  bool supports_sampling() const override { return true; }
  void sample(double, double* x, const int*, double h) override { u_ = -k_ * x[0]; pending_ = h * x[0]; }
  void sample_commit(double* x) override { x[1] += pending_; pending_ = 0; }
  void set_held(bool on) override { held_ = on; }
  std::vector<RootSpec> specs_;
  double k_, u_ = 0, pending_ = 0;
  bool held_ = false;
};

// x' = -x (for fixed-step), and x' = x^2 from x(0) = 1 (blows up at t = 1) whose right-hand
// side turns NaN once x > 1e6, for failure reporting.
class Decay final : public HybridSystem {
 public:
  explicit Decay(bool blowup = false) : blowup_(blowup) {}
  std::size_t num_states() const override { return 1; }
  std::size_t num_quadratures() const override { return 0; }
  const std::vector<RootSpec>& roots() const override { return specs_; }
  void initial_state(double, double* x) const override { x[0] = 1; }
  std::string state_label(std::size_t) const override { return "decay_state"; }
  int rhs(double t, const double* x, const int*, double* xd) override {
    xd[0] = blowup_ ? (x[0] < 1e6 ? x[0] * x[0] : std::numeric_limits<double>::quiet_NaN()) : -x[0];
    return 0;
  }
  int quadrature_rhs(double, const double*, const int*, double*) override { return 0; }
  void root_values(double, const double*, const int*, double*) override {}
  std::vector<RootSpec> specs_;
  bool blowup_;
};

// k damped rotations x' = -l x - y, y' = x - l y with rates l from 1 to 1000 (stiff): each
// pair is exp(-l t) (cos t, sin t) from (1, 0). 2k states.
class DampedRotations final : public HybridSystem {
 public:
  explicit DampedRotations(std::size_t pairs) : k_(pairs) {}
  double rate(std::size_t i) const {
    return k_ == 1 ? 1000.0 : std::pow(1000.0, static_cast<double>(i) / static_cast<double>(k_ - 1));
  }
  std::size_t num_states() const override { return 2 * k_; }
  std::size_t num_quadratures() const override { return 0; }
  const std::vector<RootSpec>& roots() const override { return specs_; }
  void initial_state(double, double* x) const override {
    for (std::size_t i = 0; i < k_; ++i) { x[2 * i] = 1; x[2 * i + 1] = 0; }
  }
  int rhs(double, const double* x, const int*, double* xd) override {
    for (std::size_t i = 0; i < k_; ++i) {
      xd[2 * i] = -rate(i) * x[2 * i] - x[2 * i + 1];
      xd[2 * i + 1] = x[2 * i] - rate(i) * x[2 * i + 1];
    }
    return 0;
  }
  int quadrature_rhs(double, const double*, const int*, double*) override { return 0; }
  void root_values(double, const double*, const int*, double*) override {}
  std::vector<RootSpec> specs_;
  std::size_t k_;
};

Options quiet(double tf) {
  Options o;
  o.t_final = tf;
  o.output_dt = 0;
  return o;
}

// Every integrator the solver offers: the event, sliding and sampled-data machinery must work
// with each (issue 13).
std::vector<Method> every_method() {
  std::vector<Method> out;
  for (const auto& m : methods()) out.push_back(m.method);
  return out;
}

}  // namespace

TEST(Solver, SimultaneousRootsAreHandledTogether) {
  for (Method method : every_method()) {
    SCOPED_TRACE(to_string(method));
    Ramp sys;
    Options o = quiet(3.0);
    o.method = method;
    o.rtol = 1e-11;
    const auto s = integrate(sys, o);
    ASSERT_EQ(s.status, Status::Ok) << s.message;
    ASSERT_EQ(s.events.size(), 3u);
    EXPECT_NEAR(s.events[0].t, 1.0, 1e-12);
    EXPECT_NEAR(s.events[1].t, 1.0, 1e-12);
    EXPECT_EQ(s.events[0].root + s.events[1].root, 1);  // a and b, one restart
    EXPECT_NEAR(s.events[2].t, 2.5, 1e-12);
    EXPECT_EQ(s.stats.reinits, 2);
    EXPECT_GE(s.stats.root_evals, s.stats.steps);  // the roots are checked after every step
    EXPECT_NEAR(s.quad_end[0], 4.5, 1e-9);  // integral of t from 0 to 3
    EXPECT_EQ(s.sides_end, (std::vector<int>{1, 1, 1}));
  }
}

TEST(Solver, ZenoBurstIsReportedNotHung) {
  for (Method method : every_method()) {
    SCOPED_TRACE(to_string(method));
    Spiral sys;
    Options o = quiet(5.0);
    o.method = method;
    const auto t0 = std::chrono::steady_clock::now();
    const auto s = integrate(sys, o);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(s.status, Status::Zeno) << s.message;
    EXPECT_NEAR(s.t_end, 0.75, 1e-6);  // |x| + |y| = 1.5 - 2 t reaches 0 at t = 0.75
    EXPECT_NE(s.message.find("Zeno"), std::string::npos);
    EXPECT_LT(wall, 30.0);
  }
}

TEST(Solver, AnySurfaceBothFieldsPointIntoSlides) {
  for (Method method : every_method()) {
    SCOPED_TRACE(to_string(method));
    // x' = -side from x(0) = 1: the root is not declared a switch and has no exact rate, but
    // both one-sided fields point into x = 0 from t = 1 on: it slides there (weights from a
    // difference quotient of the root along each field), where it used to go Zeno, and the
    // run says its weights are inexact.
    Chatter sys;
    const auto s = integrate(sys, [&] { Options q = quiet(5.0); q.method = method; return q; }());
    ASSERT_EQ(s.status, Status::Ok) << s.message;
    EXPECT_EQ(s.stats.sliding_entries, 1);
    ASSERT_FALSE(s.events.empty());
    EXPECT_NEAR(s.events[0].t, 1.0, 1e-9);
    EXPECT_EQ(s.events[0].side, 0);
    EXPECT_LT(std::abs(s.x_end[0]), 1e-9);
    ASSERT_FALSE(s.trusted());
    EXPECT_EQ(s.suspicions[0].kind, "rate_by_difference");
  }
}

TEST(Filippov, SignLawReachesZeroAtTheAnalyticTimeAndStaysThere) {
  for (Method method : every_method()) {
    SCOPED_TRACE(to_string(method));
    // x' = -sign(x) + 0.5 sin t, x(0) = 1: x = 1.5 - t - 0.5 cos t until T = 1.5 - 0.5 cos T,
    // then x = 0 for ever (lambda = 0.5 sin t never leaves [-0.5, 0.5]).
    double T = 1.0;
    for (int k = 0; k < 60; ++k) T -= (T - 1.5 + 0.5 * std::cos(T)) / (1.0 + 0.5 * std::sin(T));
    SignSine sys(0.5, 1.0);
    Options o;
    o.method = method;
    o.t_final = 30.0;
    o.rtol = 1e-12;
    o.atol = 1e-14;
    o.output_dt = 1e-2;
    MaxAfter obs(T);
    const Summary sum = integrate(sys, o, &obs);
    ASSERT_EQ(sum.status, Status::Ok) << sum.message;
    ASSERT_EQ(sum.events.size(), 1u);
    EXPECT_EQ(event_kind(sys.roots()[0], sum.events[0]), "sign_slide");
    EXPECT_EQ(sum.events[0].side, 0);
    EXPECT_EQ(sum.events[0].direction, -1);
    EXPECT_NEAR(sum.events[0].t, T, 1e-10);  // measured 3.4e-11: the integration error of x
    EXPECT_EQ(sum.stats.sliding_entries, 1);
    EXPECT_GT(obs.rows, 2900);
    // x stays on the surface (measured: below 1e-13 with BDF, 1.2e-12 with verner56).
    EXPECT_LT(obs.worst, 5e-12) << "x must stay on the surface";
    EXPECT_LT(std::abs(sum.x_end[0]), 5e-12);
    // integral of |x| = integral_0^T (1.5 - t - 0.5 cos t) dt: the quadrature sees no chatter
    // (measured: 1.8e-10 off with Adams, less with the others).
    EXPECT_NEAR(sum.quad_end[0], 1.5 * T - 0.5 * T * T - 0.5 * std::sin(T), 5e-10);
    // Holding the surface is cheap: a chattering integrator would take millions of steps
    // (measured with BDF: 3814 over the 30 s with the drift stabilisation, fewer than 3000
    // without; the third-order bs23 needs about 1e5 at rtol 1e-12 anyway).
    EXPECT_LT(sum.stats.steps, method == Method::BS23 ? 300000 : 10000);
  }
}

TEST(Filippov, LeavesTheSurfaceWhereTheEquivalentValueReachesOne) {
  for (Method method : every_method()) {
    SCOPED_TRACE(to_string(method));
    // x' = -sign(x) + 2 sin t from x(0) = 0: starts on the surface and slides (lambda = 2 sin t)
    // until t1 = pi/6, leaves upwards; x = -(t - t1) + 2 (cos t1 - cos t) returns to 0 at t2,
    // where lambda would be 2 sin t2 < -1: the field points down on both sides, so x crosses
    // (no sliding) and follows x' = 1 + 2 sin t below 0.
    const double t1 = M_PI / 6;
    auto x_up = [&](double t) { return -(t - t1) + 2.0 * (std::cos(t1) - std::cos(t)); };
    double t2 = 3.8;
    for (int k = 0; k < 60; ++k) t2 -= x_up(t2) / (-1.0 + 2.0 * std::sin(t2));
    ASSERT_LT(2.0 * std::sin(t2), -1.0);
    SignSine sys(2.0, 0.0);
    const Summary sum = integrate(sys, [&] { Options q = tight(4.5); q.method = method; return q; }());
    ASSERT_EQ(sum.status, Status::Ok) << sum.message;
    EXPECT_EQ(sum.stats.sliding_entries, 1);  // at t0, on the surface
    ASSERT_EQ(sum.events.size(), 3u);
    const auto& r = sys.roots()[0];
    EXPECT_EQ(event_kind(r, sum.events[0]), "sign_slide");
    EXPECT_EQ(sum.events[0].t, 0.0);
    EXPECT_EQ(event_kind(r, sum.events[1]), "sign_leave");
    EXPECT_EQ(sum.events[1].side, +1);
    EXPECT_NEAR(sum.events[1].t, t1, 1e-10);
    EXPECT_EQ(event_kind(r, sum.events[2]), "sign");
    EXPECT_EQ(sum.events[2].side, -1);
    EXPECT_NEAR(sum.events[2].t, t2, 1e-10);
    EXPECT_NEAR(sum.x_end[0], (4.5 - t2) - 2.0 * (std::cos(4.5) - std::cos(t2)), 1e-10);
  }
}

TEST(Filippov, ASwitchElsewhereEndsTheSlidingItNoLongerSupports) {
  for (Method method : every_method()) {
    SCOPED_TRACE(to_string(method));
    // Slides from t = 0 (|lambda| = 0.5 |sin t| < 1); at t = 2 the gain drops to 0.1, lambda
    // would be 5 sin 2 = 4.5: the root leaves at once (unlocated, upwards, where the field
    // goes) and x = -0.1 (t - 2) + 0.5 (cos 2 - cos t) afterwards.
    SignGainStep sys;
    const Summary sum = integrate(sys, [&] { Options q = tight(2.5); q.method = method; return q; }());
    ASSERT_EQ(sum.status, Status::Ok) << sum.message;
    ASSERT_EQ(sum.events.size(), 3u);
    const auto& r = sys.roots()[0];
    EXPECT_EQ(event_kind(r, sum.events[0]), "sign_slide");
    EXPECT_EQ(sum.events[1].root, 1);
    EXPECT_NEAR(sum.events[1].t, 2.0, 1e-14);
    EXPECT_EQ(event_kind(r, sum.events[2]), "sign_leave");
    EXPECT_FALSE(sum.events[2].located);
    EXPECT_EQ(sum.events[2].side, +1);
    EXPECT_EQ(sum.events[2].t, sum.events[1].t);
    EXPECT_NEAR(sum.x_end[0], -0.1 * 0.5 + 0.5 * (std::cos(2.0) - std::cos(2.5)), 1e-11);
  }
}

TEST(Filippov, SampledModeChattersAtTheSamplingPeriod) {
  // The same law with a digital controller: sign(x) held for h, so x chatters with an
  // amplitude of order h (no sliding mode in sampled data), never converging to 0.
  SignSine sys(0.5, 1.0);
  Options o;
  o.t_final = 5.0;
  o.output_dt = 0.0;
  EXPECT_THROW(integrate(sys, [&] { Options p = o; p.mode = Mode::Sampled; return p; }()), std::runtime_error)
      << "a system without sampling support is refused";
  o.mode = Mode::Euler;
  o.step = 1e-3;
  MaxAfter obs(3.0);
  o.output_dt = 1e-3;
  const Summary sum = integrate(sys, o, &obs);
  ASSERT_EQ(sum.status, Status::Ok) << sum.message;
  EXPECT_GT(obs.worst, 0.2e-3);   // |x| ~ h: the fixed step chatters across 0
  EXPECT_LT(obs.worst, 3e-3);
  EXPECT_GT(sum.events.size(), 500u);  // a branch change nearly every step
}

TEST(Solver, SampledDataMatchesDiscreteSolution) {
  for (Method method : every_method()) {
    SCOPED_TRACE(to_string(method));
    const double k = 3.0, h = 0.01;
    SampledP sys(k);
    Options o = quiet(1.0);
    o.method = method;
    o.mode = Mode::Sampled;
    o.step = h;
    o.rtol = 1e-12;
    o.atol = 1e-14;
    const auto s = integrate(sys, o);
    ASSERT_EQ(s.status, Status::Ok) << s.message;
    const double exact = std::pow(1 - k * h, 100);
    EXPECT_NEAR(s.x_end[0], exact, 1e-11);
    // z advanced by Euler at each sample: z = h * sum_{j=0}^{99} x_j (the last sample is at
    // t = 0.99; none is taken at t_final).
    double z = 0, x = 1;
    for (int j = 0; j < 100; ++j) { z += h * x; x *= 1 - k * h; }
    EXPECT_NEAR(s.x_end[1], z, 1e-11);
    // The exact continuous loop would give e^{-3}: the sampled one differs visibly.
    EXPECT_GT(std::abs(s.x_end[0] - std::exp(-3.0)), 1e-3);
    EXPECT_EQ(s.stats.samples, 100);  // t = 0, 0.01, ..., 0.99
  }
}

TEST(Solver, FixedStepEulerAndRK4AreTheTextbookMaps) {
  Decay sys;
  for (Mode m : {Mode::Euler, Mode::RK4}) {
    Options o = quiet(1.0);
    o.mode = m;
    o.step = 0.05;
    const auto s = integrate(sys, o);
    ASSERT_EQ(s.status, Status::Ok);
    const double h = 0.05;
    const double g = m == Mode::Euler ? 1 - h : 1 - h + h * h / 2 - h * h * h / 6 + h * h * h * h / 24;
    EXPECT_NEAR(s.x_end[0], std::pow(g, 20), 1e-14);
    EXPECT_EQ(s.stats.steps, 20);
  }
}

TEST(Solver, ContinuousModeConvergesToTheExactSolution) {
  Decay sys;
  for (Method m : every_method()) {
    SCOPED_TRACE(to_string(m));
    Options o = quiet(5.0);
    o.method = m;
    o.rtol = 1e-11;
    o.atol = 1e-14;
    const auto s = integrate(sys, o);
    ASSERT_EQ(s.status, Status::Ok);
    EXPECT_NEAR(s.x_end[0], std::exp(-5.0), 1e-10);
  }
}

// The implicit methods with either linear solver (issue 15, item 6) reach the exact solution
// of a stiff system; the dense one forms Jacobians and GMRES none; auto picks dense for a
// small state and GMRES for a large one.
TEST(Solver, BothLinearSolversOfTheImplicitMethodsReachTheExactSolution) {
  for (Method m : {Method::BDF, Method::DIRK45}) {
    for (std::size_t pairs : {std::size_t{1}, std::size_t{20}}) {
      for (LinearSolver ls : {LinearSolver::Dense, LinearSolver::Gmres, LinearSolver::Auto}) {
        SCOPED_TRACE(std::string(to_string(m)) + " " + to_string(ls) + " pairs " + std::to_string(pairs));
        DampedRotations sys(pairs);
        Options o = quiet(1.0);
        o.method = m;
        o.linear_solver = ls;
        o.rtol = 1e-10;
        o.atol = 1e-12;
        const auto s = integrate(sys, o);
        ASSERT_EQ(s.status, Status::Ok) << s.message;
        for (std::size_t i = 0; i < sys.k_; ++i) {
          const double d = std::exp(-sys.rate(i));
          EXPECT_NEAR(s.x_end[2 * i], d * std::cos(1.0), 1e-8);
          EXPECT_NEAR(s.x_end[2 * i + 1], d * std::sin(1.0), 1e-8);
        }
        const LinearSolver used = o.linear_solver_for(sys.num_states());
        EXPECT_EQ(used, ls == LinearSolver::Auto ? (pairs == 1 ? LinearSolver::Dense : LinearSolver::Gmres) : ls);
        if (used == LinearSolver::Dense) EXPECT_GT(s.stats.jac_evals, 0);
        else EXPECT_EQ(s.stats.jac_evals, 0);
        EXPECT_GT(s.stats.rhs_evals_jac, 0);  // difference quotients: the Jacobian's or J v's
      }
    }
  }
  // The crossover is the one the choices' description states.
  LinearSolver a{};
  ASSERT_TRUE(parse_linear_solver("auto", &a));
  EXPECT_NE(std::string(linear_solvers().front().description).find(std::to_string(kDenseUpToStates) + " states"), std::string::npos);
  Options o;
  EXPECT_EQ(o.linear_solver_for(kDenseUpToStates), LinearSolver::Dense);
  EXPECT_EQ(o.linear_solver_for(kDenseUpToStates + 1), LinearSolver::Gmres);
}

// The blow-up of Decay(true) with `method` under a step budget.
static Summary blow_up(Method method, long max_steps) {
  Decay sys(true);
  Options o = quiet(2.0);
  o.method = method;
  o.max_steps = max_steps;
  return integrate(sys, o);
}

TEST(Solver, FailureSaysWhenAndWhere) {
  for (Method method : every_method()) {
    SCOPED_TRACE(to_string(method));
    // Adams' fixed-point iteration does not fail on the NaN: it keeps shrinking its step at
    // the blow-up until the step budget ends the run, with the same diagnosis.
    const auto s = blow_up(method, 200000);
    if (method == Method::Adams) EXPECT_EQ(s.status, Status::StepLimit) << s.message;
    else EXPECT_EQ(s.status, Status::SolverFailure) << s.message;
    EXPECT_LT(s.t_end, 1.0);
    EXPECT_GT(s.t_end, 0.999);
    EXPECT_NE(s.message.find("non-finite right-hand side in decay_state"), std::string::npos) << s.message;
    EXPECT_GT(s.x_end[0], 1e4);  // the trajectory up to the failure is kept
  }
}

TEST(Solver, StepLimitIsReported) {
  for (Method method : every_method()) {
    SCOPED_TRACE(to_string(method));
    const auto s = blow_up(method, 50);
    EXPECT_EQ(s.status, Status::StepLimit) << s.message;
    EXPECT_NE(s.message.find("step limit of 50"), std::string::npos) << s.message;
    EXPECT_LE(s.stats.steps, 50);
  }
}

TEST(Solver, OptionsAreValidated) {
  Options o;
  std::string err;
  EXPECT_TRUE(o.IsValid(&err));
  o.rtol = -1;
  EXPECT_FALSE(o.IsValid(&err));
  EXPECT_NE(err.find("rtol"), std::string::npos);
  o = Options{};
  o.t_final = 0;
  EXPECT_FALSE(o.IsValid(&err));
}
