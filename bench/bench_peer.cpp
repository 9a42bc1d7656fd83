// settle against the first loop a C++ user writes by hand, side by side in one run.
//
//   BM_LeanPeer/Case1/lean       the lean peer: Boost.Odeint's controlled Dormand-Prince 5(4)
//                                over its own right-hand side (lean_case1.hpp, written from the
//                                model description, no settle code), branches from the state
//   BM_Peer/<case>/shared_model  the same stepper over settle's own ClosedLoop (branches from
//                                the state, quadratures appended): not a lean peer, it pays
//                                settle's model overhead; Case 2 has no lean peer yet
//   BM_Settle/<case>/<method>    settle's continuous mode with that method, events located
//
// Both at the scenario's tolerances (rtol 1e-8, atol 1e-10, or --benchmark_filter with the
// WP_ rows below for others). Each row reports its error against a tight run of settle
// (verner56, rtol 1e-12, atol 1e-14, computed once per case):
//   err_e1   max |delta e1| over joints at t = 0.25, 0.5, 1, 2, 5, 10 s [rad]
//   err_iae  max relative error of IAE over joints
//   err_isv  max relative error of ISV(tau_m) over joints
// and its work: rhs (right-hand sides), steps. The speed ratio at equal accuracy is read off
// the rows (tools/work_precision.py draws it for rtol 1e-5 ... 1e-11).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "data/run.hpp"
#include "data/scenario.hpp"
#include "lean_case1.hpp"
#include "models/closed_loop.hpp"

using namespace settle;

namespace {

const std::vector<double> kCheckTimes = {0.25, 0.5, 1.0, 2.0, 5.0, 10.0};

std::string path(const std::string& n) {
  return std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/" + n + ".toml";
}

// What the errors are measured on: e1 at the check times and the quadratures at the end.
struct Outcome {
  std::vector<double> e1;    // check time major, joint minor
  std::vector<double> quad;  // IAE, ITAE, ISV(tau_m), ISV(tau_c), T_sat per joint
  long rhs = 0, steps = 0;
  bool ok = true;
};

data::Scenario scenario(const std::string& name, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> ov = {"solver.output_rate=4"};  // rows every 0.25 s: the check times
  ov.insert(ov.end(), extra.begin(), extra.end());
  return data::load_scenario(path(name), ov);
}

Outcome run_settle(const data::Scenario& sc) {
  const auto r = data::simulate(sc);
  Outcome o;
  o.ok = r.summary.ok();
  o.rhs = r.summary.stats.rhs_evals + r.summary.stats.rhs_evals_jac;
  o.steps = r.summary.stats.steps;
  o.quad = r.summary.quad_end;
  const auto* e1 = r.trajectory.find("e1");
  const int n = sc.plant.joints;
  for (double tc : kCheckTimes) {
    for (std::size_t k = 0; k < r.trajectory.size(); ++k) {
      if (r.trajectory.kind[k] == 0 || r.trajectory.kind[k] == 4) {
        if (std::abs(r.trajectory.t[k] - tc) < 1e-12) {
          for (int i = 0; i < n; ++i) o.e1.push_back(e1->data[k * n + i]);
          break;
        }
      }
    }
  }
  return o;
}

// The peer: odeint's runge_kutta_dopri5 under its controlled stepper, driven to each check
// time by integrate_times. The model is settle's ClosedLoop, its branches taken from the state
// at every evaluation (sides_from_state), as a loop without modes does.
Outcome run_peer(const data::Scenario& sc) {
  namespace odeint = boost::numeric::odeint;
  models::LoopOptions lo;  // no arrival holds: a plain loop has no modes to hold
  const auto owned = data::closed_loop(sc, lo);
  models::ClosedLoop& loop = *owned;
  const std::size_t nx = loop.num_states(), nq = loop.num_quadratures();
  std::vector<double> y(nx + nq, 0.0), g;
  loop.initial_state(0.0, y.data());
  std::vector<int> sides;
  solver::sides_from_state(loop, 0.0, y.data(), sides, g);
  Outcome o;
  auto f = [&](const std::vector<double>& s, std::vector<double>& ds, double t) {
    ++o.rhs;
    solver::sides_from_state(loop, t, s.data(), sides, g);
    loop.rhs(t, s.data(), sides.data(), ds.data());
    loop.quadrature_rhs(t, s.data(), sides.data(), ds.data() + nx);
  };
  const int n = sc.plant.joints;
  std::vector<double> times = {0.0};
  times.insert(times.end(), kCheckTimes.begin(), kCheckTimes.end());
  const auto reference = sc.reference.make(n);
  const models::Reference& ref = *reference;
  auto observe = [&](const std::vector<double>& s, double t) {
    if (t <= 0.0) return;
    models::VecN r, rd, rdd;
    ref.eval(t, r, rd, rdd, false);
    for (int i = 0; i < n; ++i) o.e1.push_back(r[i] - s[static_cast<std::size_t>(i)]);
  };
  auto stepper = odeint::make_controlled(sc.solver.atol, sc.solver.rtol,
                                         odeint::runge_kutta_dopri5<std::vector<double>>());
  o.steps = static_cast<long>(odeint::integrate_times(stepper, f, y, times.begin(), times.end(), 1e-6, observe));
  o.quad.assign(y.begin() + static_cast<long>(nx), y.end());
  return o;
}

// The lean peer of Case 1 (lean_case1.hpp: its own right-hand side, written from the model
// description, no settle code) under the same odeint stepper and check times. Its quadratures
// are IAE and ISV(tau_m), laid out as settle's (ITAE and the rest NaN).
Outcome run_lean_case1(const data::Scenario& sc) {
  namespace odeint = boost::numeric::odeint;
  const lean::Case1 model;
  using State = std::array<double, 10>;
  State y;
  model.initial(y.data());
  Outcome o;
  auto f = [&](const State& s, State& ds, double t) {
    ++o.rhs;
    model.rhs(t, s.data(), ds.data());
  };
  std::vector<double> times = {0.0};
  times.insert(times.end(), kCheckTimes.begin(), kCheckTimes.end());
  auto observe = [&](const State& s, double t) {
    if (t <= 0.0) return;
    double r[2], rd[2], rdd[2];
    lean::Case1::reference(t, r, rd, rdd);
    for (int i = 0; i < 2; ++i) o.e1.push_back(r[i] - s[static_cast<std::size_t>(i)]);
  };
  auto stepper = odeint::make_controlled(sc.solver.atol, sc.solver.rtol, odeint::runge_kutta_dopri5<State>());
  o.steps = static_cast<long>(odeint::integrate_times(stepper, f, y, times.begin(), times.end(), 1e-6, observe));
  o.quad = {y[6], y[7], NAN, NAN, y[8], y[9]};
  return o;
}

// The tight reference of a case, once per process.
const Outcome& reference(const std::string& name) {
  static std::map<std::string, Outcome> refs;
  auto it = refs.find(name);
  if (it == refs.end())
    it = refs.emplace(name, run_settle(scenario(name, {"solver.method=\"verner56\"", "solver.rtol=1e-12", "solver.atol=1e-14"}))).first;
  return it->second;
}

void report(benchmark::State& st, const Outcome& o, const Outcome& ref, int n) {
  double e1 = 0.0, iae = 0.0, isv = 0.0;
  const std::size_t m = std::min(o.e1.size(), ref.e1.size());
  for (std::size_t k = 0; k < m; ++k) e1 = std::max(e1, std::abs(o.e1[k] - ref.e1[k]));
  if (m < ref.e1.size()) e1 = INFINITY;
  for (int i = 0; i < n; ++i) {
    iae = std::max(iae, std::abs(o.quad[i] - ref.quad[i]) / std::abs(ref.quad[i]));
    isv = std::max(isv, std::abs(o.quad[2 * n + i] - ref.quad[2 * n + i]) / std::abs(ref.quad[2 * n + i]));
  }
  st.counters["err_e1"] = e1;
  st.counters["err_iae"] = iae;
  st.counters["err_isv"] = isv;
  st.counters["rhs"] = static_cast<double>(o.rhs);
  st.counters["steps"] = static_cast<double>(o.steps);
  if (!o.ok) st.SkipWithError("the run failed");
}

std::vector<std::string> tolerances(double rtol) {
  if (rtol <= 0) return {};
  char r[32], a[32];
  std::snprintf(r, sizeof r, "solver.rtol=%.3g", rtol);
  std::snprintf(a, sizeof a, "solver.atol=%.3g", rtol * 1e-2);
  return {r, a};
}

// Time `run` on scenario `sc` of case `name` and report its errors against the reference.
template <class Run>
void measure(benchmark::State& st, const char* name, const data::Scenario& sc, Run run) {
  const Outcome& ref = reference(name);
  Outcome o;
  for (auto _ : st) {
    o = run(sc);
    benchmark::DoNotOptimize(o.quad.data());
  }
  report(st, o, ref, sc.plant.joints);
}

// The model-sharing loop: settle's ClosedLoop under odeint. Not a lean peer (it pays settle's
// model overhead); kept for Case 2, which has no lean peer yet.
void BM_Peer(benchmark::State& st, const char* name, double rtol) {
  measure(st, name, scenario(name, tolerances(rtol)), run_peer);
}

void BM_LeanPeer(benchmark::State& st, const char* name, double rtol) {
  measure(st, name, scenario(name, tolerances(rtol)), run_lean_case1);
}

void BM_Settle(benchmark::State& st, const char* name, const char* method, double rtol) {
  auto extra = tolerances(rtol);
  extra.push_back(std::string("solver.method=\"") + method + "\"");
  measure(st, name, scenario(name, extra), run_settle);
}

// The shipped tolerances, side by side.
#define SETTLE_SIDE_BY_SIDE(label, name)                                                               \
  BENCHMARK_CAPTURE(BM_Peer, label/shared_model, name, 0.0)->Unit(benchmark::kMillisecond)->Iterations(3); \
  BENCHMARK_CAPTURE(BM_Settle, label/bdf, name, "bdf", 0.0)->Unit(benchmark::kMillisecond)->Iterations(3); \
  BENCHMARK_CAPTURE(BM_Settle, label/adams, name, "adams", 0.0)->Unit(benchmark::kMillisecond)->Iterations(3); \
  BENCHMARK_CAPTURE(BM_Settle, label/bs23, name, "bs23", 0.0)->Unit(benchmark::kMillisecond)->Iterations(3); \
  BENCHMARK_CAPTURE(BM_Settle, label/dp45, name, "dp45", 0.0)->Unit(benchmark::kMillisecond)->Iterations(3); \
  BENCHMARK_CAPTURE(BM_Settle, label/verner56, name, "verner56", 0.0)->Unit(benchmark::kMillisecond)->Iterations(3)
BENCHMARK_CAPTURE(BM_LeanPeer, Case1/lean, "paper_case1", 0.0)->Unit(benchmark::kMillisecond)->Iterations(3);
SETTLE_SIDE_BY_SIDE(Case1, "paper_case1");
SETTLE_SIDE_BY_SIDE(Case2, "paper_case2_aso");

// Work-precision rows (tools/work_precision.py): every method and the peer at rtol 1e-5 ...
// 1e-11 (atol = rtol / 100).
void register_work_precision() {
  const char* cases[] = {"paper_case1", "paper_case2_aso"};
  const char* methods[] = {"bdf", "adams", "bs23", "dp45", "verner56"};
  for (const char* c : cases) {
    for (int k = 5; k <= 11; ++k) {
      const double rtol = std::pow(10.0, -k);
      const std::string tag = std::string("WP/") + c + "/rtol1e-" + std::to_string(k);
      benchmark::RegisterBenchmark((tag + "/peer_dp45").c_str(), BM_Peer, c, rtol)
          ->Unit(benchmark::kMillisecond)->Iterations(1);
      if (std::string(c) == "paper_case1")
        benchmark::RegisterBenchmark((tag + "/lean_peer_dp45").c_str(), BM_LeanPeer, c, rtol)
            ->Unit(benchmark::kMillisecond)->Iterations(1);
      for (const char* m : methods)
        benchmark::RegisterBenchmark((tag + "/" + m).c_str(), BM_Settle, c, m, rtol)
            ->Unit(benchmark::kMillisecond)->Iterations(1);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_work_precision();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
