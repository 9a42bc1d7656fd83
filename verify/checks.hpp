// settle/verify: the checks of `settle verify`, one function each, callable alone (tests do):
// each takes the scenario's Setup and the runs it needs, and reads only its own tolerances
// (check_catalog(): ids, titles and tolerance keys, in report order; one list).
#pragma once

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "data/run.hpp"
#include "data/scenario.hpp"
#include "models/controllers/fnitsm.hpp"
#include "verify/verify.hpp"
#include "verify/view.hpp"

namespace settle::verify {

// One check as the reports list it: its id, what it checks, and the tolerance keys it reads.
struct CheckInfo {
  std::string id;
  std::string title;
  std::vector<std::string> tolerances;
  bool single_run = true;  // needs no simulation but the located run (a campaign can run it)
};
// Every check, in the order of Report::checks.
const std::vector<CheckInfo>& check_catalog();
const CheckInfo& check_info(const std::string& id);

// One simulation run by verify, with what it was for.
struct Sim {
  std::string purpose;
  data::RunResult run;
  bool ok() const { return run.summary.ok(); }
};

// What the checks know about the scenario: the model, and what the controller has (its
// declaration's capabilities), with the FNITSM family's parameters when it is one of them.
struct Setup {
  const data::Scenario& sc;
  const Tolerances& tol;
  bool arm = true;
  int n = 0;
  // What the controller has (its declaration's capabilities), and the FNITSM family's
  // parameters when it is one of the family (fnitsm).
  bool has_s = false, fnitsm = false, has_xi = false, power = false, has_nn = false, has_aso = false;
  models::FnitsmVariant variant = models::FnitsmVariant::Cffop;
  models::CffopParams C;
  double kappa = 0, lambda = 0;  // Theorem 1 (ASO only)
  Setup(const data::Scenario& s, const Tolerances& t);
  std::string controller() const { return sc.controller_name(); }
};

// Theorem 1 quantities along a run: sup(V1' + kappa V1^lambda) and where.
struct Eta {
  double eta = -std::numeric_limits<double>::infinity(), t = 0.0;
  std::size_t violated = 0, rows = 0;
};
Eta lyapunov_eta(const Setup& S, const View& v);
// Lemma 1's time from V1(0) = V1_0: V1_0^(1−λ) / (θκ(1−λ)), eq 36's bound for θ = 1 and the
// practical one for 0 < θ < 1 (MODEL.md §11); NaN without the ASO or with κ = 0.
double theorem1_time(const Setup& S, double V1_0, double theta = 1.0);

// The scenario in sampled-data mode at period h (room for a branch change per sample).
data::Scenario sampled_at(data::Scenario s, double h);

CheckResult check_params(const Setup& S);
CheckResult check_switching(const Setup& S, const View& v);
CheckResult check_theorem1(const Setup& S, const View& located, const Eta& e, const Sim* practical, double band_p,
                           nlohmann::json& plot);
CheckResult check_lyapunov(const Setup& S, const View& v, const Eta& e);
CheckResult check_settling(const Setup& S, const View& v, nlohmann::json& plot, Report::Findings* found = nullptr);
CheckResult check_theorem2(const Setup& S, const Sim* reach, double band);
CheckResult check_aso(const Setup& S, const View& v, nlohmann::json& plot);
CheckResult check_nn(const Setup& S, const View& v);
CheckResult check_chattering(const Setup& S, const View& v, double output_dt, Report::Findings* found = nullptr);
CheckResult check_saturation(const Setup& S, const View& v);
CheckResult check_self_convergence(const Setup& S, const View& v, const Sim* tight);
CheckResult check_gap(const Setup& S, const View& v, const data::Scenario& sc, const Sim* rk4, const Sim* sampled,
                      const Sim* half, const Sim* quarter);
CheckResult check_trusted(const Setup& S, const data::RunResult& run);

// What the checks read: the setup, the primary and located views, the Lyapunov quantities and
// the other simulations (find(purpose prefix), null when not run), and where the checks leave
// their plot numbers and findings.
struct Context {
  const Setup& S;
  const View& primary;
  const View& located;
  const data::RunResult& located_run;
  Eta eta;
  std::function<const Sim*(const std::string& prefix)> find = [](const std::string&) -> const Sim* { return nullptr; };
  double band_p = NAN;       // Theorem 1's practical band (the practical-band run's level)
  double reach_band = NAN;   // Theorem 2's band
  nlohmann::json* plot = nullptr;
  Report::Findings* findings = nullptr;
};
// The check `id` (an id of check_catalog()) on what the context holds.
CheckResult run_check(const std::string& id, const Context& c);

// The levels a verification locates by roots: |e1_i| = tracking.e1, |s_i| = tracking.s (a
// controller with a surface) and V1 = reaching.band (with the ASO), on an arm.
std::vector<models::Threshold> located_levels(const Setup& S);

}  // namespace settle::verify
