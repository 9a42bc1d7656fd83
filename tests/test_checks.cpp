// The verify checks one at a time (verify/checks.hpp), without verify()'s reruns, and their
// one catalog against the report schema, docs/verify.md and the tolerance table.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "data/run.hpp"
#include "data/scenario.hpp"
#include "models/functions.hpp"
#include "verify/checks.hpp"

namespace {

using namespace settle;
using verify::Status;

std::string slurp(const std::string& rel) {
  std::ifstream in(std::string(SETTLE_SOURCE_DIR) + "/" + rel);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
std::string scen(const char* n) { return std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/" + n + ".toml"; }

TEST(CheckCatalog, IsTheOneListOfTheReportsTheSchemaAndTheDocs) {
  const auto& cat = verify::check_catalog();
  ASSERT_EQ(cat.size(), verify::check_ids().size());
  std::vector<std::string> ids;
  for (const auto& c : cat) ids.push_back(c.id);
  EXPECT_EQ(ids, verify::check_ids());
  const auto schema = nlohmann::json::parse(slurp("verify/report.schema.json"));
  const auto listed = schema["properties"]["checks"]["items"]["properties"]["id"]["enum"].get<std::vector<std::string>>();
  EXPECT_EQ(listed, ids);
  const std::string docs = slurp("docs/verify.md");
  std::set<std::string> tol_keys;
  for (const auto& t : verify::tolerance_schema()) tol_keys.insert(t.key);
  std::set<std::string> used;
  for (const auto& c : cat) {
    EXPECT_NE(docs.find("| `" + c.id + "` |"), std::string::npos) << c.id << " has no row in docs/verify.md";
    for (const auto& k : c.tolerances) {
      EXPECT_TRUE(tol_keys.count(k)) << c.id << " reads unknown tolerance " << k;
      used.insert(k);
    }
  }
  for (const auto& k : tol_keys) {
    EXPECT_TRUE(used.count(k)) << "tolerance " << k << " belongs to no check";
    EXPECT_NE(docs.find("| `" + k + "` |"), std::string::npos) << k << " has no row in docs/verify.md";
  }
}

TEST(CheckParams, AloneOnAScenarioAndWithItsOwnTolerance) {
  verify::Tolerances tol;
  const auto sc = data::load_scenario(scen("paper_case1"));
  EXPECT_EQ(verify::check_params(verify::Setup(sc, tol)).status, Status::Pass);
  // σ1 = 0.4 breaks σ1 = σ2/(2 − σ2) = 1/3 (relative difference 0.2).
  const auto off = data::load_scenario(scen("paper_case1"), {"controller.sigma1=0.4"});
  const auto bad = verify::check_params(verify::Setup(off, tol));
  EXPECT_EQ(bad.status, Status::Fail);
  EXPECT_NE(bad.evidence.find("σ1 = σ2/(2 − σ2)"), std::string::npos) << bad.evidence;
  verify::Tolerances loose;
  loose.set("params.identity_rel=0.25");
  EXPECT_EQ(verify::check_params(verify::Setup(off, loose)).status, Status::Pass);
  // ANFTSMC has no FNITSM surface: the paper's conditions do not apply to it.
  const auto an = data::load_scenario(scen("paper_case1"), {"controller.kind=\"anftsmc\""});
  EXPECT_EQ(verify::check_params(verify::Setup(an, tol)).status, Status::NA);
}

TEST(CheckSwitching, AnalyticJumpsAreTheFunctionsOwn) {
  // Ξ as printed jumps at |s| = ε4: the check's jump is |outer − inner| of
  // the model's own branches, and the continuous form has none.
  verify::Tolerances tol;
  for (const char* form : {"paper", "continuous"}) {
    const auto sc = data::load_scenario(scen("paper_case1"), {std::string("controller.xi_form=\"") + form + "\"", "solver.t_final=0.05"});
    const auto run = data::simulate(sc);
    const auto c = verify::check_switching(verify::Setup(sc, tol), verify::make_view(run));
    double xi_jump = 0;
    for (const auto& j : c.details["analytic_jumps"])
      if (j["function"] == "Ξ(s)") {
        EXPECT_DOUBLE_EQ(j["jump"].get<double>(), std::abs(j["outer"].get<double>() - j["inner"].get<double>()));
        xi_jump = std::max(xi_jump, j["jump"].get<double>());
      }
    const double eps = 0.1, beta = 1.0 / 3.0, alpha = 2.5;
    const double printed = std::abs(models::xi(eps, alpha, beta, eps, true, models::XiForm::Paper) -
                                    models::xi(eps, alpha, beta, eps, false, models::XiForm::Paper));
    if (std::string(form) == "paper") {
      EXPECT_GT(printed, 0.1);
      EXPECT_DOUBLE_EQ(xi_jump, printed);
      EXPECT_EQ(c.status, Status::Fail);
    } else {
      EXPECT_LT(xi_jump, 1e-15);
    }
  }
}

TEST(CheckLyapunov, DecidesOnEtaAndItsTolerance) {
  verify::Tolerances tol;
  const auto sc = data::load_scenario(scen("paper_case2_aso"));
  const verify::Setup S(sc, tol);
  verify::View none;
  verify::Eta holds;
  holds.eta = -1e-3, holds.rows = 100;
  EXPECT_EQ(verify::check_lyapunov(S, none, holds).status, Status::Pass);
  verify::Eta broken = holds;
  broken.eta = 1e-6, broken.violated = 7, broken.t = 0.5;
  const auto f = verify::check_lyapunov(S, none, broken);
  EXPECT_EQ(f.status, Status::Fail);
  EXPECT_EQ(f.details["rows_violated"].get<int>(), 7);
  verify::Tolerances loose;
  loose.set("lyapunov.eta=1e-5");
  EXPECT_EQ(verify::check_lyapunov(verify::Setup(sc, loose), none, broken).status, Status::Pass);
  // Without the ASO there is no Theorem 1 to check.
  const auto c1 = data::load_scenario(scen("paper_case1"));
  EXPECT_EQ(verify::check_lyapunov(verify::Setup(c1, tol), none, holds).status, Status::NA);
}

}  // namespace

namespace {
// The gap check on a real continuous run against an rk4 run that is the same run with one
// metric changed: only that metric can make the check fail.
verify::CheckResult gap_with(double itae2, double changed, double floor) {
  const data::Scenario sc = data::load_scenario(scen("paper_case1"), {"solver.t_final=0.5"});
  data::RunResult run = data::simulate(sc);
  run.metrics.itae.at(1) = itae2;
  verify::Tolerances tol;
  tol.set(fmt::format("gap.floor={:g}", floor));
  const verify::Setup S(sc, tol);
  const verify::View v = verify::make_view(run);
  verify::Sim rk4{"rk4 at the paper's step", run};
  rk4.run.metrics.itae.at(1) = itae2 * (1 + changed);
  return verify::check_gap(S, v, sc, &rk4, nullptr, nullptr, nullptr);
}
}  // namespace

// A metric that is tiny beside the other joint's (ITAE[2] = 1.9e-6 against ITAE[1] of about
// 0.02) is judged on the metric's scale (gap.floor of its largest joint's value), not by a
// relative difference that a negligible change makes large; the evidence says so.
TEST(Checks, TheFixedStepGapJudgesATinyMetricOnItsScale) {
  const auto tiny = gap_with(1.9e-6, 0.1, 0.01);
  EXPECT_EQ(tiny.status, Status::Pass) << tiny.evidence;
  EXPECT_NE(tiny.evidence.find("0.01 of its largest joint's"), std::string::npos) << tiny.evidence;
  // Without the floor the same 10 % of 1.9e-6 fails: the floor is what decides.
  EXPECT_EQ(gap_with(1.9e-6, 0.1, 0.0).status, Status::Fail);
  // A metric of its joints' own scale is still judged relatively.
  EXPECT_EQ(gap_with(0.02, 0.1, 0.01).status, Status::Fail);
}

// The printed Ξ jumps at |s| = ε whatever a run does: a run with no Ξ event that fails
// switching.continuity says the jump is the law's, not the run's, and how to get the law
// without it.
TEST(Checks, AContinuityFailureWithoutXiEventsSaysTheJumpIsTheLaws) {
  const data::Scenario sc = data::load_scenario(scen("paper_case1"), {"solver.t_final=0.001", "controller.xi_form=\"paper\""});
  const data::RunResult run = data::simulate(sc);
  for (const auto& e : run.events) ASSERT_NE(e.kind, "xi") << "the run was meant to have no Ξ event";
  const verify::Tolerances tol;
  const verify::Setup S(sc, tol);
  const verify::View v = verify::make_view(run);
  const verify::Context ctx{S, v, v, run, verify::Eta{}};
  const auto c = verify::run_check("switching.continuity", ctx);
  ASSERT_EQ(c.status, Status::Fail) << c.evidence;
  EXPECT_NE(c.evidence.find("a property of the law as configured (xi_form), not of this run, which had no Ξ event"), std::string::npos)
      << c.evidence;
  EXPECT_NE(c.explanation.find("controller.xi_form = \"continuous\""), std::string::npos) << c.explanation;
}
