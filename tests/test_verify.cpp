// settle verify through the real executable: for every check a scenario where it must pass and
// one where it must fail (MODEL.md §6-8, §11), the report files, the figures, the JSON schema,
// saved-run input, --strict, bad input and interruption.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_helpers.hpp"
#include "solver/hybrid.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {
using settle_test::bin;
using settle_test::Out;
using settle_test::scen;
using settle_test::sh;
using settle_test::run_interrupted;
using settle_test::slurp;
fs::path tmpdir(const std::string& tag) {
  auto d = fs::temp_directory_path() / ("settle_verify_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
// Run settle verify; returns the parsed report.json and the statuses by check id.
struct Verified {
  Out out;
  json report;
  std::map<std::string, std::string> status;
  const json& check(const std::string& id) const {
    for (const auto& c : report["checks"])
      if (c["id"] == id) return c;
    throw std::runtime_error("no check " + id);
  }
};
Verified verify(const std::string& args, const fs::path& dir) {
  Verified v;
  v.out = sh(bin() + " verify " + args + " -q --report-dir " + dir.string());
  if (fs::exists(dir / "report.json")) {
    v.report = json::parse(slurp(dir / "report.json"));
    for (const auto& c : v.report["checks"]) v.status[c["id"]] = c["status"];
  }
  return v;
}

// Case 2 with the exact model, no disturbance, no saturation and an ASO that starts outside
// its ball: V1' <= -kappa V1^lambda holds, so Theorem 1's eq 36 applies.
const std::string kExactCase2 =
    " --set disturbance.kind='\"none\"' --set plant.true.m1=0.5 --set plant.true.m2=1.5"
    " --set plant.true.J1=5.0 --set plant.true.J2=5.0 --set controller.nn.gamma_W=[1e-9,1e-9]"
    " --set controller.nn.gamma_c=1e-9 --set controller.nn.gamma_b=1e-9 --set plant.tau_max=[1e4,1e4]"
    " --set controller.aso.zeta0=1e-9 --set controller.aso.zeta_init=[0.1,0.1] --set controller.aso.k1=[1,1]"
    " --set controller.aso.K2=[1,1] --set solver.atol=1e-6 --set solver.rtol=1e-6 --set solver.t_final=2.5";
}  // namespace

// The paper's Case 2 with ASO (2 s): the printed Ξ jumps, the ASO freezes at once, the network
// dies, joint 1 saturates; the parameters satisfy the paper's conditions and the errors settle.
// The report schema's list of integrators is the solver's (one list, one place: a method
// added to the solver without the schema would make every report of it invalid).
TEST(Verify, SchemaNamesEveryMethodOfTheSolver) {
  std::ifstream in(std::string(SETTLE_SOURCE_DIR) + "/verify/report.schema.json");
  const auto schema = nlohmann::json::parse(in);
  std::vector<std::string> listed, offered;
  std::function<void(const nlohmann::json&)> find = [&](const nlohmann::json& j) {
    if (j.is_object()) {
      for (auto it = j.begin(); it != j.end(); ++it) {
        if (it.key() == "method" && it.value().contains("enum")) {
          listed = it.value()["enum"].get<std::vector<std::string>>();
          return;
        }
        find(it.value());
      }
    } else if (j.is_array()) {
      for (const auto& e : j) find(e);
    }
  };
  find(schema);
  for (const auto& m : settle::solver::methods()) offered.push_back(m.name);
  EXPECT_EQ(listed, offered);
}

TEST(Verify, PaperCase2ChecksAndReportFiles) {
  const auto d = tmpdir("case2");
  const auto v = verify(scen("paper_case2_aso") + " --set solver.t_final=2", d);
  ASSERT_EQ(v.out.code, 0) << v.out.text;
  EXPECT_EQ(v.status.at("params.conditions"), "pass");
  EXPECT_EQ(v.status.at("switching.continuity"), "fail");
  EXPECT_EQ(v.status.at("lyapunov.inequality"), "fail");
  EXPECT_EQ(v.status.at("reaching.theorem1"), "warn");  // eta > 0: only the practical bound
  EXPECT_EQ(v.status.at("tracking.settling"), "pass");
  EXPECT_EQ(v.status.at("approach.theorem2"), "n/a");
  EXPECT_EQ(v.status.at("aso.activity"), "fail");
  EXPECT_EQ(v.status.at("nn.health"), "fail");
  EXPECT_EQ(v.status.at("chattering"), "pass");
  EXPECT_EQ(v.status.at("saturation"), "fail");
  EXPECT_EQ(v.status.at("numerics.fixed_step_gap"), "fail");
  EXPECT_NE(v.status.at("numerics.self_convergence"), "n/a");
  EXPECT_EQ(v.status.at("numerics.trusted"), "pass");
  // The gap is the 1 ms setting's: the continuous run agrees with the h -> 0 limit of the
  // sampled-data runs at h, h/2, h/4 (issue 12).
  const auto& gap = v.check("numerics.fixed_step_gap");
  ASSERT_TRUE(gap["details"].contains("sampled_limit")) << gap.dump();
  EXPECT_NE(gap["evidence"].get<std::string>().find("agrees with the sampled-data h → 0 limit"), std::string::npos) << gap["evidence"];

  // The numbers behind the statuses are the model's, not constants.
  const auto& sw = v.check("switching.continuity");
  const double eps4 = 0.1, beta3 = 1.0 / 3.0;
  EXPECT_NEAR(sw["measured"]["value"].get<double>(), 1.0 - std::pow(eps4, beta3), 1e-12);
  const auto& aso = v.check("aso.activity");
  EXPECT_LT(aso["details"]["frozen_from"].get<double>(), 1e-5);  // freezes after 4.6 us
  // Saturated time from the located events agrees with the error-controlled quadrature.
  EXPECT_LT(aso["details"]["event_vs_quadrature_saturated_time"].get<double>(), 1e-6);
  const auto& ly = v.check("lyapunov.inequality");
  EXPECT_GT(ly["details"]["eta"].get<double>(), 0.0);
  // kappa = 2^lambda min(K2, k1), lambda = (alpha1 + 1)/2.
  EXPECT_NEAR(ly["inputs"]["kappa"].get<double>(), std::pow(2.0, 0.9) * 0.05, 1e-12);
  // Settling times are located on the level: every one is an event time of its threshold.
  const auto& st = v.check("tracking.settling");
  for (const auto& l : st["details"]["levels"]) EXPECT_TRUE(l["holds"].get<bool>());

  // Files: reports, run, figures (PNG and SVG, non-empty images).
  for (const char* f : {"report.json", "report.md", "report.html", "run.h5"}) EXPECT_TRUE(fs::exists(d / f)) << f;
  ASSERT_GE(v.report["figures"].size(), 4u) << v.out.text;
  for (const auto& f : v.report["figures"]) {
    const std::string png = slurp(d / f["png"].get<std::string>());
    ASSERT_GT(png.size(), 1000u) << f["png"];
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    const std::string svg = slurp(d / f["svg"].get<std::string>());
    EXPECT_NE(svg.find("<svg"), std::string::npos) << f["svg"];
  }
  // The HTML is self-contained: figures embedded, no external scripts, styles or images.
  const std::string html = slurp(d / "report.html");
  EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  for (const auto& c : v.report["checks"]) EXPECT_NE(html.find("id=\"" + c["id"].get<std::string>() + "\""), std::string::npos);
  // The terminal table names every check.
  for (const auto& [id, s] : v.status) EXPECT_NE(v.out.text.find(id), std::string::npos) << id;
  // The report validates against its documented schema.
  const auto val = sh(std::string(SETTLE_PYTHON3) + " " + SETTLE_SOURCE_DIR + "/tests/validate_report.py " + SETTLE_SOURCE_DIR +
                      "/verify/report.schema.json " + (d / "report.json").string());
  EXPECT_EQ(val.code, 0) << val.text;
  // No temporary file left behind.
  for (const auto& e : fs::directory_iterator(d)) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  fs::remove_all(d);
}

// The gap check does not blame the 1 ms run when the continuous run is the outlier: a
// continuous run at rtol = atol = 1e-3 disagrees with the sampled-data limit, and says so.
TEST(Verify, ALooseContinuousRunIsTheOutlierNotTheFixedStep) {
  const auto d = tmpdir("outlier");
  const auto v = verify(scen("paper_case1") + " --set solver.t_final=1 --set solver.rtol=1e-3 --set solver.atol=1e-3", d);
  ASSERT_EQ(v.out.code, 0) << v.out.text;
  EXPECT_EQ(v.status.at("numerics.fixed_step_gap"), "fail");
  const auto& gap = v.check("numerics.fixed_step_gap");
  EXPECT_NE(gap["evidence"].get<std::string>().find("the continuous run is the outlier"), std::string::npos) << gap["evidence"];
  EXPECT_NE(gap["explanation"].get<std::string>().find("the accurate run itself is suspect"), std::string::npos);
  fs::remove_all(d);
}

// ANFTSMC whose switching torque alone exceeds the limit (issue 12): the continuous run now
// tracks (IAE 0.0127, the sampled-data limit), and numerics.trusted fails naming the cause:
// both switches slide through the saturated joint 1, where the sliding motion depends on
// how the chattering correlates. Its report validates against the schema (a baseline's
// controller name used to be missing from it).
TEST(Verify, SaturatingSwitchesAreFlaggedByNumericsTrusted) {
  const auto d = tmpdir("anftsmc");
  const auto v = verify(scen("paper_case1") + " --set controller.kind='\"anftsmc\"' --set controller.anftsmc.k0=[4.2,0.0,0.0]"
                                             " --set plant.q0=[0.2,2.0] --set solver.t_final=3 --no-figures",
                        d);
  ASSERT_EQ(v.out.code, 0) << v.out.text;
  EXPECT_EQ(v.status.at("numerics.trusted"), "fail");
  const auto& t = v.check("numerics.trusted");
  EXPECT_NE(t["evidence"].get<std::string>().find("sliding_coupled"), std::string::npos) << t.dump();
  EXPECT_EQ(t["details"]["suspicions"][0]["kind"], "sliding_coupled");
  const auto val = sh(std::string(SETTLE_PYTHON3) + " " + SETTLE_SOURCE_DIR + "/tests/validate_report.py " + SETTLE_SOURCE_DIR +
                      "/verify/report.schema.json " + (d / "report.json").string());
  EXPECT_EQ(val.code, 0) << val.text;
  fs::remove_all(d);
}

// Exact model, no disturbance, no saturation: Theorem 1 holds and its eq 36 bound is met; the
// ASO never freezes within the run; loose tolerances are not self-converged.
TEST(Verify, ExactModelMeetsTheorem1) {
  const auto d = tmpdir("exact");
  const auto v = verify(scen("paper_case2_aso") + kExactCase2 + " --no-figures", d);
  ASSERT_EQ(v.out.code, 0) << v.out.text;
  EXPECT_EQ(v.status.at("lyapunov.inequality"), "pass") << v.out.text;
  EXPECT_EQ(v.status.at("reaching.theorem1"), "pass") << v.out.text;
  EXPECT_EQ(v.status.at("aso.activity"), "pass");
  EXPECT_EQ(v.check("aso.activity")["details"]["frozen_from"], nullptr);
  EXPECT_EQ(v.status.at("saturation"), "pass");
  // rtol = atol = 1e-6 is not self-converged: a fail with Adams, a warn with the shipped bs23
  // (its metrics move by less under the tighter rerun, still more than the printed digits).
  EXPECT_NE(v.status.at("numerics.self_convergence"), "pass");
  const auto& t1 = v.check("reaching.theorem1");
  const double V0 = t1["inputs"]["V1_0"].get<double>(), k = t1["inputs"]["kappa"].get<double>(), lam = t1["inputs"]["lambda"].get<double>();
  EXPECT_NEAR(V0, 0.5 * (0.1 * 0.1 + 0.1 * 0.1), 1e-12);  // s(0) = 0, zeta(0) = (0.1, 0.1)
  EXPECT_NEAR(t1["bound"]["value"].get<double>(), std::pow(V0, 1 - lam) / (k * (1 - lam)), 1e-9);
  EXPECT_LT(t1["measured"]["value"].get<double>(), t1["bound"]["value"].get<double>());
  EXPECT_EQ(v.report["figures"].size(), 0u);
  fs::remove_all(d);
}

// Theorem 1 with a band V1 cannot reach (it stays >= 1/2 zeta0^2 once zeta froze) on a run
// longer than the eq 36 bound: the reaching claim fails.
TEST(Verify, UnreachableBandFailsTheorem1) {
  const auto d = tmpdir("band");
  const auto v = verify(scen("paper_case2_aso") + kExactCase2 + " --set solver.t_final=4 --tol reaching.band=1e-30 --no-figures", d);
  ASSERT_EQ(v.out.code, 0) << v.out.text;
  EXPECT_EQ(v.status.at("lyapunov.inequality"), "pass") << v.out.text;
  EXPECT_EQ(v.status.at("reaching.theorem1"), "fail") << v.out.text;
  EXPECT_EQ(v.check("reaching.theorem1")["details"]["t_band"], nullptr);
  fs::remove_all(d);
}

// Continuous Ξ passes the continuity check; sigma1 off its identity fails the parameter check;
// a settling band the run cannot meet fails; a network that keeps its widths stays alive.
TEST(Verify, ContinuousXiAndBrokenIdentity) {
  const auto d = tmpdir("cont");
  const auto v = verify(scen("paper_case2_aso") +
                            " --set solver.t_final=1 --set controller.xi_form='\"continuous\"' --set controller.sigma1=0.4"
                            " --set controller.nn.gamma_c=1e-9 --set controller.nn.gamma_b=1e-9"
                            " --tol tracking.e1=1e-7 --tol nn.rel_rms=100 --no-figures",
                        d);
  ASSERT_EQ(v.out.code, 0) << v.out.text;
  EXPECT_EQ(v.status.at("switching.continuity"), "pass") << v.out.text;
  EXPECT_EQ(v.status.at("params.conditions"), "fail");
  EXPECT_NE(v.check("params.conditions")["evidence"].get<std::string>().find("σ1"), std::string::npos);
  EXPECT_EQ(v.status.at("tracking.settling"), "fail");
  EXPECT_EQ(v.status.at("nn.health"), "pass") << v.check("nn.health")["evidence"];
  // The Xi events still happen; tau_c does not move at them.
  EXPECT_GT(v.check("switching.continuity")["details"]["largest_jump_at_xi_events"]["xi_events"].get<int>(), 0);
  fs::remove_all(d);
}

// The approach-law scenario: Theorem 2's reaching time to the exact quadrature; checks of the arm
// are n/a with a reason; the same scenario at loose tolerances cannot meet 1e-14.
TEST(Verify, ApproachLawTheorem2) {
  const auto d = tmpdir("approach");
  auto v = verify(scen("approach_fig3"), d);
  ASSERT_EQ(v.out.code, 0) << v.out.text;
  EXPECT_EQ(v.status.at("approach.theorem2"), "pass") << v.out.text;
  EXPECT_EQ(v.status.at("numerics.self_convergence"), "pass");
  EXPECT_EQ(v.status.at("numerics.fixed_step_gap"), "pass");
  EXPECT_EQ(v.status.at("switching.continuity"), "fail");  // the printed Xi, eps3 = 0.5
  for (const char* id : {"reaching.theorem1", "lyapunov.inequality", "tracking.settling", "aso.activity", "nn.health", "saturation"}) {
    EXPECT_EQ(v.status.at(id), "n/a") << id;
    EXPECT_FALSE(v.check(id)["explanation"].get<std::string>().empty()) << id;
  }
  const auto& t2 = v.check("approach.theorem2");
  EXPECT_LT(t2["details"]["relative_error"].get<double>(), 1e-6);
  EXPECT_GT(t2["details"]["tail"].get<double>(), 1e-5);  // the tail below the band is not negligible

  const auto d2 = tmpdir("approach_loose");
  v = verify(scen("approach_fig3") + " --set solver.rtol=1e-5 --set solver.atol=1e-8 --tol approach.rel=1e-14 --no-figures", d2);
  ASSERT_EQ(v.out.code, 0) << v.out.text;
  EXPECT_EQ(v.status.at("approach.theorem2"), "fail") << v.out.text;
  fs::remove_all(d);
  fs::remove_all(d2);
}

// A nearly discontinuous CFFOP law sampled at 4 ms chatters.
TEST(Verify, SampledSignLikeLawChatters) {
  const auto d = tmpdir("chatter");
  const auto v = verify(scen("paper_case2_aso") +
                            " --set solver.t_final=1 --set solver.mode='\"sampled\"' --set solver.step=4e-3"
                            " --set controller.a4=[200,200] --set controller.beta3=0.05 --set controller.eps4=[1e-3,1e-3]"
                            " --set plant.tau_max=[1e4,1e4] --no-figures",
                        d);
  ASSERT_EQ(v.out.code, 0) << v.out.text;
  EXPECT_EQ(v.status.at("chattering"), "fail") << v.out.text;
  EXPECT_EQ(v.status.at("numerics.fixed_step_gap"), "n/a");  // not a continuous run
  fs::remove_all(d);
}

// A saved run verifies like its scenario; --strict exits 4 on a failing check.
TEST(Verify, SavedRunAndStrict) {
  const auto d = tmpdir("saved");
  const auto h5 = (d / "case1.h5").string();
  const auto sim = sh(bin() + " simulate " + scen("paper_case1") + " --t-final 1 -o " + h5);
  ASSERT_EQ(sim.code, 0) << sim.text;
  const auto a = verify(h5 + " --no-figures", d / "from_run");
  ASSERT_EQ(a.out.code, 0) << a.out.text;
  EXPECT_EQ(a.report["input"]["kind"], "run");
  const auto b = verify(scen("paper_case1") + " --set solver.t_final=1 --no-figures", d / "from_scenario");
  ASSERT_EQ(b.out.code, 0) << b.out.text;
  // The stored run was integrated without the verification roots (fewer restarts), so it
  // agrees with the scenario's located run to the tolerances, not bit for bit.
  for (const auto& [id, st] : b.status) {
    if (id != "numerics.self_convergence") {
      EXPECT_EQ(a.status.at(id), st) << id;
    }
  }
  for (const char* id : {"switching.continuity", "saturation", "chattering"}) {
    const double x = a.check(id)["measured"]["value"].get<double>(), y = b.check(id)["measured"]["value"].get<double>();
    EXPECT_NEAR(x, y, 1e-3 * std::abs(y)) << id;
  }
  EXPECT_FALSE(fs::exists(d / "from_run" / "run.h5"));  // the input file is the run
  const auto s = sh(bin() + " verify " + h5 + " -q --no-figures --strict --report-dir " + (d / "strict").string());
  EXPECT_EQ(s.code, 4) << s.text;
  // A saved run whose channel is narrower than its scenario's model is refused (the checks
  // index channels by joint), not read out of bounds; no report is written.
  const auto narrow = (d / "narrow.h5").string();
  fs::copy_file(h5, narrow);
  ASSERT_EQ(sh(std::string(SETTLE_PYTHON3) + " -c \"import h5py; f = h5py.File('" + narrow +
               "', 'r+'); x = f['signals/tau_c'][:, :1]; del f['signals/tau_c']; f['signals/tau_c'] = x\"")
                .code,
            0);
  const auto n = sh(bin() + " verify " + narrow + " -q --no-figures --report-dir " + (d / "narrow").string());
  EXPECT_EQ(n.code, 2) << n.text;
  EXPECT_NE(n.text.find("settle: " + narrow + ": damaged settle run file (/signals/tau_c is 1 x 1 per row; its "
                        "scenario's model gives 2 x 1)"),
            std::string::npos)
      << n.text;
  EXPECT_FALSE(fs::exists(d / "narrow" / "report.json"));
  fs::remove_all(d);
}

TEST(Verify, BadInputExitsTwoAndWritesNothing) {
  const auto d = tmpdir("bad");
  auto r = sh(bin() + " verify " + scen("paper_case1") + " --tol tracking.e=0.1 --report-dir " + (d / "r").string());
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_NE(r.text.find("did you mean tracking.e1"), std::string::npos) << r.text;
  EXPECT_EQ(std::count(r.text.begin(), r.text.end(), '\n'), 1) << r.text;
  r = sh(bin() + " verify " + scen("paper_case1") + " --tol tracking.e1=-1 --report-dir " + (d / "r").string());
  EXPECT_EQ(r.code, 2) << r.text;
  r = sh(bin() + " verify " + scen("paper_case1") + " --tol reaching.theta=1.5 --report-dir " + (d / "r").string());
  EXPECT_EQ(r.code, 2) << r.text;
  r = sh(bin() + " verify " + scen("paper_case1") + " --set controller.a33=1 --report-dir " + (d / "r").string());
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_FALSE(fs::exists(d / "r"));
  // A file where the report directory should be.
  std::ofstream(d / "file") << "x";
  r = sh(bin() + " verify " + scen("paper_case1") + " --report-dir " + (d / "file").string());
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_EQ(slurp(d / "file"), "x");
  // A truncated run file.
  std::ofstream(d / "trunc.h5", std::ios::binary) << std::string("\x89HDF\r\n\x1a\n", 8) << "garbage";
  r = sh(bin() + " verify " + (d / "trunc.h5").string() + " --report-dir " + (d / "r2").string());
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_FALSE(fs::exists(d / "r2" / "report.json"));
  fs::remove_all(d);
}

// SIGINT during verification: exit 130, no report, an earlier report left intact.
TEST(Verify, InterruptedWritesNoReport) {
  const auto d = tmpdir("sigint");
  fs::create_directories(d / "r");
  std::ofstream(d / "r" / "report.json") << "{\"schema\": \"settle.verify.report/1\", \"earlier\": true}\n";
  EXPECT_EQ(run_interrupted({"verify", scen("paper_case2_aso"), "--report-dir", (d / "r").string(), "--no-figures"}, 700), 130);
  EXPECT_EQ(slurp(d / "r" / "report.json"), "{\"schema\": \"settle.verify.report/1\", \"earlier\": true}\n");
  fs::remove_all(d);
}
