// settle campaign's scaling (issue 16): the same 192-sample campaign (Case 1 over 2 s, the true
// masses varied within the paper's +-20 %) on 1 and 2 threads, and on 1 and 2 MPI ranks
// (mpirun in a child process over shared memory, `--mca pml ob1 --mca btl self,vader`; its
// start-up, about 0.3 s, is inside the time). Target on the 2-core machine: 2 threads >= 1.8x
// one thread, 2 ranks >= 1.8x one rank. samples_per_s is the rate.
//
// The machine's own ceiling: BM_CampaignTwoProcesses runs two independent one-thread campaigns at
// once; its samples_per_s over BM_CampaignThreads/1's is what two cores give this code with no
// coordination at all (the cores are shared with other machines: it is below 2 when they are busy).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <unistd.h>

#include "campaign/run.hpp"

using namespace settle;

namespace {

constexpr int kSamples = 192;

std::string campaign_file() {
  static const std::string path = [] {
    const std::string p = "/tmp/settle_bench_campaign_" + std::to_string(::getpid()) + ".toml";
    std::ofstream(p) << "[campaign]\nbase = \"" << SETTLE_SOURCE_DIR << "/data/scenarios/paper_case1.toml\"\n"
                     << "set = [\"solver.t_final=2.0\", \"solver.output_rate=100.0\"]\n"
                     << "[sampling]\nmethod = \"sobol\"\nsamples = " << kSamples << "\n"
                     << "[[input]]\nkey = \"plant.true.m1\"\nlow = 0.4\nhigh = 0.6\n"
                     << "[[input]]\nkey = \"plant.true.m2\"\nlow = 1.2\nhigh = 1.8\n";
    return p;
  }();
  return path;
}

void BM_CampaignThreads(benchmark::State& st) {
  const campaign::Spec spec = campaign::load_spec(campaign_file());
  const std::string out = "/tmp/settle_bench_campaign_" + std::to_string(::getpid()) + ".h5";
  for (auto _ : st) {
    campaign::Results r(spec);
    campaign::RunOptions o;
    o.threads = static_cast<int>(st.range(0));
    campaign::run(spec, r, out, o);
  }
  std::remove(out.c_str());
  st.counters["samples_per_s"] = benchmark::Counter(kSamples * static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CampaignThreads)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

void BM_CampaignRanks(benchmark::State& st) {
  const std::string out = "/tmp/settle_bench_campaign_ranks_" + std::to_string(::getpid()) + ".h5";
  const std::string cmd = "mpirun --allow-run-as-root --oversubscribe --mca pml ob1 --mca btl self,vader -n " + std::to_string(st.range(0)) + " " + SETTLE_BINARY +
                          " campaign " + campaign_file() + " -q --no-figures -o " + out + " > /dev/null 2>&1";
  for (auto _ : st)
    if (std::system(cmd.c_str()) != 0) st.SkipWithError("mpirun failed");
  std::remove(out.c_str());
  st.counters["samples_per_s"] = benchmark::Counter(kSamples * static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CampaignRanks)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

// Two independent one-thread campaigns at once (two processes, no coordination): the ceiling.
void BM_CampaignTwoProcesses(benchmark::State& st) {
  const std::string stem = "/tmp/settle_bench_campaign_pair_" + std::to_string(::getpid());
  const std::string one = std::string(SETTLE_BINARY) + " campaign " + campaign_file() + " -q --no-figures --threads 1 -o ";
  // Fails when either campaign fails (wait alone would report success).
  const std::string cmd = "(" + one + stem + "a.h5 & p=$!; " + one + stem + "b.h5; rb=$?; wait $p; ra=$?; exit $((ra || rb))) > /dev/null 2>&1";
  for (auto _ : st)
    if (std::system(cmd.c_str()) != 0) st.SkipWithError("a campaign failed");
  std::remove((stem + "a.h5").c_str());
  std::remove((stem + "b.h5").c_str());
  st.counters["samples_per_s"] = benchmark::Counter(2.0 * kSamples * static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CampaignTwoProcesses)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
