// The lean peer of the benchmarks (bench/lean_case1.hpp, its own right-hand side written from
// the model description) is the same closed loop as settle's Case 1: at tight tolerances both
// agree on e1 at the check times and on IAE and ISV(tau_m) far below what the benchmark's
// errors measure, so the ratios in docs/performance.md compare like with like.
#include <gtest/gtest.h>

#include <array>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <vector>

#include "../bench/lean_case1.hpp"
#include "data/run.hpp"
#include "data/scenario.hpp"

using namespace settle;

TEST(Peer, TheLeanCase1PeerIsSettlesClosedLoop) {
  namespace odeint = boost::numeric::odeint;
  const std::vector<double> checks = {0.25, 0.5, 1.0, 2.0, 5.0, 10.0};
  // settle, tight, with rows at the check times.
  const auto sc = data::load_scenario(std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/paper_case1.toml",
                                      {"solver.output_rate=4", "solver.method=\"verner56\"", "solver.rtol=1e-11", "solver.atol=1e-13"});
  const auto run = data::simulate(sc);
  ASSERT_TRUE(run.summary.ok()) << run.summary.message;
  const auto* e1 = run.trajectory.find("e1");
  ASSERT_NE(e1, nullptr);
  // The peer, tight.
  const lean::Case1 model;
  using State = std::array<double, 10>;
  State y;
  model.initial(y.data());
  std::vector<double> times = {0.0};
  times.insert(times.end(), checks.begin(), checks.end());
  std::vector<double> peer;
  auto f = [&](const State& s, State& ds, double t) { model.rhs(t, s.data(), ds.data()); };
  auto observe = [&](const State& s, double t) {
    if (t <= 0.0) return;
    double r[2], rd[2], rdd[2];
    lean::Case1::reference(t, r, rd, rdd);
    for (int i = 0; i < 2; ++i) peer.push_back(r[i] - s[static_cast<std::size_t>(i)]);
  };
  odeint::integrate_times(odeint::make_controlled(1e-13, 1e-11, odeint::runge_kutta_dopri5<State>()), f, y, times.begin(),
                          times.end(), 1e-6, observe);
  ASSERT_EQ(peer.size(), 2 * checks.size());
  std::size_t k = 0;
  for (double tc : checks) {
    bool found = false;
    for (std::size_t r = 0; r < run.trajectory.size() && !found; ++r) {
      if ((run.trajectory.kind[r] != 0 && run.trajectory.kind[r] != 4) || std::abs(run.trajectory.t[r] - tc) > 1e-12) continue;
      for (int i = 0; i < 2; ++i) EXPECT_NEAR(peer[k + i], e1->data[r * 2 + i], 1e-8) << "t = " << tc << ", joint " << i + 1;
      found = true;
    }
    EXPECT_TRUE(found) << tc;
    k += 2;
  }
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(y[6 + i] / run.metrics.iae[i], 1.0, 1e-7) << "IAE, joint " << i + 1;
    EXPECT_NEAR(y[8 + i] / run.metrics.isv_m[i], 1.0, 1e-7) << "ISV(tau_m), joint " << i + 1;
  }
}
