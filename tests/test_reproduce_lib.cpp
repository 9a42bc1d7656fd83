// The reproduction's library (verify/reproduce.hpp) without running anything: the
// experiment list, and the verdicts decided from typed outcomes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include <cstdlib>

#include "data/process.hpp"
#include "models/params.hpp"
#include "verify/reproduce.hpp"

namespace {

using namespace settle;

// An approach-law outcome that ran to its end with the given reaching time.
reproduce::Outcome law(const std::string& fig, const std::string& name, double t_reach) {
  reproduce::Outcome o;
  o.e.group = fig;
  o.e.label = name;
  o.e.mode = "continuous";
  o.status = "ok";
  o.t_reach = t_reach;
  return o;
}

std::string figure3(const std::vector<reproduce::Outcome>& all) {
  for (const auto& v : reproduce::verdicts(all, false))
    if (v.paper == "Figure 3") return v.verdict;
  return "missing";
}

TEST(ReproduceLibrary, TwentySevenExperimentsFromTheRegistryLists) {
  const auto e = reproduce::experiments(false);
  EXPECT_EQ(e.size(), 2 * models::builtin_reaching_laws().size() + 5 * 3);
  std::set<std::string> ids;
  for (const auto& x : e) EXPECT_TRUE(ids.insert(x.id).second) << x.id;
  for (const auto& x : reproduce::experiments(true)) {
    if (x.group == "case1" || x.group == "case2") {
      EXPECT_NE(std::find(x.overrides.begin(), x.overrides.end(), "solver.t_final=2.0"), x.overrides.end()) << x.id;
    }
  }
}

TEST(ReproduceLibrary, Figure3IsDecidedByTheReachingTimes) {
  std::vector<reproduce::Outcome> all;
  double t = 2.0;
  for (const auto& l : models::reaching_law_family().names()) all.push_back(law("fig3", l, l == "cffop" ? 1.0 : (t += 0.1)));
  EXPECT_EQ(figure3(all), "supported");  // CFFOP reaches s = 0 first
  all[1].t_reach = 0.5;                   // another law is faster
  EXPECT_EQ(figure3(all), "not supported");
  all[1].t_reach = 1.0;                   // a tie counts against the claim
  EXPECT_EQ(figure3(all), "not supported");
  all[0].status = "solver_failure";       // CFFOP's run did not complete: nothing to rank
  EXPECT_EQ(figure3(all), "not checked");
}

}  // namespace

namespace {

TEST(ReproduceLibrary, OutcomesReadVerifysTypedFindings) {
  // extract() takes settling and chattering from Report::findings, not from JSON details:
  // the latest joint decides, a joint that never settles makes it inf, NaN fractions are skipped.
  settle::verify::Report r;
  r.located.scenario.model = settle::data::Model::Arm;
  r.findings.settled_e1 = {0.7, 1.3};
  r.findings.settled_s = {0.4, std::numeric_limits<double>::infinity()};
  r.findings.hf_fraction = {std::numeric_limits<double>::quiet_NaN(), 0.02, 0.01};
  settle::reproduce::Outcome o;
  settle::reproduce::extract(r, o);
  EXPECT_EQ(o.settle_e1, 1.3);
  EXPECT_TRUE(std::isinf(o.settle_s));
  EXPECT_EQ(o.hf, 0.02);
  settle::verify::Report none;
  settle::reproduce::Outcome n;
  settle::reproduce::extract(none, n);
  EXPECT_TRUE(std::isnan(n.settle_e1));
  EXPECT_TRUE(std::isnan(n.hf));
}

}  // namespace

// The figure processes settle starts get one BLAS thread unless the user chose (numpy's
// OpenBLAS would otherwise spin a thread per core beside the simulations), and the rest of the
// environment unchanged.
TEST(Processes, FigureProcessesGetOneBlasThreadUnlessTheUserChose) {
  const std::vector<std::string> show = {"/bin/sh", "-c", "echo \"$OPENBLAS_NUM_THREADS $OMP_NUM_THREADS $SETTLE_TEST_MARK\""};
  ::unsetenv("OPENBLAS_NUM_THREADS");
  ::unsetenv("OMP_NUM_THREADS");
  ::setenv("SETTLE_TEST_MARK", "kept", 1);
  std::string out;
  ASSERT_EQ(data::run_capture(show, &out), 0);
  EXPECT_EQ(out, "1 1 kept\n");
  // A user's choice of either is kept, and then neither is set (OpenBLAS reads its own first).
  ::setenv("OPENBLAS_NUM_THREADS", "3", 1);
  out.clear();
  ASSERT_EQ(data::run_capture(show, &out), 0);
  EXPECT_EQ(out, "3  kept\n");
  ::unsetenv("OPENBLAS_NUM_THREADS");
  ::setenv("OMP_NUM_THREADS", "4", 1);
  out.clear();
  ASSERT_EQ(data::run_capture(show, &out), 0);
  EXPECT_EQ(out, " 4 kept\n");
  ::unsetenv("OMP_NUM_THREADS");
  // A program named without a directory is found on the PATH.
  out.clear();
  ASSERT_EQ(data::run_capture({"sh", "-c", "echo found"}, &out), 0);
  EXPECT_EQ(out, "found\n");
  ::unsetenv("SETTLE_TEST_MARK");
  out.clear();
  EXPECT_EQ(data::run_capture({"/nonexistent/program"}, &out), 127);
}

// A job server runs its jobs in one process, one after another (the arguments as one JSON
// array per line, escaped), returns each job's status and output, and says -1 once the process
// has gone; a pool then runs the job as a process of its own.
TEST(Processes, AJobServerRunsJobsInOneProcessAndThePoolFallsBack) {
  const std::string loop =
      "while IFS= read -r line; do printf '%s %s\\n' \"$$\" \"$line\"; printf '\\036settle-job-done %s\\n' \"${#line}\"; done";
  data::JobServer server({"/bin/sh", "-c", loop});
  std::string a, b;
  const int ra = server.run({"x", "q\"uo\\te"}, &a);
  const int rb = server.run({"y"}, &b);
  const std::string line_a = "[\"x\",\"q\\\"uo\\\\te\"]";
  EXPECT_EQ(ra, static_cast<int>(line_a.size()));
  ASSERT_NE(a.find(' '), std::string::npos);
  EXPECT_EQ(a.substr(a.find(' ') + 1), line_a + "\n");
  EXPECT_EQ(rb, static_cast<int>(std::string("[\"y\"]").size()));
  EXPECT_EQ(a.substr(0, a.find(' ')), b.substr(0, b.find(' '))) << "the same process ran both jobs";

  data::JobServer gone({"/bin/sh", "-c", "read -r line; echo partial"});
  std::string g;
  EXPECT_EQ(gone.run({"z"}, &g), -1);

  data::JobPool pool({"/bin/sh", "-c", "exit 0"}, {"/bin/sh", "-c", "echo alone \"$@\"; exit 4", "sh"});
  std::string p;
  EXPECT_EQ(pool.run({"u", "v"}, &p), 4);
  EXPECT_EQ(p, "alone u v\n");
}

// plot_run.py --serve: a job's error is that job's (its status and one line), and the server
// goes on to the next.
TEST(Processes, ThePlotServerSurvivesAFailingJob) {
  data::JobServer server({SETTLE_PYTHON3, std::string(SETTLE_SOURCE_DIR) + "/tools/plot_run.py", "--serve"});
  std::string a, b;
  EXPECT_EQ(server.run({"/nonexistent/run.h5", "/tmp"}, &a), 2);
  EXPECT_NE(a.find("plot_run.py: /nonexistent/run.h5: cannot open"), std::string::npos) << a;
  EXPECT_EQ(server.run({"only_one_argument"}, &b), 2);
  EXPECT_NE(b.find("usage"), std::string::npos) << b;
}
