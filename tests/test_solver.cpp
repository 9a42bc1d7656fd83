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

// x' = -side: a sliding surface the mode-locked field crosses back and forth (Zeno).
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

Options quiet(double tf) {
  Options o;
  o.t_final = tf;
  o.output_dt = 0;
  return o;
}

}  // namespace

TEST(Solver, SimultaneousRootsAreHandledTogether) {
  Ramp sys;
  Options o = quiet(3.0);
  o.rtol = 1e-11;
  const auto s = integrate(sys, o);
  ASSERT_EQ(s.status, Status::Ok) << s.message;
  ASSERT_EQ(s.events.size(), 3u);
  EXPECT_NEAR(s.events[0].t, 1.0, 1e-12);
  EXPECT_NEAR(s.events[1].t, 1.0, 1e-12);
  EXPECT_EQ(s.events[0].root + s.events[1].root, 1);  // a and b, one restart
  EXPECT_NEAR(s.events[2].t, 2.5, 1e-12);
  EXPECT_EQ(s.stats.reinits, 2);
  EXPECT_NEAR(s.quad_end[0], 4.5, 1e-9);  // integral of t from 0 to 3
  EXPECT_EQ(s.sides_end, (std::vector<int>{1, 1, 1}));
}

TEST(Solver, ZenoBurstIsReportedNotHung) {
  Chatter sys;
  Options o = quiet(5.0);
  const auto t0 = std::chrono::steady_clock::now();
  const auto s = integrate(sys, o);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(s.status, Status::Zeno) << s.message;
  EXPECT_NEAR(s.t_end, 1.0, 1e-6);  // it reached the surface at t = 1, then chattered
  EXPECT_NE(s.message.find("Zeno"), std::string::npos);
  EXPECT_LT(wall, 30.0);
}

TEST(Solver, SampledDataMatchesDiscreteSolution) {
  const double k = 3.0, h = 0.01;
  SampledP sys(k);
  Options o = quiet(1.0);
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
  for (Method m : {Method::BDF, Method::Adams}) {
    Options o = quiet(5.0);
    o.method = m;
    o.rtol = 1e-11;
    o.atol = 1e-14;
    const auto s = integrate(sys, o);
    ASSERT_EQ(s.status, Status::Ok);
    EXPECT_NEAR(s.x_end[0], std::exp(-5.0), 1e-10);
  }
}

TEST(Solver, FailureSaysWhenAndWhere) {
  Decay sys(true);
  Options o = quiet(2.0);
  const auto s = integrate(sys, o);
  EXPECT_EQ(s.status, Status::SolverFailure) << s.message;
  EXPECT_LT(s.t_end, 1.0);
  EXPECT_GT(s.t_end, 0.999);
  EXPECT_NE(s.message.find("non-finite right-hand side in decay_state"), std::string::npos) << s.message;
  EXPECT_GT(s.x_end[0], 1e4);  // the trajectory up to the failure is kept
}

TEST(Solver, StepLimitIsReported) {
  Decay sys(true);
  Options o = quiet(2.0);
  o.max_steps = 50;
  const auto s = integrate(sys, o);
  EXPECT_EQ(s.status, Status::StepLimit) << s.message;
  EXPECT_NE(s.message.find("step limit of 50"), std::string::npos) << s.message;
  EXPECT_LE(s.stats.steps, 50);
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
