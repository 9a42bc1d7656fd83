// settle tune: the cost of one evaluation (every training case simulated, in parallel) and of a
// whole small tuning run. Run: build/bench/settle_bench_tune
#include <benchmark/benchmark.h>

#include <string>

#include "tuning/optimize.hpp"

namespace {

using namespace settle::tuning;

// One evaluation of a shipped tuning file at its start: the training cases on the threads.
void BM_Evaluation(benchmark::State& st, const char* file) {
  const Spec spec = load_spec(std::string(SETTLE_SOURCE_DIR) + "/data/tuning/" + file);
  Evaluator ev(spec);
  for (auto _ : st) {
    Evaluator fresh(spec);
    fresh.measure_start();  // the evaluation proper: every case, in parallel
    benchmark::DoNotOptimize(fresh.start_raw().data());
  }
  st.counters["cases"] = static_cast<double>(spec.training.size());
  st.counters["threads"] = ev.threads();
}
BENCHMARK_CAPTURE(BM_Evaluation, Case1, "case1_cffop.toml")->Unit(benchmark::kMillisecond)->Iterations(2);

// The analytic problem of the tests, LN_BOBYQA to convergence (about 15 evaluations).
void BM_AnalyticRun(benchmark::State& st) {
  const Spec spec = load_spec(std::string(SETTLE_SOURCE_DIR) + "/tests/tuning/analytic.toml");
  std::size_t n = 0;
  for (auto _ : st) {
    Evaluator ev(spec);
    ev.measure_start();
    run_tuning(spec, ev);
    n = ev.history().size();
  }
  st.counters["evaluations"] = static_cast<double>(n);
}
BENCHMARK(BM_AnalyticRun)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
