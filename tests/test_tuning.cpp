// settle tune: the analytic tuning problem through the real pipeline (tuning file -> spec ->
// parallel simulations -> NLopt / Ceres -> record), an active constraint, resume, failures.
//
// The problem (tests/tuning/analytic.toml): the exponential reaching law
// s' = -rho1 s - rho2 sign(s), s(0) = s0 = 2, rho2 = 1, tuned in rho1. In closed form (checked
// against the simulation in Quadratures.ExponentialLawIaeAndIsvMatchClosedForms)
//   IAE(rho1) = s0/rho1 - rho2/rho1^2 ln(1 + rho1 s0/rho2),
//   ISV(rho1) = rho1 s0^2/2 + rho2 s0 + rho2^2 (t_f - T(rho1)),  T = ln(1 + rho1 s0/rho2)/rho1
// (the last term: while it slides, u chatters between -rho2 and +rho2, docs/sliding.md),
// and the objective J = IAE/IAE(1) + 0.4 ISV/ISV(1) has one minimum, found here by golden
// section on the closed form, independently of settle.
#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <ostream>
#include <regex>
#include <set>
#include <sstream>

#include "cli_helpers.hpp"
#include "solver/hybrid.hpp"
#include "tuning/history.hpp"
#include "tuning/optimize.hpp"
#include "verify/verify.hpp"

namespace {

namespace fs = std::filesystem;
using namespace settle::tuning;
using settle_test::bin;
using settle_test::sh;
using settle_test::slurp;

constexpr double kS0 = 2.0, kRho2 = 1.0, kWisv = 0.4, kTf = 4.0;

double iae(double r) { return kS0 / r - kRho2 / (r * r) * std::log(1 + r * kS0 / kRho2); }
double reach(double r) { return std::log(1 + r * kS0 / kRho2) / r; }
double isv(double r) { return r * kS0 * kS0 / 2 + kRho2 * kS0 + kRho2 * kRho2 * (kTf - reach(r)); }
double J(double r) { return iae(r) / iae(1.0) + kWisv * isv(r) / isv(1.0); }

double golden(const std::function<double(double)>& f, double a, double b) {
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int i = 0; i < 200; ++i) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    (f(c) < f(d) ? b : a) = f(c) < f(d) ? d : c;
  }
  return 0.5 * (a + b);
}

double rho_opt() { return golden(J, 0.1, 20.0); }

// s(t) of the exponential law before it reaches 0.
double s_at(double r, double t) { return (kS0 + kRho2 / r) * std::exp(-r * t) - kRho2 / r; }

fs::path scratch_dir() { return fs::temp_directory_path() / ("settle_tune_" + std::to_string(::getpid())); }

fs::path scratch(const std::string& name) {
  const fs::path d = scratch_dir();
  fs::create_directories(d);
  return d / name;
}

// Each test process removes its scratch directory when it ends (ctest runs every test in its
// own process: they were left behind in /tmp, one per test and run).
class RemoveScratch final : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(scratch_dir(), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const kRemoveScratch = ::testing::AddGlobalTestEnvironment(new RemoveScratch);

std::string write_file(const std::string& name, const std::string& text) {
  const fs::path p = scratch(name);
  std::ofstream(p) << text;
  return p.string();
}

// The analytic tuning file with the algorithm section replaced and extra text appended.
std::string analytic(const std::string& algorithm_toml, const std::string& extra = "") {
  std::string t = slurp(std::string(SETTLE_SOURCE_DIR) + "/tests/tuning/analytic.toml");
  t = std::regex_replace(t, std::regex("base = \"[^\"]*\""),
                         "base = \"" + std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/approach_fig3.toml\"");
  t = t.substr(0, t.find("[algorithm]"));
  return t + extra + "\n[algorithm]\n" + algorithm_toml + "\n";
}

Spec spec_of(const std::string& name, const std::string& text) {
  const fs::path p = scratch(name + ".toml");
  std::ofstream(p) << text;
  return load_spec(p.string());
}

double tuned_rho(const Evaluator& ev) {
  const Evaluation* b = ev.best();
  EXPECT_NE(b, nullptr);
  return b ? b->x.at(0) : NAN;
}

struct Family {
  const char* name;
  const char* algorithm;  // the [algorithm] table's body
  double rel_tol;         // on rho1 against the closed-form optimum
  double j_tol = 1e-9;    // on J(rho1) - J(rho*) (J is flat: J'' rho*^2 / J = 0.2)
};
// How gtest (and ctest's test list) shows a family: its name, not the struct's bytes.
void PrintTo(const Family& f, std::ostream* os) { *os << f.name; }

class AnalyticOptimum : public ::testing::TestWithParam<Family> {};

TEST_P(AnalyticOptimum, ReachesTheClosedFormOptimum) {
  const Family& f = GetParam();
  const Spec spec = spec_of(f.name, analytic(f.algorithm));
  Evaluator ev(spec);
  ev.measure_start();
  // The start is the normalisation: J(start) = 1 + 0.4.
  ASSERT_EQ(ev.start_raw().size(), 2u);
  EXPECT_NEAR(ev.start_raw()[0], iae(1.0), 1e-8);
  EXPECT_NEAR(ev.start_raw()[1], isv(1.0), 4e-8);  // the quadratures at rtol 1e-10
  const RunOutcome out = run_tuning(spec, ev);
  ASSERT_FALSE(out.stopped) << out.stop_reason;
  const double r = tuned_rho(ev), r_opt = rho_opt();
  EXPECT_NEAR(r / r_opt - 1.0, 0.0, f.rel_tol) << f.name << ": rho1 = " << r << ", closed form " << r_opt
                                                << " after " << ev.history().size() << " evaluations";
  EXPECT_NEAR(ev.best()->objective, J(r), 1e-7);  // the recorded objective is the closed form's
  EXPECT_LE(J(r) - J(r_opt), f.j_tol) << f.name;
  EXPECT_LE(static_cast<int>(ev.history().size()), spec.settings.max_evaluations);
  for (const auto& ph : out.phases) EXPECT_FALSE(ph.termination.empty());
}

// Local derivative-free, global (alone and with a polish), and Ceres' least-squares form.
// Ceres minimises the trapezoidal sum of squares on the 1024 Hz rows, not the quadrature: the
// two differ by ~3e-5 of J, and J is so flat at its minimum that this moves the optimum by 1 %
// in rho1 (measured 1.0-1.2 %) while J there is within 5e-5 of J(rho*). Its Gauss-Newton model
// of sqrt(|s| dt) residuals is poor where s is small, so it also takes many more evaluations.
INSTANTIATE_TEST_SUITE_P(
    Families, AnalyticOptimum,
    ::testing::Values(
        Family{"LN_BOBYQA", "name = \"LN_BOBYQA\"\nmax_evaluations = 60\nxtol_rel = 1e-7\nftol_rel = 1e-12", 2e-5},
        Family{"LN_SBPLX", "name = \"LN_SBPLX\"\nmax_evaluations = 80\nxtol_rel = 1e-7\nftol_rel = 1e-12", 2e-5},
        Family{"LN_COBYLA", "name = \"LN_COBYLA\"\nmax_evaluations = 60\nxtol_rel = 1e-7\nftol_rel = 1e-12", 2e-5},
        Family{"GN_DIRECT_L", "name = \"GN_DIRECT_L\"\nmax_evaluations = 80\nxtol_rel = 1e-7\nftol_rel = 1e-12", 1e-3, 1e-7},
        Family{"GN_CRS2_LM_polish",
               "name = \"GN_CRS2_LM\"\npolish = \"LN_BOBYQA\"\nmax_evaluations = 100\npolish_evaluations = 40\n"
               "xtol_rel = 1e-7\nftol_rel = 1e-12\nseed = 7",
               2e-5},
        Family{"GN_ISRES", "name = \"GN_ISRES\"\nmax_evaluations = 300\nseed = 3\nxtol_rel = 1e-7\nftol_rel = 1e-12", 2e-2, 3e-5},
        Family{"ceres_lm", "name = \"ceres_lm\"\nmax_evaluations = 400\nceres_iterations = 200\nxtol_rel = 1e-9\nftol_rel = 1e-12",
               2e-2, 1e-4},
        Family{"ceres_dogleg",
               "name = \"ceres_dogleg\"\nmax_evaluations = 400\nceres_iterations = 200\nxtol_rel = 1e-9\nftol_rel = 1e-12", 2e-2,
               1e-4}),
    [](const ::testing::TestParamInfo<Family>& i) { return std::string(i.param.name); });

TEST(Tuning, TheStartPointReproducesTheNormalisationExactly) {
  // A local method's first point is the start: its z maps back to the start bit for bit, so
  // its simulations are those of the normalisation and its parts are exactly 1 (the
  // simulations move by ~1e-6 under a 1-ulp change of a gain, enough to make a constraint
  // "no worse than the start" fail at the start itself).
  const Spec spec = spec_of("start", analytic("name = \"LN_BOBYQA\"\nmax_evaluations = 5"));
  Evaluator ev(spec);
  ev.measure_start();
  run_tuning(spec, ev);
  ASSERT_FALSE(ev.history().empty());
  EXPECT_EQ(ev.history()[0].x, spec.start());
  EXPECT_EQ(ev.history()[0].raw, ev.start_raw());
  EXPECT_EQ(ev.history()[0].objective, 1.4);
}

TEST(Tuning, LeastSquaresResidualsSumToTheObjective) {
  // The Ceres form: sum of squared residuals = the weighted normalised objective, by the
  // trapezoidal rule on the output rows (to O(dt^2) away from the kink where s reaches 0).
  const Spec spec = spec_of("residuals", analytic("name = \"ceres_lm\"\nmax_evaluations = 3"));
  Evaluator ev(spec);
  ev.measure_start();
  for (double z : {0.2, 0.5, 0.7}) {
    const Evaluation& e = ev.evaluate(std::vector<double>{z}, true);
    double sum = 0;
    for (double r : e.residuals) sum += r * r;
    EXPECT_NEAR(sum / e.objective - 1.0, 0.0, 3e-3) << "z = " << z << " rho1 = " << e.x[0];
  }
  // Under a Pareto point's weights the residuals carry those weights, not the file's.
  ev.weights = pareto_weights(spec, 0.8);
  const Evaluation& e = ev.evaluate(std::vector<double>{0.6}, true);
  double sum = 0;
  for (double r : e.residuals) sum += r * r;
  EXPECT_NEAR(sum / e.objective - 1.0, 0.0, 3e-3);
  EXPECT_NEAR(e.objective, 0.2 * e.raw[0] / ev.start_raw()[0] + 0.8 * kWisv * e.raw[1] / ev.start_raw()[1], 1e-12);
}

TEST(Tuning, ActiveConstraintIsMetAtTheOptimum) {
  // |s| after 0.25 s at most 0.5: s(0.25) = 0.5 needs rho1 >= rho_min > rho*, so the
  // constrained optimum is rho_min (s(0.25) decreases in rho1).
  double lo = 0.1, hi = 20.0;
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (lo + hi);
    (s_at(m, 0.25) > 0.5 ? lo : hi) = m;
  }
  const double rho_min = 0.5 * (lo + hi);
  ASSERT_GT(rho_min, 1.1 * rho_opt());
  const std::string c = "[[constraint]]\nkind = \"peak_error\"\nafter = 0.25\nmax = 0.5\n";
  for (const char* alg : {"name = \"LN_COBYLA\"\nmax_evaluations = 80\nxtol_rel = 1e-8\nftol_rel = 1e-12",
                          "name = \"GN_ISRES\"\npolish = \"LN_COBYLA\"\nmax_evaluations = 300\npolish_evaluations = 80\n"
                          "xtol_rel = 1e-8\nftol_rel = 1e-12\nseed = 5"}) {
    const Spec spec = spec_of("constrained", analytic(alg, c));
    Evaluator ev(spec);
    ev.measure_start();
    run_tuning(spec, ev);
    const Evaluation* b = ev.best();
    ASSERT_NE(b, nullptr) << alg;
    EXPECT_NEAR(b->x[0] / rho_min - 1.0, 0.0, 1e-4) << alg;
    EXPECT_LE(b->constraints.at(0), 1e-6) << alg;  // respected (normalised: (peak - 0.5) / 0.5)
    EXPECT_GT(b->objective, J(rho_opt()));         // the constraint costs something
    // Infeasible points were visited and never chosen.
    bool saw_infeasible = false;
    for (const auto& e : ev.history()) saw_infeasible = saw_infeasible || e.constraints.at(0) > 1e-3;
    EXPECT_TRUE(saw_infeasible) << alg;
  }
}

TEST(Tuning, ParameterConditionConstraint) {
  // rho1 > rho2 + 3 (a "greater" condition between scenario keys): active, since rho* < 4.
  ASSERT_LT(rho_opt(), 4.0);
  const std::string c = "[[constraint]]\nkind = \"greater\"\nlhs = \"approach.rho1\"\nrhs = \"approach.rho2\"\nmargin = 3.0\n";
  const Spec spec = spec_of("greater", analytic("name = \"LN_COBYLA\"\nmax_evaluations = 80\nxtol_rel = 1e-9", c));
  Evaluator ev(spec);
  ev.measure_start();
  run_tuning(spec, ev);
  ASSERT_NE(ev.best(), nullptr);
  EXPECT_NEAR(ev.best()->x[0], 4.0, 1e-6);
}

TEST(Tuning, ParameterConditionSeesTheTuningSet) {
  // rho1 > rho2 + 5 with tuning.set raising rho2 to 2: the condition reads the base with
  // tuning.set, so the optimum moves to rho1 = 7 (the unconstrained one is 6.06, below it;
  // with rho2 = 1 the condition would allow rho1 = 6.06).
  const std::string c = "[[constraint]]\nkind = \"greater\"\nlhs = \"approach.rho1\"\nrhs = \"approach.rho2\"\nmargin = 5.0\n";
  // (ftol off: J is flat enough near 7 that COBYLA's default ftol_rel 1e-6 stops it early.)
  std::string text = analytic("name = \"LN_COBYLA\"\nmax_evaluations = 80\nxtol_rel = 1e-9\nftol_rel = 0.0", c);
  text = std::regex_replace(text, std::regex("\"solver.t_final=4.0\""), "\"solver.t_final=4.0\", \"approach.rho2=2.0\"");
  const Spec spec = spec_of("greater_set", text);
  Evaluator ev(spec);
  ev.measure_start();
  run_tuning(spec, ev);
  ASSERT_NE(ev.best(), nullptr);
  EXPECT_NEAR(ev.best()->x[0], 7.0, 1e-6);
}

TEST(Tuning, ParetoSweepTracesTheFront) {
  // lambda_k = k / 4, k = 1..3: each point minimises (1 - l) IAE/IAE0 + l 0.4 ISV/ISV0, whose
  // optimum is known in closed form; the points move along the front (IAE up, ISV down).
  const Spec spec = spec_of("pareto", analytic("name = \"LN_BOBYQA\"\nmax_evaluations = 40\nxtol_rel = 1e-7\nftol_rel = 1e-12"));
  Evaluator ev(spec);
  ev.measure_start();
  const RunOutcome out = run_tuning(spec, ev, 3);
  ASSERT_EQ(out.phases.size(), 3u);
  double last_rho = INFINITY;
  for (int k = 1; k <= 3; ++k) {
    const PhaseResult& ph = out.phases[static_cast<std::size_t>(k - 1)];
    EXPECT_EQ(ph.phase, k + 1);
    ASSERT_EQ(ph.lambda.size(), 1u);
    const double l = ph.lambda[0];
    EXPECT_DOUBLE_EQ(l, k / 4.0);
    const double r_opt = golden([&](double r) { return (1 - l) * iae(r) / iae(1.0) + l * kWisv * isv(r) / isv(1.0); }, 0.1, 20.0);
    const Evaluation* b = ev.best_in(k + 1);
    ASSERT_NE(b, nullptr);
    EXPECT_NEAR(b->x[0] / r_opt - 1.0, 0.0, 1e-4) << "lambda " << l;
    EXPECT_LT(b->x[0], last_rho);  // more ISV weight: a gentler law
    last_rho = b->x[0];
  }
  // Through the executable: the front's plot, no best scenario, no /best.
  const std::string t = write_file("pareto.toml", spec.text);
  const std::string h5 = scratch("pareto.h5").string();
  const auto r = sh(bin() + " tune " + t + " -o " + h5 + " -q --pareto 3");
  ASSERT_EQ(r.code, 0) << r.text;
  EXPECT_TRUE(fs::exists(scratch("pareto.pareto.png")));
  EXPECT_FALSE(fs::exists(scratch("pareto.best.toml")));
  const auto py = sh(std::string(SETTLE_PYTHON3) + " -c \"import h5py; f = h5py.File('" + h5 +
                     "'); print('best' in f, list(f['phases/lambda'][:]))\"");
  EXPECT_NE(py.text.find("False [0.25, 0.5, 0.75]"), std::string::npos) << py.text;
}

std::vector<Evaluation> uninterrupted(const Spec& spec) {
  Evaluator ev(spec);
  ev.measure_start();
  run_tuning(spec, ev);
  return ev.history();
}

void expect_same_history(const std::vector<Evaluation>& a, const std::vector<Evaluation>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].z, b[i].z) << "evaluation " << i;
    EXPECT_EQ(a[i].objective, b[i].objective) << "evaluation " << i;  // bit for bit
    EXPECT_EQ(a[i].raw, b[i].raw) << "evaluation " << i;
    EXPECT_EQ(a[i].residuals, b[i].residuals) << "evaluation " << i;
    EXPECT_EQ(a[i].phase, b[i].phase) << "evaluation " << i;
    EXPECT_EQ(a[i].x, b[i].x) << "evaluation " << i;
    EXPECT_EQ(a[i].constraints, b[i].constraints) << "evaluation " << i;
    EXPECT_EQ(a[i].status, b[i].status) << "evaluation " << i;
  }
}

// Two training cases (the record's (cases, parts) arrays must read back as such).
const char* kTwoCases = "[[training]]\nname = \"s0_2\"\n[[training]]\nname = \"s0_3\"\nset = [\"approach.s0=3.0\"]\n";

TEST(Tuning, ResumeGivesTheSameHistoryAsAnUninterruptedRun) {
  // For a global method with a seed and a polish, and for Ceres: stop after k evaluations
  // (as SIGINT does), write the record, read it back, resume, and compare with a run that was
  // never stopped.
  for (const char* alg : {"name = \"GN_CRS2_LM\"\npolish = \"LN_BOBYQA\"\nmax_evaluations = 70\npolish_evaluations = 30\nseed = 11",
                          "name = \"ceres_lm\"\nmax_evaluations = 40"}) {
    const Spec spec = spec_of("resume", analytic(alg, kTwoCases));
    ASSERT_EQ(spec.training.size(), 2u);
    const auto full = uninterrupted(spec);
    ASSERT_GT(full.size(), 30u);
    Evaluator ev(spec);
    ev.measure_start();
    ev.on_evaluation = [&] {
      if (ev.history().size() == 25) settle::solver::request_stop(SIGINT);
    };
    const RunOutcome out = run_tuning(spec, ev);
    settle::solver::clear_stop_request();
    ASSERT_TRUE(out.stopped);
    // The batch that was running when the stop came is kept when it completed (Ceres
    // evaluates its Jacobian's points together).
    const std::size_t cut = ev.history().size();
    EXPECT_GE(cut, 25u);
    ASSERT_LT(cut, full.size());
    const fs::path rec = scratch("resume.h5");
    write_record(rec.string(), spec, ev, out, "interrupted", {});
    const Record r = read_record(rec.string());
    EXPECT_EQ(r.status, "interrupted");
    EXPECT_EQ(r.tuning_text, spec.text);
    ASSERT_EQ(r.evaluations.size(), cut);
    Evaluator resumed(spec, r.evaluations);
    resumed.measure_start();
    EXPECT_EQ(resumed.start_raw(), r.start_raw);
    const RunOutcome done = run_tuning(spec, resumed);
    EXPECT_FALSE(done.stopped);
    EXPECT_EQ(resumed.replayed(), cut);
    expect_same_history(full, resumed.history());
    // The same best point and the same termination as the run never stopped.
    Evaluator again(spec);
    again.measure_start();
    const RunOutcome ref = run_tuning(spec, again);
    ASSERT_NE(resumed.best(), nullptr);
    EXPECT_EQ(resumed.best() - resumed.history().data(), again.best() - again.history().data());
    ASSERT_EQ(done.phases.size(), ref.phases.size());
    for (std::size_t k = 0; k < ref.phases.size(); ++k) EXPECT_EQ(done.phases[k].termination, ref.phases[k].termination);
  }
}

TEST(Tuning, ResumeRefusesAHistoryThatDiverges) {
  const Spec spec = spec_of("diverge", analytic("name = \"LN_BOBYQA\"\nmax_evaluations = 20"));
  auto h = uninterrupted(spec);
  h[3].z[0] += 1e-9;  // the record says the optimiser went elsewhere
  Evaluator ev(spec, h);
  ev.measure_start();
  EXPECT_THROW(run_tuning(spec, ev), std::runtime_error);
}

TEST(Tuning, FailedSimulationIsRecordedAndPenalised) {
  // In rk4 mode with a 20 ms step the law is unstable for rho1 > 139 (|R(-rho1 h)| > 1 for
  // rho1 h > 2.785): the run overflows and fails. GN_DIRECT_L samples the whole box
  // [0.1, 10000] (log), so some evaluations fail; they carry the penalty and the run goes on.
  std::string text = analytic("name = \"GN_DIRECT_L\"\npolish = \"LN_BOBYQA\"\nmax_evaluations = 80\npolish_evaluations = 30\n"
                              "xtol_rel = 1e-7\nftol_rel = 1e-12");
  text = std::regex_replace(text, std::regex("upper = 20.0"), "upper = 10000.0");
  text = std::regex_replace(text, std::regex("\"solver.atol=1e-12\"\\]"),
                            "\"solver.atol=1e-12\", \"solver.mode=\\\"rk4\\\"\", \"solver.step=0.02\"]");
  const Spec spec = spec_of("failing", text);
  Evaluator ev(spec);
  ev.measure_start();
  const RunOutcome out = run_tuning(spec, ev);
  EXPECT_FALSE(out.stopped);
  int failed = 0;
  for (const auto& e : ev.history())
    if (e.status == EvalStatus::Failed) {
      ++failed;
      EXPECT_EQ(e.objective, spec.penalty);
      EXPECT_GT(e.x[0], 139.0);  // only where rk4 is unstable
      EXPECT_NE(e.message.find("non-finite"), std::string::npos) << e.message;
    }
  EXPECT_GT(failed, 0);
  ASSERT_NE(ev.best(), nullptr);
  EXPECT_EQ(ev.best()->status, EvalStatus::Ok);
  // The best is the lowest successful evaluation, below the start (rk4 at 20 ms steps is not
  // the exact law, so its optimum is not rho*).
  for (const auto& e : ev.history())
    if (e.status == EvalStatus::Ok) {
      EXPECT_LE(ev.best()->objective, e.objective);
    }
  EXPECT_LT(ev.best()->objective, 1.4);
  // And the record keeps them.
  const fs::path rec = scratch("failing.h5");
  write_record(rec.string(), spec, ev, out, "complete", {});
  const Record r = read_record(rec.string());
  int failed_in_record = 0;
  for (const auto& e : r.evaluations) failed_in_record += e.status == EvalStatus::Failed;
  EXPECT_EQ(failed_in_record, failed);
}

TEST(Tuning, SuspectEvaluationsAreRecordedButNeverTheBest) {
  // ANFTSMC from a start on the reference, tuned in k0-hat(0): from about 3 its switching
  // torque alone saturates joint 1 and both switches slide through the limit, where the run
  // is suspect (sliding_coupled, issue 12). Those evaluations are recorded with their
  // objective and status 2, and the best is a trusted one.
  const std::string text = std::string("[tuning]\nname = \"suspect\"\nbase = \"") + SETTLE_SOURCE_DIR +
                           "/data/scenarios/paper_case1.toml\"\n"
                           "set = [\"controller.kind=\\\"anftsmc\\\"\", \"plant.q0=[0.2, 2.0]\", \"solver.t_final=1.0\", \"solver.output_rate=100.0\"]\n"
                           "[[param]]\nkey = \"controller.anftsmc.k0\"\ncomponent = 1\nlower = 0.5\nupper = 5.0\nstart = 1.0\n"
                           "[objective]\niae = 1.0\n[algorithm]\nname = \"GN_DIRECT_L\"\nmax_evaluations = 9\n";
  const Spec spec = spec_of("suspect", text);
  Evaluator ev(spec);
  ev.measure_start();
  const RunOutcome out = run_tuning(spec, ev);
  int suspect = 0;
  for (const auto& e : ev.history()) {
    if (e.status != EvalStatus::Suspect) continue;
    ++suspect;
    EXPECT_GE(e.x[0], 2.5);
    EXPECT_NE(e.message.find("sliding_coupled"), std::string::npos) << e.message;
    EXPECT_NE(e.objective, spec.penalty);  // a real objective, not the failure penalty
  }
  EXPECT_GT(suspect, 0);
  ASSERT_NE(ev.best(), nullptr);
  EXPECT_EQ(ev.best()->status, EvalStatus::Ok);
  const fs::path rec = scratch("suspect.h5");
  write_record(rec.string(), spec, ev, out, "complete", {});
  int in_record = 0;
  for (const auto& e : read_record(rec.string()).evaluations) in_record += e.status == EvalStatus::Suspect;
  EXPECT_EQ(in_record, suspect);
}

// --- through the executable --------------------------------------------------------------

TEST(TuneCli, WritesRecordBestScenarioSummaryAndPlot) {
  const std::string t = write_file("cli.toml", analytic("name = \"LN_BOBYQA\"\nmax_evaluations = 40\nxtol_rel = 1e-7"));
  const fs::path h5 = scratch("cli.h5");
  const auto r = sh(bin() + " tune " + t + " -o " + h5.string() + " -q");
  ASSERT_EQ(r.code, 0) << r.text;
  for (const char* suffix : {".h5", ".best.toml", ".summary.md", ".convergence.png", ".convergence.svg"})
    EXPECT_TRUE(fs::exists(scratch(std::string("cli") + suffix))) << suffix << "\n" << r.text;
  // best.toml runs, and gives the recorded best objective's IAE.
  const auto sim = sh(bin() + " simulate " + scratch("cli.best.toml").string());
  ASSERT_EQ(sim.code, 0) << sim.text;
  const Record rec = read_record(h5.string());
  EXPECT_EQ(rec.status, "complete");
  const Evaluation* best = nullptr;
  for (const auto& e : rec.evaluations)
    if (!best || e.objective < best->objective) best = &e;
  ASSERT_NE(best, nullptr);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(sim.text, m, std::regex("integral of \\|s\\|  ([0-9.e+-]+)"))) << sim.text;
  EXPECT_NEAR(std::stod(m[1]), best->raw.at(0), 1e-7 * best->raw.at(0));
  // h5py reads it (the layout of docs/tuning.md).
  const auto py = sh(std::string(SETTLE_PYTHON3) + " -c \"import h5py; f = h5py.File('" + h5.string() +
                     "'); print(f.attrs['format'].decode(), f['evaluations/x'].shape, f['best'].attrs['index'])\"");
  EXPECT_EQ(py.code, 0) << py.text;
  EXPECT_NE(py.text.find("settle-tune"), std::string::npos) << py.text;
}

TEST(TuneCli, InterruptedRunResumesToTheSameResult) {
  // A slower problem (tight tolerances, 10 s): SIGINT mid-run leaves a complete record marked
  // interrupted (exit 130); --resume finishes it with the uninterrupted run's best point.
  std::string text = analytic("name = \"LN_SBPLX\"\nmax_evaluations = 120\nthreads = 1", kTwoCases);
  text = std::regex_replace(text, std::regex("\"solver.rtol=1e-10\", \"solver.atol=1e-12\""),
                            "\"solver.rtol=1e-12\", \"solver.atol=1e-14\"");
  text = std::regex_replace(text, std::regex("\"solver.t_final=4.0\""), "\"solver.t_final=40.0\"");
  const std::string t = write_file("int.toml", text);
  const std::string full = scratch("full.h5").string(), part = scratch("part.h5").string();
  ASSERT_EQ(sh(bin() + " tune " + t + " -o " + full + " -q --no-figures").code, 0);
  const Record ref = read_record(full);
  int code = -1;
  for (int ms : {300, 150, 600, 1200, 2400}) {  // an interrupt that lands mid-run (slower under ASan)
    fs::remove(part);
    code = settle_test::run_interrupted({"tune", t, "-o", part, "-q", "--no-figures"}, ms);
    if (code == 130 && fs::exists(part)) break;
  }
  ASSERT_EQ(code, 130);
  const Record cut = read_record(part);
  EXPECT_EQ(cut.status, "interrupted");
  ASSERT_LT(cut.evaluations.size(), ref.evaluations.size());
  const auto r = sh(bin() + " tune " + t + " --resume " + part + " -q --no-figures");
  ASSERT_EQ(r.code, 0) << r.text;
  const Record done = read_record(part);
  EXPECT_EQ(done.status, "complete");
  expect_same_history(ref.evaluations, done.evaluations);
  // The same best point and termination reason in both files.
  auto tail = [&](const std::string& f) {
    return sh(std::string(SETTLE_PYTHON3) + " -c \"import h5py; f = h5py.File('" + f +
              "'); print(f['best'].attrs['index'], list(f['phases/termination'].asstr()[:]))\"").text;
  };
  EXPECT_EQ(tail(full), tail(part));
  EXPECT_NE(tail(full).find("NLOPT_"), std::string::npos) << tail(full);
}

TEST(TuneCli, BadTuningFilesAreOneLineErrors) {
  struct Bad {
    const char* what;
    std::string text;
    const char* expect;
  };
  const std::string ok = analytic("name = \"LN_BOBYQA\"");
  const std::vector<Bad> cases = {
      {"unknown key", std::regex_replace(ok, std::regex("scale = \"log\""), "scale = \"log\"\nlowr = 1.0"), "param.lowr: unknown key (did you mean param.lower?)"},
      {"bad key", std::regex_replace(ok, std::regex("approach.rho1"), "approach.rho9"), "is not a key of the base scenario"},
      {"bounds", std::regex_replace(ok, std::regex("upper = 20.0"), "upper = 0.05"), "param.upper: expected > param.lower"},
      {"start outside", std::regex_replace(ok, std::regex("start = 1.0"), "start = 50.0"), "outside [0.1, 20]"},
      {"algorithm", std::regex_replace(ok, std::regex("LN_BOBYQA"), "LN_NEWUOA"), "algorithm.name: expected one of"},
      {"constraint with BOBYQA", analytic("name = \"LN_BOBYQA\"", "[[constraint]]\nkind = \"peak_error\"\nafter = 1.0\nmax = 0.1\n"), "takes bounds only"},
      {"no weights", std::regex_replace(ok, std::regex("iae = 1.0\nisv = 0.4"), "iae = 0.0\nisv = 0.0"), "every weight is 0"},
      {"syntax", "[tuning\nbase = 1", "TOML syntax error"},
      {"missing base", "[tuning]\nname = \"x\"\n", "tuning.base: missing (required)"},
      {"log scale", std::regex_replace(ok, std::regex("lower = 0.1"), "lower = -1.0"), "param.lower: expected > 0 with scale = \"log\""},
      {"a bound the scenario refuses",
       std::regex_replace(ok, std::regex("key = \"approach.rho1\"\nlower = 0.1\nupper = 20.0\nscale = \"log\"\nstart = 1.0"),
                          "key = \"approach.rho2\"\nlower = 0.0\nupper = 2.0"),
       "bad.toml:13: param.lower: case \"base\" is refused at approach.rho2 = 0: "},
      {"two settling constraints",
       analytic("name = \"LN_COBYLA\"", "[[constraint]]\nkind = \"settling_time\"\nband = 0.1\nmax = 2.0\n"
                                        "[[constraint]]\nkind = \"settling_time\"\nband = 0.01\nmax = 3.0\n"),
       "constraint.kind: one settling_time constraint at most"},
      {"ceres without output rows", std::regex_replace(analytic("name = \"ceres_lm\""), std::regex("solver.output_rate=1024.0"), "solver.output_rate=0.0"),
       "algorithm.name: Ceres' residuals are taken on the uniform output rows"},
      {"vector length", std::regex_replace(ok, std::regex("isv = 0.4"), "isv = [0.4, 1.0]"), "expected a weight or an array of 1"},
      {"gate", analytic("name = \"LN_BOBYQA\"", "[[constraint]]\nkind = \"verify\"\ncheck = \"reaching.theorem\"\n"),
       "constraint.check: \"reaching.theorem\" is not a verify check (did you mean reaching.theorem1?)"},
      {"part constraint", analytic("name = \"LN_COBYLA\"", "[[constraint]]\nkind = \"part\"\npart = \"itae\"\nmax = 1.0\n"),
       "constraint.part: expected a part of the objective: \"iae\", \"isv\" (got \"itae\")"},
  };
  for (const auto& c : cases) {
    ASSERT_NE(c.text, ok) << c.what << ": the substitution did not apply";
    const std::string t = write_file("bad.toml", c.text);
    const fs::path h5 = scratch("bad.h5");
    fs::remove(h5);
    const auto r = sh(bin() + " tune " + t + " -o " + h5.string() + " -q --no-figures");
    EXPECT_EQ(r.code, 2) << c.what << ": " << r.text;
    EXPECT_NE(r.text.find(c.expect), std::string::npos) << c.what << ": " << r.text;
    EXPECT_EQ(std::count(r.text.begin(), r.text.end(), '\n'), 1) << c.what << ": " << r.text;
    EXPECT_FALSE(fs::exists(h5)) << c.what;
  }
}

TEST(Tuning, CheckIdsAreTheReportsChecks) {
  // The gates' check names (validated when the tuning file loads) are the verifier's ids.
  settle::verify::Input in;
  in.path = settle_test::scen("approach_fig3");
  in.scenario = settle::data::load_scenario(in.path);
  const auto rep = settle::verify::verify(in, settle::verify::Tolerances());
  std::vector<std::string> ids;
  for (const auto& c : rep.checks) ids.push_back(c.id);
  EXPECT_EQ(ids, settle::verify::check_ids());
}

TEST(Tuning, VerifyGatesChooseTheFirstCandidateThatPasses) {
  const std::string alg = "name = \"LN_BOBYQA\"\nmax_evaluations = 30";
  // A gate every candidate passes (the exact reaching time holds for any rho1): the best.
  {
    const Spec spec = spec_of("gate_pass", analytic(alg, "[[constraint]]\nkind = \"verify\"\ncheck = \"approach.theorem2\"\n"));
    ASSERT_EQ(spec.gates.size(), 1u);
    EXPECT_TRUE(spec.constraints.empty());  // a gate is not an optimiser constraint
    Evaluator ev(spec);
    ev.measure_start();
    run_tuning(spec, ev);
    std::vector<GateTrial> trials;
    const Evaluation* b = select_best(spec, ev, &trials);
    ASSERT_EQ(trials.size(), 1u);
    EXPECT_TRUE(trials[0].passed);
    EXPECT_EQ(trials[0].statuses.at(0), "pass");
    EXPECT_EQ(b, ev.best());
  }
  // A gate no candidate passes (settling is n/a on the approach-law system): none is chosen,
  // after the stated number of distinct candidates; through the executable, exit 1, a record
  // with /gates and no /best, and no best scenario.
  const std::string text = analytic(alg, "[[constraint]]\nkind = \"verify\"\ncheck = \"tracking.settling\"\ncandidates = 2\n");
  const Spec spec = spec_of("gate_fail", text);
  Evaluator ev(spec);
  ev.measure_start();
  run_tuning(spec, ev);
  std::vector<GateTrial> trials;
  EXPECT_EQ(select_best(spec, ev, &trials), nullptr);
  ASSERT_EQ(trials.size(), 2u);
  EXPECT_NE(ev.history()[trials[0].index].x, ev.history()[trials[1].index].x);
  EXPECT_LE(trials[0].objective, trials[1].objective);
  EXPECT_EQ(trials[0].statuses.at(0), "n/a");
  const std::string t = write_file("gate_fail.toml", text);
  const std::string h5 = scratch("gate_fail.h5").string();
  const auto r = sh(bin() + " tune " + t + " -o " + h5 + " -q --no-figures");
  EXPECT_EQ(r.code, 1) << r.text;
  EXPECT_NE(r.text.find("no evaluation met every constraint and gate (2 candidates verified)"), std::string::npos) << r.text;
  EXPECT_FALSE(fs::exists(scratch("gate_fail.best.toml")));
  const auto py = sh(std::string(SETTLE_PYTHON3) + " -c \"import h5py; f = h5py.File('" + h5 +
                     "'); print('best' in f, list(f['gates/passed'][:]), f['gates/status'].asstr()[0])\"");
  EXPECT_NE(py.text.find("False [0, 0] tracking.settling=n/a"), std::string::npos) << py.text;
}

TEST(ShippedTuningFiles, LoadAndTheFairRecipeIsFair) {
  // Every shipped tuning file loads (every case at the start and at every bound), and the
  // fair-comparison recipe tunes every controller on the same terms.
  const fs::path dir = fs::path(SETTLE_SOURCE_DIR) / "data" / "tuning";
  for (const char* f : {"case1_cffop.toml", "case2_aso.toml"}) EXPECT_NO_THROW(load_spec((dir / f).string())) << f;
  std::vector<Spec> fair;
  for (const auto& e : fs::directory_iterator(dir / "fair")) fair.push_back(load_spec(e.path().string()));
  ASSERT_EQ(fair.size(), 5u);
  std::set<std::string> kinds;
  for (const Spec& s : fair) {
    kinds.insert(s.base.controller.name());
    EXPECT_EQ(s.base_path, fair[0].base_path);
    auto same_cases = [](const std::vector<Case>& a, const std::vector<Case>& b) {
      if (a.size() != b.size()) return false;
      for (std::size_t i = 0; i < a.size(); ++i)
        if (a[i].name != b[i].name || a[i].overrides != b[i].overrides) return false;
      return true;
    };
    EXPECT_TRUE(same_cases(s.training, fair[0].training)) << s.name;
    EXPECT_TRUE(same_cases(s.validation, fair[0].validation)) << s.name;
    ASSERT_EQ(s.parts.size(), fair[0].parts.size()) << s.name;
    for (std::size_t p = 0; p < s.parts.size(); ++p) {
      EXPECT_EQ(s.parts[p].name(), fair[0].parts[p].name()) << s.name;
      EXPECT_EQ(s.parts[p].weight, fair[0].parts[p].weight) << s.name;
    }
    EXPECT_EQ(s.isv_of, fair[0].isv_of);
    EXPECT_EQ(s.settings.algorithm, fair[0].settings.algorithm) << s.name;
    EXPECT_EQ(s.settings.max_evaluations, fair[0].settings.max_evaluations) << s.name;
    EXPECT_EQ(s.settings.xtol_rel, fair[0].settings.xtol_rel) << s.name;
    EXPECT_EQ(s.settings.ftol_rel, fair[0].settings.ftol_rel) << s.name;
    EXPECT_EQ(s.settings.initial_step, fair[0].settings.initial_step) << s.name;
    EXPECT_GE(s.validation.size(), 2u);
  }
  EXPECT_EQ(kinds.size(), 5u);  // the three CFFOP variants and both baselines
}

TEST(TuneCli, ResumeAndReproduceRefuseForeignFiles) {
  const std::string t = write_file("foreign.toml", analytic("name = \"LN_BOBYQA\"\nmax_evaluations = 5"));
  const std::string other = write_file("other.toml", analytic("name = \"LN_BOBYQA\"\nmax_evaluations = 6"));
  const std::string h5 = scratch("foreign.h5").string();
  ASSERT_EQ(sh(bin() + " tune " + other + " -o " + h5 + " -q --no-figures").code, 0);
  const std::string before = slurp(h5);
  // A record of another tuning file.
  auto r = sh(bin() + " tune " + t + " --resume " + h5 + " -q --no-figures");
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_NE(r.text.find("written by another tuning file"), std::string::npos) << r.text;
  EXPECT_EQ(slurp(h5), before);  // untouched
  // A settle run file is not a tuning record.
  const std::string run = scratch("run.h5").string();
  ASSERT_EQ(sh(bin() + " simulate " + settle_test::scen("approach_fig3") + " -o " + run).code, 0);
  r = sh(bin() + " tune " + t + " --resume " + run + " -q --no-figures");
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_NE(r.text.find("not a settle tuning record (format is 'settle-run', expected 'settle-tune')"), std::string::npos) << r.text;
  // Every HDF5 input the fuzzer found is refused by both readers through the real executable
  // (under the sanitizer build: without a memory error), and is left as it was.
  std::size_t found = 0;
  for (const auto& e : fs::directory_iterator(fs::path(SETTLE_SOURCE_DIR) / "tests" / "hdf5_regressions")) {
    if (e.path().extension() != ".h5") continue;
    ++found;
    const std::string copy = scratch("finding.h5").string();
    fs::copy_file(e.path(), copy, fs::copy_options::overwrite_existing);
    const std::string bytes = slurp(copy);
    r = sh(bin() + " tune " + t + " --resume " + copy + " -q --no-figures");
    EXPECT_EQ(r.code, 2) << e.path() << ": " << r.text;
    EXPECT_TRUE(std::regex_search(r.text, std::regex("settle: --resume " + copy + ": (not a|damaged) settle tuning record \\(")))
        << e.path() << ": " << r.text;
    r = sh(bin() + " verify " + copy + " --report-dir " + scratch("finding_report").string());
    EXPECT_EQ(r.code, 2) << e.path() << ": " << r.text;
    EXPECT_NE(r.text.find(copy + ": "), std::string::npos) << e.path() << ": " << r.text;
    EXPECT_EQ(slurp(copy), bytes) << e.path();
    EXPECT_FALSE(fs::exists(scratch("finding_report"))) << e.path();
  }
  EXPECT_GE(found, 2u);
  // A damaged tuning record: its parameter names rewritten as variable-length strings (what
  // h5py writes for a list of str), which the record reader refuses unread.
  const std::string damaged = scratch("damaged.h5").string();
  fs::copy_file(h5, damaged, fs::copy_options::overwrite_existing);
  ASSERT_EQ(sh(std::string(SETTLE_PYTHON3) + " -c \"import h5py; f = h5py.File('" + damaged +
               "', 'r+'); n = [x.decode() for x in f['params/name'][:]]; del f['params/name']; f['params/name'] = n\"")
                .code,
            0);
  r = sh(bin() + " tune " + other + " --resume " + damaged + " -q --no-figures");
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_NE(r.text.find("settle: --resume " + damaged + ": damaged settle tuning record (/params/name is a "
                        "variable-length string"), std::string::npos) << r.text;
  // reproduce --fair with a file that is not a ranking, before any run.
  r = sh(bin() + " reproduce --fair " + t + " --out " + scratch("rep").string() + " -q");
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_NE(r.text.find("--fair"), std::string::npos) << r.text;
  EXPECT_FALSE(fs::exists(scratch("rep")));
}

TEST(TuneCli, ReproduceIncludesTheFairRankingWhenAsked) {
  const std::string csv = write_file("ranking.csv",
                                     "rank,controller,J_best,J_start,iae_best,iae_start,isv_best,isv_start,evaluations\n"
                                     "1,fair_cffop_fnitsmc,1.61,2.0,0.8,1.0,0.81,1.0,60\n"
                                     "2,fair_anftsmc,1.93,2.4,1.1,1.3,0.83,1.1,70\n");
  const fs::path out = scratch("rep_fair");
  fs::remove_all(out);
  const auto r = sh(bin() + " reproduce --quick --no-figures -q --fair " + csv + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.text;
  const std::string html = slurp(out / "index.html");
  EXPECT_NE(html.find("Fair comparison"), std::string::npos);
  EXPECT_NE(html.find("fair_anftsmc"), std::string::npos);
  EXPECT_NE(slurp(out / "tables" / "fair_comparison.md").find("| 2 | fair_anftsmc | 1.93 |"), std::string::npos)
      << slurp(out / "tables" / "fair_comparison.md");
}

TEST(TuneCli, FairCompareRanksOnTheHeldOutCasesAgainstOneReference) {
  // Two "controllers" of the approach-law system (the exponential law, and the fast power
  // law) tuned on the same terms, ranked by tools/fair_compare.py.
  const std::string validation = "[[validation]]\nname = \"s0_small\"\nset = [\"approach.s0=1.5\"]\n"
                                 "[[validation]]\nname = \"s0_large\"\nset = [\"approach.s0=3.0\"]\n";
  const std::string alg = "name = \"LN_BOBYQA\"\nmax_evaluations = 30";
  const std::string a = write_file("fair_a.toml", analytic(alg, validation));
  std::string tb = analytic(alg, validation);
  const std::string law = "approach.law=\\\"exponential\\\"";  // as the file writes it: "approach.law=\"exponential\""
  ASSERT_NE(tb.find(law), std::string::npos);
  tb.replace(tb.find(law), law.size(), "approach.law=\\\"fast_power\\\"");
  tb = std::regex_replace(tb, std::regex("name = \"analytic\""), "name = \"analytic_fast_power\"");

  const std::string b = write_file("fair_b.toml", tb);
  const std::string ha = scratch("fair_a.h5").string(), hb = scratch("fair_b.h5").string();
  ASSERT_EQ(sh(bin() + " tune " + a + " -o " + ha + " -q --no-figures").code, 0);
  ASSERT_EQ(sh(bin() + " tune " + b + " -o " + hb + " -q --no-figures").code, 0);
  const fs::path out = scratch("fair_out");
  fs::create_directories(out);
  const std::string script = std::string(SETTLE_SOURCE_DIR) + "/tools/fair_compare.py";
  const auto r = sh(std::string(SETTLE_PYTHON3) + " " + script + " " + out.string() + " " + ha + " " + hb);
  ASSERT_EQ(r.code, 0) << r.text;
  const std::string md = slurp(out / "ranking.md");
  EXPECT_NE(md.find("| 1 | "), std::string::npos) << md;
  EXPECT_NE(md.find("analytic_fast_power"), std::string::npos) << md;
  // The two laws differ, and each tuned one beats its own start on the reference's scale.
  std::istringstream csv(slurp(out / "ranking.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("rank,controller,J_best,J_start,", 0), 0u) << line;
  std::vector<double> j_best;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    ASSERT_GE(f.size(), 4u) << line;
    EXPECT_LT(std::stod(f[2]), std::stod(f[3])) << line;
    j_best.push_back(std::stod(f[2]));
  }
  ASSERT_EQ(j_best.size(), 2u);
  EXPECT_LT(j_best[0], j_best[1]);  // ranked
  EXPECT_GT(j_best[1] - j_best[0], 1e-3);  // the laws differ
  // The reference at its start is exactly 1 per part.
  EXPECT_NE(md.find("| 1.0000 |"), std::string::npos) << md;
  EXPECT_TRUE(fs::exists(out / "ranking.csv"));
  // A record of another recipe (other weights) is refused.
  std::string tc = std::regex_replace(analytic(alg, validation), std::regex("isv = 0.4"), "isv = 0.5");
  const std::string c = write_file("fair_c.toml", tc);
  const std::string hc = scratch("fair_c.h5").string();
  ASSERT_EQ(sh(bin() + " tune " + c + " -o " + hc + " -q --no-figures").code, 0);
  const auto bad = sh(std::string(SETTLE_PYTHON3) + " " + script + " " + out.string() + " " + ha + " " + hc);
  EXPECT_EQ(bad.code, 1) << bad.text;
  EXPECT_NE(bad.text.find("not the same recipe"), std::string::npos) << bad.text;
}

}  // namespace

namespace {
thread_local double g_fake_seconds = 0;
double slow_clock() { return g_fake_seconds += 1.0; }  // every reading one second after the last
}  // namespace

// algorithm.max_wall is a safety net: under an injected slow clock it stops the search, which
// is then unfinished (wall_stopped, no result), and a resume finishes it with the history of a
// search that no clock stopped, bit for bit.
TEST(Tuning, AWallStoppedSearchIsUnfinishedAndResumesToTheSameResult) {
  const std::string alg = "name = \"LN_BOBYQA\"\nmax_evaluations = 30\nthreads = 1";
  const Spec free = spec_of("wall_free", analytic(alg, kTwoCases));
  const auto full = uninterrupted(free);
  ASSERT_GT(full.size(), 5u);
  const Spec limited = spec_of("wall_limited", analytic(alg + "\nmax_wall = 10.0", kTwoCases));
  settle::solver::set_wall_clock(slow_clock);
  Evaluator ev(limited);
  ev.measure_start();
  const RunOutcome out = run_tuning(limited, ev);
  settle::solver::set_wall_clock(nullptr);
  ASSERT_TRUE(out.stopped);
  EXPECT_TRUE(out.wall_stopped) << out.stop_reason;
  ASSERT_LT(ev.history().size(), full.size());
  ASSERT_GT(ev.history().size(), 0u);
  // The resume runs without the slow clock: max_wall counts this process's evaluations only.
  Evaluator resumed(limited, ev.history());
  resumed.measure_start();
  const RunOutcome done = run_tuning(limited, resumed);
  EXPECT_FALSE(done.stopped) << done.stop_reason;
  expect_same_history(full, resumed.history());
}
