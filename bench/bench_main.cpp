// settle benchmarks (Google Benchmark). Speed targets live here, never in unit tests.
//   BM_Rhs/Case2           one right-hand-side evaluation of Case 2 (21 nodes, 92 states)
//   BM_Run/<case>/<mode>   a whole 10 s run at the shipped settings (continuous, sampled 1 ms,
//                          rk4 1 ms);
//                          Case 2 also at atol 1e-8 and with BDF + difference-quotient Jacobian
//   BM_Jacobian/<arm>      one dense difference-quotient Jacobian as CVODES forms it (n_x + 1
//                          right-hand sides) and the LU of its Newton matrix (issue 15, item 6)
//   BM_Run/<arm>/<method>  2 s of each arm with every continuous method (issue 15, item 6)
//   BM_PeakRss/<T>         peak resident memory of `settle simulate -o` on Case 2 over T = 10,
//                          100, 1000 s at 1 kHz output (rows stream into the file: the peak must
//                          not grow with T); each run in a child process, whose peak is its own
#include <benchmark/benchmark.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "data/run.hpp"
#include "data/scenario.hpp"
#include "models/closed_loop.hpp"

using namespace settle;

namespace {
std::string path(const std::string& n) {
  return std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/" + n + ".toml";
}

void BM_Rhs(benchmark::State& st, const char* scenario) {
  const auto sc = data::load_scenario(path(scenario));
  const auto owned = data::closed_loop(sc, {});
  models::ClosedLoop& loop = *owned;
  std::vector<double> x(loop.num_states()), xd(loop.num_states()), g(loop.roots().size());
  loop.initial_state(0, x.data());
  std::vector<int> sides;
  solver::sides_from_state(loop, 0.0, x.data(), sides, g);
  double t = 0.1;
  for (auto _ : st) {
    loop.rhs(t, x.data(), sides.data(), xd.data());
    benchmark::DoNotOptimize(xd.data());
    t += 1e-9;
  }
  st.counters["states"] = static_cast<double>(loop.num_states());
  st.counters["joints"] = loop.joints();
}
BENCHMARK_CAPTURE(BM_Rhs, Case2, "paper_case2_aso");
// The right-hand side by arm (issue 15): the closed-form two-link arm, the same arm from its
// URDF through KDL, the planar 3-joint arm and the 6-joint UR5 (nominal and true model each).
BENCHMARK_CAPTURE(BM_Rhs, Case1, "paper_case1");
BENCHMARK_CAPTURE(BM_Rhs, Case1Urdf, "paper_case1_urdf");
BENCHMARK_CAPTURE(BM_Rhs, Planar3, "planar3");
BENCHMARK_CAPTURE(BM_Rhs, Ur5, "ur5");

// One Newton matrix I - gamma J with J by forward differences, column by column, as CVODES'
// dense difference quotient does it (n_x + 1 right-hand sides), then its LU.
void BM_Jacobian(benchmark::State& st, const char* scenario) {
  const auto sc = data::load_scenario(path(scenario));
  const auto owned = data::closed_loop(sc, {});
  models::ClosedLoop& loop = *owned;
  const std::size_t nx = loop.num_states();
  std::vector<double> x(nx), f0(nx), f1(nx), g(loop.roots().size());
  loop.initial_state(0, x.data());
  std::vector<int> sides;
  solver::sides_from_state(loop, 0.0, x.data(), sides, g);
  Eigen::MatrixXd newton(nx, nx);
  const double t = 0.1, gamma = 1e-4;
  for (auto _ : st) {
    loop.rhs(t, x.data(), sides.data(), f0.data());
    for (std::size_t j = 0; j < nx; ++j) {
      const double xj = x[j], inc = 1.49e-8 * std::max(std::abs(xj), 1e-3);
      x[j] = xj + inc;
      loop.rhs(t, x.data(), sides.data(), f1.data());
      x[j] = xj;
      for (std::size_t i = 0; i < nx; ++i) newton(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          (i == j ? 1.0 : 0.0) - gamma * (f1[i] - f0[i]) / inc;
    }
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(newton);
    benchmark::DoNotOptimize(lu.matrixLU().data());
  }
  st.counters["states"] = static_cast<double>(nx);
  st.counters["rhs_per_jacobian"] = static_cast<double>(nx + 1);
}
BENCHMARK_CAPTURE(BM_Jacobian, Case1, "paper_case1");
BENCHMARK_CAPTURE(BM_Jacobian, Case2, "paper_case2_aso");
BENCHMARK_CAPTURE(BM_Jacobian, Planar3, "planar3");
BENCHMARK_CAPTURE(BM_Jacobian, Ur5, "ur5");

void BM_Run(benchmark::State& st, const char* scenario, const char* mode,
            const char* extra = nullptr) {
  std::vector<std::string> ov = {std::string("solver.mode=\"") + mode + "\"", "solver.output_rate=100"};
  // `extra`: scenario overrides separated by ';'.
  for (std::string rest = extra ? extra : ""; !rest.empty();) {
    const auto cut = rest.find(';');
    ov.push_back(rest.substr(0, cut));
    rest = cut == std::string::npos ? "" : rest.substr(cut + 1);
  }
  const auto sc = data::load_scenario(path(scenario), ov);
  long steps = 0, rhs = 0, jac_rhs = 0, events = 0, restarts = 0;
  for (auto _ : st) {
    auto r = data::simulate(sc);
    steps = r.summary.stats.steps;
    rhs = r.summary.stats.rhs_evals + r.summary.stats.rhs_evals_jac;
    jac_rhs = r.summary.stats.rhs_evals_jac;
    restarts = r.summary.stats.reinits;
    events = static_cast<long>(r.events.size());
    benchmark::DoNotOptimize(r.metrics.iae.data());
  }
  st.counters["steps"] = static_cast<double>(steps);
  st.counters["rhs"] = static_cast<double>(rhs);
  st.counters["jac_rhs"] = static_cast<double>(jac_rhs);
  st.counters["restarts"] = static_cast<double>(restarts);
  st.counters["events"] = static_cast<double>(events);
  st.counters["states"] = static_cast<double>(data::closed_loop(sc, {})->num_states());
}
BENCHMARK_CAPTURE(BM_Run, Case1/continuous, "paper_case1", "continuous")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Run, Case1/sampled, "paper_case1", "sampled")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Run, Case1/rk4, "paper_case1", "rk4")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Run, Case2/continuous, "paper_case2_aso", "continuous")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Run, Case2/sampled, "paper_case2_aso", "sampled")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Run, Case2/rk4, "paper_case2_aso", "rk4")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Run, Case2/continuous_atol1e-8, "paper_case2_aso", "continuous", "solver.atol=1e-8")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Run, Case2/continuous_bdf, "paper_case2_aso", "continuous", "solver.method=\"bdf\"")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Run, Case2noASO/continuous, "paper_case2_no_aso", "continuous")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Run, Case1Urdf/continuous, "paper_case1_urdf", "continuous")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Run, Planar3/continuous, "planar3", "continuous")->Unit(benchmark::kMillisecond);
// Which integrator, Jacobian and linear solver for n = 2, 3 and 6 (issue 15, item 6): 2 s of
// each arm with every continuous method (BDF and DIRK with the dense difference-quotient
// Jacobian and dense LU, Adams with fixed-point iteration, three explicit pairs).
#define SETTLE_BY_METHOD(label, name)                                                                         \
  BENCHMARK_CAPTURE(BM_Run, label/bs23, name, "continuous", "solver.t_final=2;solver.method=\"bs23\"")->Unit(benchmark::kMillisecond); \
  BENCHMARK_CAPTURE(BM_Run, label/dp45, name, "continuous", "solver.t_final=2;solver.method=\"dp45\"")          \
      ->Unit(benchmark::kMillisecond);                                                                          \
  BENCHMARK_CAPTURE(BM_Run, label/bdf, name, "continuous", "solver.t_final=2;solver.method=\"bdf\"")            \
      ->Unit(benchmark::kMillisecond);                                                                          \
  BENCHMARK_CAPTURE(BM_Run, label/dirk45, name, "continuous", "solver.t_final=2;solver.method=\"dirk45\"")      \
      ->Unit(benchmark::kMillisecond);                                                                          \
  BENCHMARK_CAPTURE(BM_Run, label/adams, name, "continuous", "solver.t_final=2;solver.method=\"adams\"")        \
      ->Unit(benchmark::kMillisecond)
SETTLE_BY_METHOD(ByMethod/Case1, "paper_case1");
SETTLE_BY_METHOD(ByMethod/Planar3, "planar3");
SETTLE_BY_METHOD(ByMethod/Ur5, "ur5");
// Dense difference-quotient Jacobian or matrix-free GMRES for BDF (solver.linear_solver), by
// state size: Case 2 with 3 to 21 network nodes (4 states per node), the 3-joint arm with its
// network (117 states) and the UR5 (18). The crossover sets kDenseUpToStates.
#define SETTLE_BY_LINSOL(label, name, extra)                                                                      \
  BENCHMARK_CAPTURE(BM_Run, LinearSolver/label/dense, name, "continuous",                                          \
                    "solver.t_final=2;solver.method=\"bdf\";solver.linear_solver=\"dense\"" extra)                \
      ->Unit(benchmark::kMillisecond);                                                                              \
  BENCHMARK_CAPTURE(BM_Run, LinearSolver/label/gmres, name, "continuous",                                          \
                    "solver.t_final=2;solver.method=\"bdf\";solver.linear_solver=\"gmres\"" extra)                \
      ->Unit(benchmark::kMillisecond)
SETTLE_BY_LINSOL(Case2Nodes3, "paper_case2_aso", ";controller.nn.nodes=3");
SETTLE_BY_LINSOL(Case2Nodes6, "paper_case2_aso", ";controller.nn.nodes=6");
SETTLE_BY_LINSOL(Case2Nodes9, "paper_case2_aso", ";controller.nn.nodes=9");
SETTLE_BY_LINSOL(Case2Nodes12, "paper_case2_aso", ";controller.nn.nodes=12");
SETTLE_BY_LINSOL(Case2Nodes21, "paper_case2_aso", "");
SETTLE_BY_LINSOL(Planar3, "planar3", "");
SETTLE_BY_LINSOL(Ur5, "ur5", "");

// Peak RSS [MiB] of one streamed run of Case 2 over t_final seconds, in a child process.
double peak_rss_of_run(double t_final) {
  const std::string out = "/tmp/settle_bench_rss_" + std::to_string(::getpid()) + ".h5";
  const pid_t pid = ::fork();
  if (pid == 0) {
    const auto sc = data::load_scenario(path("paper_case2_aso"),
                                        {"solver.t_final=" + std::to_string(t_final), "solver.rtol=1e-6", "solver.atol=1e-8"});
    data::RunFileStream stream(out);
    const auto r = data::simulate(sc, {}, &stream);
    stream.finish(r);
    std::_Exit(r.summary.ok() ? 0 : 1);
  }
  int status = 0;
  struct rusage ru {};
  ::wait4(pid, &status, 0, &ru);
  std::remove(out.c_str());
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return -1.0;
  return static_cast<double>(ru.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

void BM_PeakRss(benchmark::State& st) {
  const double t_final = static_cast<double>(st.range(0));
  double rss = 0.0;
  for (auto _ : st) rss = peak_rss_of_run(t_final);
  if (rss < 0) st.SkipWithError("the run failed");
  st.counters["peak_rss_MiB"] = rss;
  st.counters["rows"] = t_final * 1000.0;
}
BENCHMARK(BM_PeakRss)->Arg(10)->Arg(100)->Arg(1000)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
