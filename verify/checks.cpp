// settle/verify: the checks (checks.hpp). Each is one function of the runs it needs.
#include "verify/checks.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <unsupported/Eigen/FFT>

#include "models/approach_law.hpp"
#include "models/functions.hpp"

namespace settle::verify {

using json = nlohmann::json;

const std::vector<CheckInfo>& check_catalog() {
  static const std::vector<CheckInfo> all = {
      {"params.conditions", "the paper's parameter conditions", {"params.identity_rel"}},
      {"switching.continuity", "continuity of Θ and Ξ at |·| = ε", {"switching.jump", "switching.tau_jump"}},
      {"reaching.theorem1", "reaching time of V1 against eq 36", {"lyapunov.eta", "reaching.band", "reaching.theta"}},
      {"lyapunov.inequality", "V̇1 ≤ −κ V1^λ along the run (Theorem 1)", {"lyapunov.eta"}},
      {"tracking.settling", "settling of e1 and s (root-located)", {"tracking.e1", "tracking.hold", "tracking.s"}},
      {"approach.theorem2", "reaching time of the approach law against the exact quadrature", {"approach.band", "approach.rel"}, false},
      {"aso.activity", "when the saturation compensator acts", {"aso.sat_after_freeze"}},
      {"nn.health", "ARBFNN widths, outputs and estimate", {"nn.phi_min", "nn.rel_rms", "nn.window"}},
      {"chattering", "total variation and high-frequency power of the applied input", {"chattering.f_hz", "chattering.hf_max"}},
      {"saturation", "time in saturation and its depth", {"saturation.max_fraction"}},
      {"numerics.self_convergence", "agreement with a rerun at tighter tolerances", {"numerics.digits", "numerics.factor", "numerics.fail_rel", "numerics.rerun_steps", "numerics.rerun_wall"}, false},
      {"numerics.fixed_step_gap", "the paper's 1 ms settings against the accurate run", {"gap.part", "gap.rel", "gap.floor", "gap.step", "numerics.rerun_steps", "numerics.rerun_wall"}, false},
      {"numerics.trusted", "the hybrid solve's own account (sliding solves, mode cycles, located events)", {}},
  };
  return all;
}

CheckResult run_check(const std::string& id, const Context& c) {
  nlohmann::json local;  // a caller that keeps no plot numbers
  nlohmann::json& p = c.plot ? *c.plot : local;
  const Setup& S = c.S;
  if (id == "params.conditions") return check_params(S);
  if (id == "switching.continuity") return check_switching(S, c.primary);
  if (id == "reaching.theorem1") return check_theorem1(S, c.located, c.eta, c.find("practical-band"), c.band_p, p);
  if (id == "lyapunov.inequality") return check_lyapunov(S, c.primary, c.eta);
  if (id == "tracking.settling") return check_settling(S, c.located, p, c.findings);
  if (id == "approach.theorem2") return check_theorem2(S, c.find("reaching-time"), c.reach_band);
  if (id == "aso.activity") return check_aso(S, c.primary, p);
  if (id == "nn.health") return check_nn(S, c.primary);
  if (id == "chattering") return check_chattering(S, c.primary, S.sc.solver.output_dt, c.findings);
  if (id == "saturation") return check_saturation(S, c.primary);
  if (id == "numerics.self_convergence") return check_self_convergence(S, c.primary, c.find("self-convergence"));
  if (id == "numerics.fixed_step_gap")
    return check_gap(S, c.primary, S.sc, c.find("rk4"), c.find("sampled-data at the paper"), c.find("sampled-data at h/2"),
                     c.find("sampled-data at h/4"));
  if (id == "numerics.trusted") return check_trusted(S, c.located_run);
  throw std::logic_error("no check " + id);
}

std::vector<models::Threshold> located_levels(const Setup& S) {
  std::vector<models::Threshold> thr;
  if (!S.arm) return thr;
  for (int i = 0; i < S.n; ++i) thr.push_back({"e1", i, S.tol["tracking.e1"]});
  if (S.has_s)
    for (int i = 0; i < S.n; ++i) thr.push_back({"s", i, S.tol["tracking.s"]});
  if (S.has_aso) thr.push_back({"V1", 0, S.tol["reaching.band"]});
  return thr;
}

const CheckInfo& check_info(const std::string& id) {
  for (const auto& c : check_catalog())
    if (c.id == id) return c;
  throw std::logic_error("no check " + id);
}

Setup::Setup(const data::Scenario& s, const Tolerances& t) : sc(s), tol(t) {
  arm = sc.model == data::Model::Arm;
  if (!arm) return;
  n = sc.plant.joints;
  const models::Capabilities& caps = sc.controller.caps();
  has_s = caps.surface;
  fnitsm = caps.fnitsm && sc.controller.info && models::fnitsm_variant(sc.controller.info->name, &variant);
  if (fnitsm) {
    C = models::fnitsm_params(sc.controller.params);
    C.variant = variant;
  }
  has_xi = fnitsm && caps.cffop && C.approach == models::ApproachLaw::Cffop;
  power = fnitsm && caps.cffop && C.approach == models::ApproachLaw::Power;
  has_nn = caps.network;
  has_aso = fnitsm && caps.compensator;
  if (has_aso) {
    lambda = 0.5 * (C.alpha1 + 1.0);
    kappa = std::pow(2.0, lambda) * std::min(C.K2.minCoeff(), C.k1.minCoeff());
  }
}

namespace {

std::string g6(double x) { return std::isfinite(x) ? fmt::format("{:.6g}", x) : std::string(std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf")); }
std::string sec(double x) { return g6(x) + " s"; }
Quantity q(double v, std::string text) { return {v, std::move(text)}; }
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json vec_json(const models::VecN& v) {
  json a = json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(num(v[i]));
  return a;
}


CheckResult na(std::string id, std::string title, std::string why) {
  CheckResult c;
  c.id = std::move(id);
  c.title = std::move(title);
  c.status = Status::NA;
  c.explanation = std::move(why);
  return c;
}
}  // namespace




// ---------------------------------------------------------------------------------------
// params.conditions
CheckResult check_params(const Setup& S) {
  const CheckInfo& info = check_info("params.conditions");
  const std::string &id = info.id, &title = info.title;
  struct Cond { std::string what; bool holds; std::string value; };
  std::vector<Cond> cs;
  auto all_of = [&](const std::string& what, const models::VecN& v, auto pred, const char* name) {
    bool ok = true;
    std::string vals;
    for (int i = 0; i < v.size(); ++i) {
      ok = ok && pred(v[i]);
      vals += (i ? ", " : "") + g6(v[i]);
    }
    cs.push_back({what, ok, fmt::format("{} = [{}]", name, vals)});
  };
  auto pos = [](double x) { return x > 0; };
  auto nonneg = [](double x) { return x >= 0; };
  if (!S.arm) {
    const auto& A = S.sc.approach;
    cs.push_back({"ρ1 ≥ 0", A.rho1 >= 0, "ρ1 = " + g6(A.rho1)});
    cs.push_back({"ρ2 > 0", A.rho2 > 0, "ρ2 = " + g6(A.rho2)});
    cs.push_back({"0 < β < 1", A.beta > 0 && A.beta < 1, "β = " + g6(A.beta)});
    cs.push_back({"α ≥ 1", A.alpha >= 1, "α = " + g6(A.alpha)});
    cs.push_back({"ε > 0", A.eps > 0, "ε = " + g6(A.eps)});
  } else {
    if (!S.has_s) return na(id, title, fmt::format("controller.kind = \"{}\" has no design parameters to check", S.controller()));
    if (!S.fnitsm)
      return na(id, title, fmt::format("{} has no FNITSM surface (eq 22): the paper states its conditions for the FNITSM controllers only",
                                       S.controller()));
    const auto& C = S.C;
    const double ident = C.sigma2 / (2.0 - C.sigma2);
    const double rel = std::abs(C.sigma1 - ident) / std::abs(ident);
    cs.push_back({"σ1 = σ2/(2 − σ2) (eq 22)", rel <= S.tol["params.identity_rel"],
                  fmt::format("σ1 = {:.10g}, σ2/(2 − σ2) = {:.10g} (relative difference {:.3g})", C.sigma1, ident, rel)});
    cs.push_back({"0 < σ2 < 1", C.sigma2 > 0 && C.sigma2 < 1, "σ2 = " + g6(C.sigma2)});
    cs.push_back({"ω1 ≥ 1, ω2 ≥ 1", C.omega1 >= 1 && C.omega2 >= 1, fmt::format("ω1 = {}, ω2 = {}", g6(C.omega1), g6(C.omega2))});
    if (S.variant != models::FnitsmVariant::Afnitsmc) all_of("p1 > 0", C.p1, pos, "p1");  // AFNITSMC has no p1
    all_of("r1 ≥ 0", C.r1, nonneg, "r1");
    all_of("r2 ≥ 0", C.r2, nonneg, "r2");
    all_of("ε1 > 0", C.eps1, pos, "ε1");
    all_of("ε2 > 0", C.eps2, pos, "ε2");
    if (S.has_xi) {
      cs.push_back({"0 < β < 1 (β3)", C.beta3 > 0 && C.beta3 < 1, "β3 = " + g6(C.beta3)});
      cs.push_back({"α ≥ 1 (α4)", C.alpha4 >= 1, "α4 = " + g6(C.alpha4)});
      all_of("ε4 > 0", C.eps4, pos, "ε4");
      all_of("a3 > 0", C.a3, pos, "a3");
      all_of("a4 > 0", C.a4, pos, "a4");
    } else if (S.power) {
      cs.push_back({"0 < α2 < 1", C.alpha2 > 0 && C.alpha2 < 1, "α2 = " + g6(C.alpha2)});
      all_of("a1 > 0", C.a1, pos, "a1");
      all_of("a2 > 0", C.a2, pos, "a2");
    }
    if (S.has_nn) {
      all_of("Γ_W > 0", C.gamma_W, pos, "Γ_W");
      cs.push_back({"Γ_c > 0, Γ_b > 0", C.gamma_c > 0 && C.gamma_b > 0, fmt::format("Γ_c = {}, Γ_b = {}", g6(C.gamma_c), g6(C.gamma_b))});
      cs.push_back({"b̂(0) > 0", C.b0 > 0, "b0 = " + g6(C.b0)});
    }
    if (S.has_aso) {
      cs.push_back({"0 < α1 < 1", C.alpha1 > 0 && C.alpha1 < 1, "α1 = " + g6(C.alpha1)});
      cs.push_back({"β1 > 1", C.beta1 > 1, "β1 = " + g6(C.beta1)});
      bool ok = true;
      std::string vals;
      for (int i = 0; i < C.K1.size(); ++i) {
        ok = ok && C.K1[i] > C.k3[i];
        vals += fmt::format("{}K1[{}] = {} vs k3[{}] = {}", i ? ", " : "", i + 1, g6(C.K1[i]), i + 1, g6(C.k3[i]));
      }
      cs.push_back({"K1 > k3 (componentwise)", ok, vals});
      all_of("k1 > 0", C.k1, pos, "k1");
      all_of("k2 > 0", C.k2, pos, "k2");
      all_of("k3 > 0", C.k3, pos, "k3");
      all_of("K2 > 0", C.K2, pos, "K2");
      cs.push_back({"ζ0 > 0", C.zeta0 > 0, "ζ0 = " + g6(C.zeta0)});
    }
  }
  CheckResult c;
  c.id = id;
  c.title = title;
  int held = 0;
  const Cond* first_bad = nullptr;
  json list = json::array();
  for (const auto& x : cs) {
    held += x.holds ? 1 : 0;
    if (!x.holds && !first_bad) first_bad = &x;
    list.push_back({{"condition", x.what}, {"holds", x.holds}, {"values", x.value}});
  }
  c.details["conditions"] = list;
  c.inputs["identity_rel"] = S.tol["params.identity_rel"];
  c.measured = q(held, fmt::format("{} of {} hold", held, cs.size()));
  c.bound = q(static_cast<double>(cs.size()), fmt::format("all {}", cs.size()));
  c.status = first_bad ? Status::Fail : Status::Pass;
  if (first_bad) {
    c.evidence = fmt::format("{} fails: {}", first_bad->what, first_bad->value);
    c.explanation = fmt::format("{} of the {} conditions the paper states for {} do not hold.", cs.size() - held, cs.size(), S.controller());
  } else {
    c.evidence = fmt::format("{} conditions checked", cs.size());
    c.explanation = fmt::format("Every condition the paper states for {} holds for these parameters.", S.controller());
  }
  return c;
}

// ---------------------------------------------------------------------------------------
// switching.continuity
CheckResult check_switching(const Setup& S, const View& v) {
  const CheckInfo& info = check_info("switching.continuity");
  const std::string &id = info.id, &title = info.title;
  if (S.arm && !S.has_s) return na(id, title, fmt::format("controller.kind = \"{}\" has no switching functions", S.controller()));
  if (S.arm && !S.fnitsm)
    return na(id, title, fmt::format("{} has no Θ or Ξ branch (its sign(s), where it has one, is a Filippov switch by design)",
                                     S.controller()));
  if (!S.arm && S.sc.approach.law != models::ReachingLaw::Cffop)
    return na(id, title, fmt::format("the {} law has no Ξ branch (its sign(s), where it has one, is a Filippov switch by design)",
                                     models::reaching_law_name(S.sc.approach.law)));
  CheckResult c;
  c.id = id;
  c.title = title;
  // Analytic jumps: both branches evaluated at |x| = ε with the model's own functions.
  double worst = 0.0;
  std::string worst_what;
  json jumps = json::array();
  auto note = [&](const std::string& what, int comp, double inner, double outer) {
    const double j = std::abs(outer - inner);
    jumps.push_back({{"function", what}, {"component", comp}, {"inner", inner}, {"outer", outer}, {"jump", j}});
    if (j > worst) {
      worst = j;
      worst_what = fmt::format("{}[{}]: inner branch {} vs outer {} at |·| = ε", what, comp + 1, g6(inner), g6(outer));
    }
  };
  std::string channel = "tau_c";
  if (!S.arm) {
    const auto& A = S.sc.approach;
    note("Ξ", 0, models::xi(A.eps, A.alpha, A.beta, A.eps, false, A.xi_form), models::xi(A.eps, A.alpha, A.beta, A.eps, true, A.xi_form));
    c.inputs = {{"eps", A.eps}, {"alpha", A.alpha}, {"beta", A.beta}, {"xi_form", models::to_string(A.xi_form)}};
    channel = "s_dot";
  } else {
    const auto& C = S.C;
    for (int i = 0; i < S.n; ++i) {
      note("Θ(e1)", i, models::theta(C.eps1[i], C.omega1, C.sigma1, C.eps1[i], false), models::theta(C.eps1[i], C.omega1, C.sigma1, C.eps1[i], true));
      note("Θ(e2)", i, models::theta(C.eps2[i], C.omega2, C.sigma2, C.eps2[i], false), models::theta(C.eps2[i], C.omega2, C.sigma2, C.eps2[i], true));
      if (S.has_xi)
        note("Ξ(s)", i, models::xi(C.eps4[i], C.alpha4, C.beta3, C.eps4[i], false, C.xi_form),
             models::xi(C.eps4[i], C.alpha4, C.beta3, C.eps4[i], true, C.xi_form));
    }
    c.inputs = {{"xi_form", models::to_string(C.xi_form)},
                {"eps1", vec_json(C.eps1)}, {"eps2", vec_json(C.eps2)}, {"eps4", vec_json(C.eps4)},
                {"beta3", C.beta3}, {"alpha4", C.alpha4}};
  }
  c.inputs["jump_tolerance"] = S.tol["switching.jump"];
  c.inputs["tau_jump_tolerance"] = S.tol["switching.tau_jump"];
  c.details["analytic_jumps"] = jumps;
  // Measured: the jump of tau_c between the left and right limits of every located event.
  const data::Channel* ch = v.get(channel);
  double big = 0.0, big_t = 0.0, xi_big = 0.0, xi_t = 0.0;
  std::string big_kind;
  int big_comp = -1, xi_comp = -1;
  std::size_t xi_rows = 0;
  if (ch) {
    const auto& ev = *v.events;
    for (std::size_t k = 0; k + 1 < v.rows(); ++k) {
      if ((*v.kind)[k] != 1 || (*v.kind)[k + 1] != 2 || (*v.t)[k] != (*v.t)[k + 1]) continue;
      const double t = (*v.t)[k];
      double j = 0.0;
      int jc = 0;
      for (int i = 0; i < ch->width(); ++i) {
        const double d = std::abs(View::at(*ch, k + 1, i) - View::at(*ch, k, i));
        if (d > j) { j = d; jc = i; }
      }
      auto lo = std::lower_bound(ev.begin(), ev.end(), t, [](const data::EventRow& e, double x) { return e.t < x; });
      bool is_xi = false;
      std::string kinds;
      for (auto it = lo; it != ev.end() && it->t == t; ++it) {
        is_xi = is_xi || it->kind == "xi";
        kinds += (kinds.empty() ? "" : "+") + it->kind;
      }
      if (j > big) { big = j; big_t = t; big_kind = kinds; big_comp = jc; }
      if (is_xi) {
        ++xi_rows;
        if (j >= xi_big) { xi_big = j; xi_t = t; xi_comp = jc; }
      }
    }
  }
  const std::string unit = S.arm ? "N m" : "1/s";
  c.details["largest_jump_at_any_event"] = {{"value", big}, {"t", num(big_t)}, {"events", big_kind}, {"component", big_comp + 1}};
  c.details["largest_jump_at_xi_events"] = {{"value", xi_big}, {"t", num(xi_t)}, {"component", xi_comp + 1}, {"xi_events", xi_rows}};
  c.details["channel"] = channel;
  const bool analytic_ok = worst <= S.tol["switching.jump"];
  const bool measured_ok = xi_big <= S.tol["switching.tau_jump"];
  c.measured = q(worst, fmt::format("jump {}; {} {} at Ξ events", g6(worst), channel, g6(xi_big) + " " + unit));
  c.bound = q(S.tol["switching.jump"], fmt::format("≤ {}; ≤ {} {}", g6(S.tol["switching.jump"]), g6(S.tol["switching.tau_jump"]), unit));
  const std::string seen = big > 0 ? fmt::format("largest {} jump at any event {} {} at t = {} ({}, component {})", channel, g6(big), unit,
                                                 g6(big_t), big_kind, big_comp + 1)
                                   : fmt::format("no {} jump at any located event", channel);
  if (analytic_ok && measured_ok) {
    c.status = Status::Pass;
    c.evidence = xi_rows ? fmt::format("{} Ξ events, {} jump at most {} {}; {}", xi_rows, channel, g6(xi_big), unit, seen)
                         : "no Ξ event in this run; " + seen;
    c.explanation = "Θ and Ξ take the same value on both branches at |·| = ε, and no located Ξ switch moved the command.";
  } else {
    c.status = Status::Fail;
    // The analytic jump is a property of the law as written, whatever the run did: say so, so
    // that a run with no Ξ event does not look like the cause.
    c.evidence = !analytic_ok
                     ? worst_what +
                           (xi_rows ? fmt::format("; {} jumps by {} {} at t = {} (component {})", channel, g6(xi_big), unit, g6(xi_t), xi_comp + 1)
                                    : "; a property of the law as configured (xi_form), not of this run, which had no Ξ event")
                     : fmt::format("{} jumps by {} {} at a Ξ event at t = {}", channel, g6(xi_big), unit, g6(xi_t));
    c.explanation = !analytic_ok
                        ? "The law as configured is discontinuous at |s| = ε (the printed Ξ, MODEL.md §6), so the paper's 'continuous' claim "
                          "does not hold for it. The jump is the printed law's, evaluated at |·| = ε from its parameters: it fails "
                          "whether or not this run crossed |s| = ε (controller.xi_form = \"continuous\" is the law without it)."
                        : "The command jumps at located Ξ switches although the functions are continuous.";
  }
  return c;
}

Eta lyapunov_eta(const Setup& S, const View& v) {
  Eta e;
  const data::Channel *V = v.get("V1"), *Vd = v.get("V1_dot");
  if (!V || !Vd) return e;
  for (std::size_t k = 0; k < v.rows(); ++k) {
    const double f = View::at(*Vd, k) + S.kappa * std::pow(std::max(0.0, View::at(*V, k)), S.lambda);
    ++e.rows;
    if (!(f <= 0)) ++e.violated;  // NaN counts as a violation
    if (std::isnan(f)) {
      if (e.eta != INFINITY) e.t = (*v.t)[k];
      e.eta = INFINITY;
    } else if (f > e.eta) {
      e.eta = f;
      e.t = (*v.t)[k];
    }
  }
  return e;
}

double theorem1_time(const Setup& S, double V1_0, double theta) {
  if (!S.has_aso || !(S.kappa > 0)) return NAN;
  return std::pow(V1_0, 1 - S.lambda) / (theta * S.kappa * (1 - S.lambda));
}

CheckResult check_lyapunov(const Setup& S, const View& v, const Eta& e) {
  const CheckInfo& info = check_info("lyapunov.inequality");
  const std::string &id = info.id, &title = info.title;
  if (!S.has_aso)
    return na(id, title, fmt::format("Theorem 1 is stated for the ASO controller (eq 49); {} has no ζ, k1 or K2", S.controller()));
  if (!e.rows) return na(id, title, "the run has no V1 / V1_dot rows");
  if (!(S.kappa > 0)) return na(id, title, "κ = 2^λ min(min K2, min k1) = 0: Theorem 1 gives no bound (a zero entry of K2 or k1)");
  CheckResult c;
  c.id = id;
  c.title = title;
  c.inputs = {{"kappa", S.kappa}, {"lambda", S.lambda}, {"eta_accepted", S.tol["lyapunov.eta"]},
              {"kappa_formula", "min(2^λ min K2, 2^λ min k1), λ = (α1 + 1)/2 (eq 36)"}};
  const double frac = static_cast<double>(e.violated) / static_cast<double>(e.rows);
  c.details = {{"eta", e.eta}, {"t_eta", e.t}, {"rows", e.rows}, {"rows_violated", e.violated}, {"fraction_violated", frac},
               {"note", "the supremum is taken over the output rows and event limits; V̇1 is the exact right-hand side"}};
  c.measured = q(e.eta, "η = " + g6(e.eta));
  c.bound = q(S.tol["lyapunov.eta"], "≤ " + g6(S.tol["lyapunov.eta"]));
  c.evidence = fmt::format("sup(V̇1 + κV1^λ) = {} at t = {}; violated on {:.1f} % of {} rows", g6(e.eta), sec(e.t), 100 * frac, e.rows);
  if (e.eta <= S.tol["lyapunov.eta"]) {
    c.status = Status::Pass;
    c.explanation = "V̇1 + κV1^λ stays at or below the accepted η at every recorded point, as Theorem 1 claims.";
  } else {
    c.status = Status::Fail;
    c.explanation = "V̇1 exceeds −κV1^λ (with κ, λ of eq 36), so only the practical form V̇1 ≤ −κV1^λ + η with η > 0 holds on this run.";
  }
  return c;
}

CheckResult check_theorem1(const Setup& S, const View& located, const Eta& e, const Sim* practical, double band_p,
                           json& plot) {
  const CheckInfo& info = check_info("reaching.theorem1");
  const std::string &id = info.id, &title = info.title;
  if (!S.has_aso)
    return na(id, title, fmt::format("Theorem 1 is stated for the ASO controller (eq 49); {} has no ζ, k1 or K2", S.controller()));
  const data::Channel* V = located.get("V1");
  if (!V || !located.rows() || !e.rows) return na(id, title, "the run has no V1 rows");
  if (!(S.kappa > 0)) return na(id, title, "κ = 2^λ min(min K2, min k1) = 0: eq 36 gives no bound (a zero entry of K2 or k1)");
  CheckResult c;
  c.id = id;
  c.title = title;
  const double V0 = View::at(*V, 0), lam = S.lambda, kap = S.kappa, theta = S.tol["reaching.theta"];
  const double band = S.tol["reaching.band"];
  const double T36 = theorem1_time(S, V0), Tp = theorem1_time(S, V0, theta);
  const auto t_band = settled_after(located, "threshold_V1", 0, V0 <= band);
  c.inputs = {{"V1_0", V0}, {"kappa", kap}, {"lambda", lam}, {"band", band}, {"theta", theta}, {"eta", e.eta}};
  c.details = {{"bound_eq36", T36}, {"t_band", t_band ? json(*t_band) : json(nullptr)}, {"practical_band", num(band_p)},
               {"bound_practical", Tp}, {"floor_half_zeta0_sq", 0.5 * S.C.zeta0 * S.C.zeta0}};
  plot["theorem1"] = {{"t0", located.t0}, {"V1_0", V0}, {"kappa", kap}, {"lambda", lam}, {"eta", num(e.eta)},
                      {"theta", theta}, {"band", band}, {"practical_band", num(band_p)}};
  const double span_end = located.t_end;
  if (e.eta <= S.tol["lyapunov.eta"]) {
    c.measured = q(t_band ? *t_band : NAN, t_band ? "V1 ≤ band from " + sec(*t_band) : "band not reached");
    c.bound = q(T36, "T ≤ " + sec(T36) + " (eq 36)");
    if (t_band && *t_band - located.t0 <= T36) {
      c.status = Status::Pass;
      c.evidence = fmt::format("V1(0) = {}; V1 stays ≤ {} from t = {} (ratio to the bound {:.3g})", g6(V0), g6(band), sec(*t_band), (*t_band - located.t0) / T36);
      c.explanation = "V̇1 ≤ −κV1^λ holds on this run (η at most lyapunov.eta), so eq 36 applies, and V1 entered the band within its bound.";
    } else if (!t_band && span_end < located.t0 + T36) {
      c.status = Status::NA;
      c.evidence = fmt::format("run ends at {} before the bound {}", sec(span_end), sec(T36));
      c.explanation = "V1 has not entered the band by the end of the run, which is shorter than the bound: nothing can be concluded.";
    } else {
      c.status = Status::Fail;
      c.evidence = t_band ? fmt::format("V1 ≤ {} only from t = {} > bound {}", g6(band), sec(*t_band), sec(T36))
                          : fmt::format("V1 ends at {} > band {}", g6(View::at(*V, located.rows() - 1)), g6(band));
      c.explanation = "V1 did not enter the band within the time eq 36 guarantees.";
    }
    return c;
  }
  // eta > 0: eq 36 does not apply; the practical bound (MODEL.md §11).
  std::optional<double> tp;
  std::string prac_status = "not run";
  if (practical) {
    prac_status = solver::to_string(practical->run.summary.status);
    if (practical->ok()) {
      const View pv = make_view(practical->run);
      const data::Channel* pV = pv.get("V1");
      tp = settled_after(pv, "threshold_V1", 0, pV && View::at(*pV, 0) <= band_p);
    }
  }
  c.details["t_practical"] = tp ? json(*tp) : json(nullptr);
  c.details["practical_run"] = prac_status;
  c.measured = q(tp ? *tp : NAN, tp ? fmt::format("V1 ≤ {} from {}", g6(band_p), sec(*tp)) : "practical band not reached");
  c.bound = q(Tp, fmt::format("T ≤ {} (θ = {}); eq 36: {}", sec(Tp), g6(theta), sec(T36)));
  const std::string banded = t_band ? fmt::format("; V1 ≤ {} from {}", g6(band), sec(*t_band)) : fmt::format("; V1 never stays ≤ {}", g6(band));
  if (tp && *tp - located.t0 <= Tp) {
    c.status = Status::Warn;
    c.evidence = fmt::format("η = {} > 0: V1^λ ≤ η/((1−θ)κ) ⇔ V1 ≤ {} reached at {} (ratio {:.3g}){}", g6(e.eta), g6(band_p), sec(*tp),
                             (*tp - located.t0) / Tp, banded);
    c.explanation = "V̇1 ≤ −κV1^λ fails (η > 0), so the printed bound eq 36 does not apply; the practical bound for η > 0 holds.";
  } else if (!tp && (!practical || !practical->ok())) {
    c.status = Status::NA;
    c.evidence = "the run locating the practical band " + prac_status;
    c.explanation = "The practical band could not be located, so the bound could not be checked.";
  } else if (!tp && span_end < located.t0 + Tp) {
    c.status = Status::NA;
    c.evidence = fmt::format("practical band {} not reached by the end {} < bound {}", g6(band_p), sec(span_end), sec(Tp));
    c.explanation = "The run is shorter than the practical bound and V1 has not settled in its band: nothing can be concluded.";
  } else {
    c.status = Status::Fail;
    c.evidence = tp ? fmt::format("η = {}: V1 ≤ {} only from {} > bound {}", g6(e.eta), g6(band_p), sec(*tp), sec(Tp))
                    : fmt::format("η = {}: V1 never stays ≤ {}", g6(e.eta), g6(band_p));
    c.explanation = "V1 did not reach the practical band within the practical bound.";
  }
  return c;
}

// ---------------------------------------------------------------------------------------
// tracking.settling
CheckResult check_settling(const Setup& S, const View& v, json& plot, Report::Findings* found) {
  const CheckInfo& info = check_info("tracking.settling");
  const std::string &id = info.id, &title = info.title;
  if (!S.arm) return na(id, title, "the approach-law system has no joint errors (see approach.theorem2)");
  CheckResult c;
  c.id = id;
  c.title = title;
  const double e1tol = S.tol["tracking.e1"], stol = S.tol["tracking.s"];
  const double span = v.t_end - v.t0;
  const double hold = std::min(S.tol["tracking.hold"], 0.1 * span);
  c.inputs = {{"e1_tol", e1tol}, {"s_tol", stol}, {"hold", hold}};
  json per = json::array();
  bool all = true;
  double worst = v.t0;
  std::string bad;
  json pe1 = json::array(), ps = json::array();
  bool missing = false;
  auto one = [&](const std::string& sig, int i, double level, json& plot_list) {
    const data::Channel* ch = v.get(sig);
    if (!ch || !v.rows()) { missing = true; return; }
    const bool in0 = std::abs(View::at(*ch, 0, i)) <= level;
    const auto t = settled_after(v, "threshold_" + sig, i, in0);
    const bool ok = t && v.t_end - *t >= hold;
    per.push_back({{"signal", sig}, {"joint", i + 1}, {"level", level}, {"settled_at", t ? json(*t) : json(nullptr)}, {"holds", ok}});
    if (found) (sig == "e1" ? found->settled_e1 : found->settled_s).push_back(t ? *t : std::numeric_limits<double>::infinity());
    plot_list.push_back(t ? json(*t) : json(nullptr));
    if (t) worst = std::max(worst, *t);
    if (!ok && bad.empty())
      bad = t ? fmt::format("|{}_{}| ≤ {} only from {} (held {} < {})", sig, i + 1, g6(level), sec(*t), sec(v.t_end - *t), sec(hold))
              : fmt::format("|{}_{}| = {} > {} at the end (t = {})", sig, i + 1, g6(std::abs(View::at(*ch, v.rows() - 1, i))), g6(level), sec(v.t_end));
    all = all && ok;
  };
  for (int i = 0; i < S.n; ++i) one("e1", i, e1tol, pe1);
  if (S.has_s)
    for (int i = 0; i < S.n; ++i) one("s", i, stol, ps);
  if (missing) {
    if (found) found->settled_e1.clear(), found->settled_s.clear();
    return na(id, title, "the located run has no rows of e1 or s");
  }
  c.details["levels"] = per;
  plot["e1_tol"] = json::array();
  for (int i = 0; i < S.n; ++i) plot["e1_tol"].push_back(e1tol);
  plot["settling"] = {{"e1", pe1}, {"s", ps}};
  if (S.has_s) {
    plot["s_tol"] = json::array();
    for (int i = 0; i < S.n; ++i) plot["s_tol"].push_back(stol);
  }
  c.measured = q(all ? worst : NAN, all ? "settled by " + sec(worst) : "not settled");
  c.bound = q(v.t_end - hold, fmt::format("by {} (held ≥ {})", sec(v.t_end - hold), sec(hold)));
  if (all) {
    c.status = Status::Pass;
    std::string list;
    for (const auto& p : per) list += fmt::format("{}{}_{} {}", list.empty() ? "" : ", ", p["signal"].get<std::string>(), p["joint"].get<int>(), sec(p["settled_at"].get<double>()));
    c.evidence = list;
    c.explanation = fmt::format("Every joint's |e1|{} stays inside its band from the located crossing time on.", S.has_s ? " and |s|" : "");
  } else {
    c.status = Status::Fail;
    c.evidence = bad;
    c.explanation = "At least one error does not settle into its band and stay there long enough before the end of the run.";
  }
  return c;
}

// ---------------------------------------------------------------------------------------
// approach.theorem2
CheckResult check_theorem2(const Setup& S, const Sim* reach, double band) {
  const CheckInfo& info = check_info("approach.theorem2");
  const std::string &id = info.id, &title = info.title;
  if (S.arm) return na(id, title, "applies to approach-law scenarios (plant.model = \"approach_law\")");
  CheckResult c;
  c.id = id;
  c.title = title;
  const auto& A = S.sc.approach;
  if (!models::has_exact_reaching_time(A))
    return na(id, title, fmt::format("the {} law has no closed-form reaching time", models::reaching_law_name(A.law)));
  if (A.disturbance != models::ApproachDisturbance::None)
    return na(id, title, "the exact reaching time holds for Δ = 0; this scenario has a disturbance");
  if (!(std::abs(A.s0) > band))
    return na(id, title, fmt::format("|s(0)| = {} is already inside the band {}: there is no reaching time to measure", g6(std::abs(A.s0)), g6(band)));
  const double T = models::approach_reaching_time(A);
  const double rel = S.tol["approach.rel"];
  c.inputs = {{"law", models::reaching_law_name(A.law)}, {"s0", A.s0}, {"rho1", A.rho1}, {"rho2", A.rho2}, {"eps", A.eps}, {"alpha", A.alpha}, {"beta", A.beta},
              {"u_max", A.u_max}, {"band", band}, {"rel", rel}};
  c.bound = q(T, "T = " + fmt::format("{:.12g}", T) + " s (exact)");
  if (!reach || !reach->ok() || reach->run.summary.status != solver::Status::Terminated) {
    c.status = Status::Fail;
    c.measured = q(NAN, "band not reached");
    c.evidence = reach ? fmt::format("the run stopped with {} at t = {}{}", solver::to_string(reach->run.summary.status),
                                     sec(reach->run.summary.t_end), reach->run.summary.message.empty() ? "" : ": " + reach->run.summary.message)
                       : "no run";
    c.explanation = "The simulation did not reach the band |s| = δ, so no reaching time was measured.";
    return c;
  }
  const double t_band = reach->run.summary.t_end - reach->run.scenario.solver.t0;
  const double tail = models::law_travel_time(A, band, 0.0);
  const double Ts = t_band + tail;
  const double err = std::abs(Ts - T) / T;
  c.details = {{"t_band", t_band}, {"tail", tail}, {"T_simulated", Ts}, {"T_exact", T}, {"relative_error", err},
               {"note", "the band |s| = δ is located by a root; the exact tail of the nominal law below δ is added (MODEL.md §11)"}};
  c.measured = q(Ts, fmt::format("{:.12g} s (rel. error {:.2g})", Ts, err));
  c.evidence = fmt::format("|s| = {} located at {:.12g} s, + exact tail {} s", g6(band), t_band, g6(tail));
  if (err <= rel) {
    c.status = Status::Pass;
    c.explanation = fmt::format("The simulated reaching time matches the exact quadrature to {:.2g} relative (tolerance {}).", err, g6(rel));
  } else {
    c.status = Status::Fail;
    c.explanation = fmt::format("The simulated reaching time misses the exact quadrature by {:.2g} relative, more than {} allows.", err, g6(rel));
  }
  return c;
}

// ---------------------------------------------------------------------------------------
// aso.activity
CheckResult check_aso(const Setup& S, const View& v, json& plot) {
  const CheckInfo& info = check_info("aso.activity");
  const std::string &id = info.id, &title = info.title;
  if (!S.has_aso) return na(id, title, fmt::format("{} has no saturation compensator (ASO)", S.controller()));
  const data::Channel* z = v.get("zeta");
  if (!z || !v.rows()) return na(id, title, "the run has no ζ rows");
  CheckResult c;
  c.id = id;
  c.title = title;
  const auto& C = S.C;
  double z0 = 0;
  for (int i = 0; i < S.n; ++i) z0 += View::at(*z, 0, i) * View::at(*z, 0, i);
  z0 = std::sqrt(z0);
  std::optional<double> freeze = z0 <= C.zeta0 ? std::optional<double>(v.t0) : std::nullopt;
  for (const auto& e : *v.events)
    if (!freeze && e.kind == "aso_ball" && e.direction < 0) freeze = e.t;
  plot["zeta0"] = C.zeta0;
  plot["aso_freeze_time"] = freeze ? json(*freeze) : json(nullptr);
  json per = json::array();
  double after_max = 0, total_max = 0, deepest = 0, deep_t = 0;
  int after_joint = -1, deep_joint = -1;
  double quad_err = 0;
  const double span = v.t_end - v.t0;
  for (int i = 0; i < S.n; ++i) {
    const auto iv = saturation_intervals(v, i, S.sc.plant.tau_max[i]);
    double total = 0, after = 0;
    for (const auto& [a, b] : iv) {
      total += b - a;
      if (freeze) after += std::max(0.0, b - std::max(a, *freeze));
    }
    const double quad = i < static_cast<int>(v.metrics->saturated_fraction.size()) ? v.metrics->saturated_fraction[i] * span : NAN;
    quad_err = std::max(quad_err, std::abs(quad - total));
    per.push_back({{"joint", i + 1}, {"saturated_time", total}, {"saturated_after_freeze", after}, {"intervals", iv.size()},
                   {"saturated_time_quadrature", num(quad)}});
    if (after > after_max) { after_max = after; after_joint = i; }
    total_max = std::max(total_max, total);
  }
  for (int i = 0; i < S.n; ++i) {
    const auto dd = deepest_saturation(v, i, S.sc.plant.tau_max[i]);
    if (dd.depth > deepest) { deepest = dd.depth; deep_t = dd.t; deep_joint = i; }
  }
  c.inputs = {{"zeta0", C.zeta0}, {"zeta_init_norm", z0}, {"sat_after_freeze_accepted", S.tol["aso.sat_after_freeze"]}};
  c.details = {{"active_interval", {v.t0, freeze ? *freeze : v.t_end}},
               {"frozen_from", freeze ? json(*freeze) : json(nullptr)},
               {"joints", per},
               {"deepest_saturation", deepest}, {"deepest_at", num(deep_t)}, {"deepest_joint", deep_joint + 1},
               {"event_vs_quadrature_saturated_time", quad_err},
               {"note", "saturated intervals come from the located sat_upper/sat_lower events; the quadrature T_sat agrees to event_vs_quadrature_saturated_time"}};
  c.measured = q(after_max, freeze ? fmt::format("froze at {}; saturated {} after", sec(*freeze), sec(after_max)) : "never froze");
  c.bound = q(S.tol["aso.sat_after_freeze"], "saturated ≤ " + sec(S.tol["aso.sat_after_freeze"]) + " after freezing");
  const std::string depth = deepest > 0 ? fmt::format("; deepest saturation {} N m above τ_max (joint {}, t = {})", g6(deepest), deep_joint + 1, sec(deep_t))
                                        : "; the actuator never saturated";
  if (after_max <= S.tol["aso.sat_after_freeze"]) {
    c.status = Status::Pass;
    c.evidence = (freeze ? fmt::format("active on [{}, {}], frozen after", g6(v.t0), sec(*freeze)) : fmt::format("active on the whole run [{}, {}]", g6(v.t0), sec(v.t_end))) + depth;
    c.explanation = freeze ? "The compensator froze only after the actuator had left saturation." : "The compensator never froze, so it acted during all saturation.";
  } else {
    c.status = Status::Fail;
    c.evidence = fmt::format("froze at t = {}; joint {} stayed saturated {} afterwards", sec(*freeze), after_joint + 1, sec(after_max)) + depth;
    c.explanation = "The compensator froze in its ζ0 ball while the actuator was still saturated, so it compensated nothing during that saturation.";
  }
  return c;
}

// ---------------------------------------------------------------------------------------
// nn.health
CheckResult check_nn(const Setup& S, const View& v) {
  const CheckInfo& info = check_info("nn.health");
  const std::string &id = info.id, &title = info.title;
  if (!S.has_nn) return na(id, title, fmt::format("{} has no network", S.controller()));
  const data::Channel *b = v.get("b_hat"), *phi = v.get("Phi"), *Fd = v.get("F_d"), *Fh = v.get("F_hat");
  if (!b || !phi || !v.rows()) return na(id, title, "the run has no b_hat / Phi rows");
  CheckResult c;
  c.id = id;
  c.title = title;
  const double pmin = S.tol["nn.phi_min"], W = S.tol["nn.window"], rmax = S.tol["nn.rel_rms"];
  c.inputs = {{"phi_min", pmin}, {"window", W}, {"rel_rms_max", rmax}};
  double bmin = std::numeric_limits<double>::infinity(), bmin_t = 0;
  for (std::size_t k = 0; k < v.rows(); ++k)
    for (int x = 0; x < b->width(); ++x)
      if (View::at(*b, k, x) < bmin) { bmin = View::at(*b, k, x); bmin_t = (*v.t)[k]; }
  auto maxphi = [&](std::size_t k) {
    double m = 0;
    for (int x = 0; x < phi->width(); ++x) m = std::max(m, View::at(*phi, k, x));
    return m;
  };
  // The time from which max Phi stays below the threshold.
  std::optional<double> dead;
  for (std::size_t k = v.rows(); k-- > 0;) {
    if (maxphi(k) >= pmin) break;
    dead = (*v.t)[k];
  }
  json windows = json::array();
  double last_rel = NAN;
  if (Fd && Fh) {
    const double t0 = v.t0;
    double num2 = 0, den2 = 0, w0 = t0;
    auto flush = [&](double w1) {
      if (den2 > 0 || num2 > 0) {
        last_rel = den2 > 0 ? std::sqrt(num2 / den2) : INFINITY;
        windows.push_back({{"from", w0}, {"to", w1}, {"relative_rms_error", num(last_rel)}});
      }
      num2 = den2 = 0;
    };
    for (std::size_t k = 0; k < v.rows(); ++k) {
      if ((*v.kind)[k] != 0) continue;
      const double t = (*v.t)[k];
      if (t >= w0 + W) {  // close the window; skip empty ones in one jump
        flush(w0 + W);
        w0 = t0 + std::floor((t - t0) / W) * W;
        if (!(t < w0 + W) || !(w0 <= t)) w0 = t;
      }
      for (int i = 0; i < Fd->width(); ++i) {
        const double d = View::at(*Fh, k, i) - View::at(*Fd, k, i);
        num2 += d * d;
        den2 += View::at(*Fd, k, i) * View::at(*Fd, k, i);
      }
    }
    flush(v.t_end);
  }
  c.details = {{"min_width", bmin}, {"min_width_at", bmin_t}, {"max_phi_at_end", maxphi(v.rows() - 1)},
               {"phi_below_threshold_from", dead ? json(*dead) : json(nullptr)}, {"windows", windows},
               {"note", "windows use the uniform output rows; error = RMS(F̂ − F_d) / RMS(F_d) over both joints"}};
  c.measured = q(dead ? *dead : NAN, dead ? "Φ < " + g6(pmin) + " from " + sec(*dead) : fmt::format("alive; last-window error {}", g6(last_rel)));
  c.bound = q(rmax, fmt::format("max Φ ≥ {}; error ≤ {}", g6(pmin), g6(rmax)));
  c.evidence = fmt::format("min b̂ = {} at {}; max Φ at the end {}; relative RMS error of F̂ in the last window {}", g6(bmin), sec(bmin_t),
                           g6(maxphi(v.rows() - 1)), g6(last_rel));
  if (dead) {
    c.status = Status::Fail;
    c.explanation = fmt::format("The widths collapsed and every hidden output stayed below {} from t = {} on, so the network estimates nothing after that.", g6(pmin), sec(*dead));
  } else if (!(last_rel <= rmax)) {
    c.status = Status::Warn;
    c.explanation = "The network is alive, but its estimate of F_d in the last window is no better than the accepted error.";
  } else {
    c.status = Status::Pass;
    c.explanation = "The network stays alive and its estimate tracks the true lumped uncertainty F_d within the accepted error.";
  }
  return c;
}

// ---------------------------------------------------------------------------------------
// chattering
CheckResult check_chattering(const Setup& S, const View& v, double output_dt, Report::Findings* found) {
  const CheckInfo& info = check_info("chattering");
  const std::string &id = info.id, &title = info.title;
  const std::string name = S.arm ? "tau_m" : "s_dot";
  const data::Channel* u = v.get(name);
  if (!u || !v.rows()) return na(id, title, "the run has no " + name + " rows");
  if (!(output_dt > 0)) return na(id, title, "the run has no uniform output rows (solver.output_rate = 0)");
  const double fs = 1.0 / output_dt, fc = S.tol["chattering.f_hz"];
  if (fc >= 0.5 * fs)
    return na(id, title, fmt::format("chattering.f_hz = {} Hz is not below the Nyquist frequency {} Hz of the output rows", g6(fc), g6(0.5 * fs)));
  CheckResult c;
  c.id = id;
  c.title = title;
  const double span = v.t_end - v.t0;
  json per = json::array();
  double worst = 0;
  int worst_i = 0;
  for (int i = 0; i < u->width(); ++i) {
    double tv = 0;
    for (std::size_t k = 0; k + 1 < v.rows(); ++k) tv += std::abs(View::at(*u, k + 1, i) - View::at(*u, k, i));
    std::vector<double> x;
    for (std::size_t k = 0; k < v.rows(); ++k)
      if ((*v.kind)[k] == 0 || (*v.kind)[k] == 3) x.push_back(View::at(*u, k, i));
    double hf = NAN;
    if (x.size() >= 16) {
      if (x.size() % 2) x.pop_back();
      double mean = 0;
      for (double y : x) mean += y;
      mean /= static_cast<double>(x.size());
      // Mean removed, Hann window: the run is not periodic, and the leakage of its ends
      // would otherwise read as high-frequency power.
      const double N1 = static_cast<double>(x.size() - 1);
      for (std::size_t k = 0; k < x.size(); ++k) x[k] = (x[k] - mean) * 0.5 * (1.0 - std::cos(2.0 * M_PI * static_cast<double>(k) / N1));
      Eigen::FFT<double> fft;
      std::vector<std::complex<double>> X;
      fft.fwd(X, x);
      double total = 0, high = 0;
      const std::size_t N = x.size();
      for (std::size_t k = 1; k <= N / 2; ++k) {
        const double p = std::norm(X[k]) * (k == N / 2 ? 1.0 : 2.0);
        total += p;
        if (static_cast<double>(k) * fs / static_cast<double>(N) > fc) high += p;
      }
      hf = total > 0 ? high / total : 0.0;
    }
    per.push_back({{"component", i + 1}, {"total_variation_per_second", span > 0 ? tv / span : 0.0}, {"hf_power_fraction", num(hf)}});
    if (found) found->hf_fraction.push_back(std::isfinite(hf) ? hf : NAN);
    if (hf > worst || std::isnan(hf)) { worst = hf; worst_i = i; }
  }
  c.inputs = {{"signal", name}, {"f_hz", fc}, {"hf_max", S.tol["chattering.hf_max"]}, {"sample_rate_hz", fs}};
  c.details = {{"components", per}, {"note", "total variation over every recorded row (a lower bound of the true variation); spectrum of the uniform rows, mean removed, Hann window"}};
  c.measured = q(worst, fmt::format("{} of the power above {} Hz", g6(worst), g6(fc)));
  c.bound = q(S.tol["chattering.hf_max"], "≤ " + g6(S.tol["chattering.hf_max"]));
  std::string tvs;
  for (const auto& p : per) tvs += fmt::format("{}TV/s[{}] = {}", tvs.empty() ? "" : ", ", p["component"].get<int>(), g6(p["total_variation_per_second"].get<double>()));
  c.evidence = fmt::format("component {}: {:.3g} % of the {} power above {} Hz; {}", worst_i + 1, 100 * worst, name, g6(fc), tvs);
  if (std::isnan(worst)) {
    c.status = Status::NA;
    c.explanation = "Too few uniform output rows for a spectrum.";
  } else if (worst <= S.tol["chattering.hf_max"]) {
    c.status = Status::Pass;
    c.explanation = fmt::format("Almost all of the input's power lies below {} Hz: no chattering at the recorded resolution.", g6(fc));
  } else {
    c.status = Status::Fail;
    c.explanation = fmt::format("More of the input's power lies above {} Hz than accepted: the input chatters.", g6(fc));
  }
  return c;
}

// ---------------------------------------------------------------------------------------
// saturation
CheckResult check_saturation(const Setup& S, const View& v) {
  const CheckInfo& info = check_info("saturation");
  const std::string &id = info.id, &title = info.title;
  if (!S.arm) return na(id, title, "the approach-law scenario has no actuator limit per joint");
  CheckResult c;
  c.id = id;
  c.title = title;
  const double maxf = S.tol["saturation.max_fraction"];
  c.inputs = {{"max_fraction", maxf}, {"tau_max", vec_json(S.sc.plant.tau_max)}};
  json per = json::array();
  double worst = 0;
  int wj = 0;
  for (int i = 0; i < S.n; ++i) {
    const double f = i < static_cast<int>(v.metrics->saturated_fraction.size()) ? v.metrics->saturated_fraction[i] : NAN;
    const auto dd = deepest_saturation(v, i, S.sc.plant.tau_max[i]);
    per.push_back({{"joint", i + 1}, {"fraction", num(f)}, {"deepest", dd.depth}, {"deepest_at", dd.t}});
    if (std::isnan(f)) return na(id, title, fmt::format("the run has no saturated-time metric for joint {}", i + 1));
    if (f > worst) { worst = f; wj = i; }
  }
  c.details = {{"joints", per}, {"note", "fractions from the error-controlled quadrature T_sat; depth max(|τ_c| − τ_max) over the recorded rows"}};
  c.measured = q(worst, fmt::format("{:.4g} % (joint {})", 100 * worst, wj + 1));
  c.bound = q(maxf, fmt::format("≤ {:.4g} %", 100 * maxf));
  std::string ev;
  for (const auto& p : per)
    ev += fmt::format("{}joint {}: {:.4g} % saturated, deepest {} N m above τ_max at {}", ev.empty() ? "" : "; ", p["joint"].get<int>(),
                      100 * p["fraction"].get<double>(), g6(p["deepest"].get<double>()), sec(p["deepest_at"].get<double>()));
  c.evidence = ev;
  if (worst <= maxf) {
    c.status = Status::Pass;
    c.explanation = "Every joint stays within the accepted fraction of time in saturation.";
  } else {
    c.status = Status::Fail;
    c.explanation = "At least one joint saturates for longer than the accepted fraction of the run.";
  }
  return c;
}

// ---------------------------------------------------------------------------------------
// Metric and trajectory differences between two runs.
namespace {
struct Diff {
  double e_max = 0, e_t = NAN, part_t = NAN, metric_rel = 0;
  std::string metric_worst;
  json metrics = json::array();
};
// Metrics are compared relative to max(|reference|, floor): values at the integrator's
// absolute accuracy (10 atol over the span) carry no relative information. With share > 0,
// also against `share` of the metric's largest joint value: a joint whose metric is tiny
// beside the others' (ITAE 1.9e-6 beside 0.05) is judged by its absolute difference on that
// scale, not by a relative one that a round-off-sized change makes large.
Diff compare(const Setup& S, const View& a, const View& ref, double part, double share = 0.0) {
  Diff d;
  const double floor = 10.0 * S.sc.solver.atol * std::max(1.0, ref.t_end - ref.t0);
  const std::string name = S.arm ? "e1" : "s";
  const data::Channel *ca = a.get(name), *cb = ref.get(name);
  if (ca && cb) {
    for (const auto& [i, j] : common_rows(a, ref)) {
      for (int c = 0; c < ca->width(); ++c) {
        const double x = std::abs(View::at(*ca, i, c) - View::at(*cb, j, c));
        if (x > d.e_max || std::isnan(x)) { d.e_max = x; d.e_t = (*a.t)[i]; }
        if (std::isnan(d.part_t) && !(x <= part)) d.part_t = (*a.t)[i];
      }
    }
  }
  auto add = [&](const char* m, const std::vector<double>& x, const std::vector<double>& y) {
    double largest = 0;
    for (double v : y) largest = std::max(largest, std::abs(v));
    for (std::size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
      const double scale = std::max({std::abs(y[i]), floor, share * largest});
      const double rel = std::abs(x[i] - y[i]) / scale;
      d.metrics.push_back({{"metric", m}, {"component", i + 1}, {"value", num(x[i])}, {"reference", num(y[i])}, {"scale", num(scale)},
                           {"relative_difference", num(rel)}});
      if (rel > d.metric_rel || std::isnan(rel)) { d.metric_rel = rel; d.metric_worst = fmt::format("{}[{}]", m, i + 1); }
    }
  };
  add("IAE", a.metrics->iae, ref.metrics->iae);
  add("ITAE", a.metrics->itae, ref.metrics->itae);
  add("ISV_tau_m", a.metrics->isv_m, ref.metrics->isv_m);
  add("ISV_tau_c", a.metrics->isv_c, ref.metrics->isv_c);
  return d;
}
}  // namespace

CheckResult check_self_convergence(const Setup& S, const View& v, const Sim* tight) {
  const CheckInfo& info = check_info("numerics.self_convergence");
  const std::string &id = info.id, &title = info.title;
  if (!tight) return na(id, title, "no rerun");
  CheckResult c;
  c.id = id;
  c.title = title;
  const auto& o = tight->run.scenario.solver;
  const double digits = S.tol["numerics.digits"], fail_rel = S.tol["numerics.fail_rel"];
  const double conv = 0.5 * std::pow(10.0, -digits);
  c.inputs = {{"rerun_mode", solver::to_string(o.mode)}, {"rerun_rtol", o.rtol}, {"rerun_atol", o.atol}, {"rerun_step", o.step},
              {"digits", digits}, {"fail_rel", fail_rel}};
  if (solver::undecided(tight->run.summary.status)) {
    c.status = Status::NA;
    c.measured = q(NAN, "rerun undecided");
    c.evidence = fmt::format("the rerun was stopped by the wall clock at t = {}: {}", sec(tight->run.summary.t_end),
                             tight->run.summary.message);
    c.explanation = "The rerun at tighter tolerances was stopped by the wall-clock safety net (numerics.rerun_wall), so no "
                    "verdict is given: one would depend on the machine's speed.";
    return c;
  }
  if (!tight->ok()) {
    c.status = Status::Fail;
    c.measured = q(NAN, "rerun failed");
    c.evidence = fmt::format("the rerun stopped with {} at t = {}: {}", solver::to_string(tight->run.summary.status), sec(tight->run.summary.t_end),
                             tight->run.summary.message);
    c.explanation = "The rerun at tighter tolerances failed, so the run's accuracy is unknown.";
    return c;
  }
  const View tv = make_view(tight->run);
  const Diff d = compare(S, v, tv, INFINITY);
  c.details = {{"max_abs_difference", d.e_max}, {"at", num(d.e_t)}, {"metrics", d.metrics},
               {"note", "metrics are compared relative to max(|value|, 10 atol (t_end − t0))"}};
  c.measured = q(d.metric_rel, fmt::format("{:.2g} ({})", d.metric_rel, d.metric_worst));
  c.bound = q(conv, fmt::format("≤ {:.2g} ({} digits)", conv, static_cast<int>(digits)));
  c.evidence = fmt::format("largest metric difference {:.3g} relative ({}); largest |Δ{}| {} at t = {}", d.metric_rel, d.metric_worst,
                           S.arm ? "e1" : "s", g6(d.e_max), sec(d.e_t));
  if (d.metric_rel <= conv) {
    c.status = Status::Pass;
    c.explanation = fmt::format("Every metric agrees with the tighter rerun to the {} significant digits the report prints.", static_cast<int>(digits));
  } else if (d.metric_rel <= fail_rel) {
    c.status = Status::Warn;
    c.explanation = fmt::format("The metrics agree with the tighter rerun only to {:.2g} relative: fewer digits than the report prints are converged.", d.metric_rel);
  } else {
    c.status = Status::Fail;
    c.explanation = fmt::format("The metrics change by {:.2g} relative under tighter tolerances: the run is not converged.", d.metric_rel);
  }
  return c;
}

// The scenario in sampled-data mode at period h, with room for a chattering law's branch
// changes at every sample (up to 20 per sample: its switches and the limits they cross).
data::Scenario sampled_at(data::Scenario s, double h) {
  s.solver.mode = solver::Mode::Sampled;
  s.solver.step = h;
  s.solver.max_events = std::max<long>(s.solver.max_events, static_cast<long>(20.0 * (s.solver.t_final - s.solver.t0) / h));
  return s;
}

// The h -> 0 limit of the sampled-data runs at h, h/2, h/4 per metric: Richardson for first
// order (a zero-order hold errs by O(h)), L = 2 X(h/4) - X(h/2), with the last difference
// |X(h/4) - X(h/2)| as its error estimate.
namespace {
struct Limit {
  double value = NAN, error = NAN;
};
std::vector<Limit> sampled_limit(const std::vector<double>& x2, const std::vector<double>& x3) {
  std::vector<Limit> out;
  for (std::size_t i = 0; i < std::min(x2.size(), x3.size()); ++i) out.push_back({2.0 * x3[i] - x2[i], std::abs(x3[i] - x2[i])});
  return out;
}
}  // namespace

CheckResult check_gap(const Setup& S, const View& v, const data::Scenario& sc, const Sim* rk4, const Sim* sampled,
                      const Sim* half, const Sim* quarter) {
  const CheckInfo& info = check_info("numerics.fixed_step_gap");
  const std::string &id = info.id, &title = info.title;
  if (sc.solver.mode != solver::Mode::Continuous)
    return na(id, title, fmt::format("the run is in {} mode; the gap is measured from a continuous run", solver::to_string(sc.solver.mode)));
  if (!rk4) return na(id, title, "no comparison run");
  for (const Sim* r : {rk4, sampled, half, quarter})
    if (r && solver::undecided(r->run.summary.status))
      return na(id, title, fmt::format("the {} run was stopped by the wall-clock safety net (numerics.rerun_wall): undecided, since "
                                        "a verdict would depend on the machine's speed", r->purpose));
  CheckResult c;
  c.id = id;
  c.title = title;
  const double rel = S.tol["gap.rel"], part = S.tol["gap.part"];
  c.inputs = {{"step", S.tol["gap.step"]}, {"rel", rel}, {"part", part}};
  bool ok = true;
  double worst = 0;
  std::string ev, worst_what;
  for (const Sim* s : {rk4, sampled}) {
    if (!s) continue;
    const std::string mode = solver::to_string(s->run.scenario.solver.mode);
    if (!s->ok()) {
      ok = false;
      c.details[mode] = {{"status", solver::to_string(s->run.summary.status)}, {"message", s->run.summary.message}};
      ev += fmt::format("{}{} failed at t = {} ({})", ev.empty() ? "" : "; ", mode, sec(s->run.summary.t_end), solver::to_string(s->run.summary.status));
      worst = INFINITY;
      worst_what = mode + " failed";
      continue;
    }
    const Diff d = compare(S, make_view(s->run), v, part, S.tol["gap.floor"]);
    c.details[mode] = {{"status", solver::to_string(s->run.summary.status)}, {"max_abs_difference", d.e_max}, {"at", num(d.e_t)},
                       {"parts_at", num(d.part_t)}, {"metrics", d.metrics}};
    ev += fmt::format("{}{}: {} off by {:.3g} rel., {}", ev.empty() ? "" : "; ", mode, d.metric_worst, d.metric_rel,
                      std::isnan(d.part_t) ? fmt::format("never parts by more than {}", g6(part))
                                           : fmt::format("parts (|Δ{}| > {}) at {}", S.arm ? "e1" : "s", g6(part), sec(d.part_t)));
    if (!(d.metric_rel <= worst)) { worst = d.metric_rel; worst_what = mode + " " + d.metric_worst; }
    ok = ok && d.metric_rel <= rel;
  }
  c.measured = q(worst, fmt::format("{:.3g} ({})", worst, worst_what));
  c.bound = q(rel, "≤ " + g6(rel));
  c.evidence = ev + fmt::format(" (each metric relative to the larger of its value and {:g} of its largest joint's)", S.tol["gap.floor"]);
  c.status = ok ? Status::Pass : Status::Fail;
  c.explanation = ok ? "The 1 ms runs reproduce every metric of the accurate run within the accepted relative difference."
                     : "A 1 ms run differs from the accurate run by more than the accepted relative difference: results at the paper's fixed step are not trustworthy to that level.";
  if (ok || !half || !quarter) return c;
  // Before the 1 ms run is blamed: does the continuous run agree with the h -> 0 limit of the
  // sampled-data loop? If not, the continuous run is the outlier (issue 12).
  if (!half->ok() || !quarter->ok()) {
    c.details["sampled_limit"] = {{"status", "a sampled-data run at h/2 or h/4 failed"}};
    return c;
  }
  const data::Metrics& a = half->run.metrics;
  const data::Metrics& b = quarter->run.metrics;
  const data::Metrics& m = *v.metrics;
  const double floor = 10.0 * sc.solver.atol * std::max(1.0, v.t_end - v.t0);
  json rows = json::array();
  double dev = 0;  // the continuous run's largest deviation from the limit, in units of its estimate
  std::string dev_what;
  auto add = [&](const char* name, const std::vector<double>& x2, const std::vector<double>& x3, const std::vector<double>& cont) {
    const auto L = sampled_limit(x2, x3);
    for (std::size_t i = 0; i < std::min(L.size(), cont.size()); ++i) {
      const double scale = std::max(std::abs(L[i].value), floor);
      // Outside three times the estimate (and the round-off floor) counts as a disagreement.
      const double allowed = 3.0 * L[i].error + 1e-6 * scale;
      const double d = std::abs(cont[i] - L[i].value);
      rows.push_back({{"metric", name}, {"component", i + 1}, {"continuous", num(cont[i])}, {"limit", num(L[i].value)},
                      {"estimate", num(L[i].error)}, {"h/2", num(x2[i])}, {"h/4", num(x3[i])}});
      if (d / allowed > dev) { dev = d / allowed; dev_what = fmt::format("{}[{}]: continuous {} against the limit {} ± {}", name, i + 1, g6(cont[i]), g6(L[i].value), g6(3.0 * L[i].error)); }
    }
  };
  add("IAE", a.iae, b.iae, m.iae);
  add("ITAE", a.itae, b.itae, m.itae);
  add("ISV_tau_m", a.isv_m, b.isv_m, m.isv_m);
  add("ISV_tau_c", a.isv_c, b.isv_c, m.isv_c);
  c.details["sampled_limit"] = {{"steps", {S.tol["gap.step"], S.tol["gap.step"] / 2, S.tol["gap.step"] / 4}}, {"metrics", rows},
                                {"note", "Richardson for first order: limit = 2 X(h/4) - X(h/2), estimate |X(h/4) - X(h/2)|"}};
  if (dev > 1.0) {
    c.evidence += "; the continuous run is the outlier: " + dev_what;
    c.explanation = "The continuous run disagrees with the h → 0 limit of the sampled-data runs (h, h/2, h/4) by more than three times "
                    "that limit's error estimate: the accurate run itself is suspect here, so the gap says nothing about the 1 ms settings.";
  } else {
    c.evidence += "; the continuous run agrees with the sampled-data h → 0 limit";
    c.explanation += " The continuous run agrees with the h → 0 limit of the sampled-data runs, so the gap is the 1 ms setting's.";
  }
  return c;
}

// numerics.trusted: what the solver itself found wrong with a run that reached its end.
CheckResult check_trusted(const Setup& S, const data::RunResult& run) {
  const CheckInfo& info = check_info("numerics.trusted");
  const std::string &id = info.id, &title = info.title;
  CheckResult c;
  c.id = id;
  c.title = title;
  const auto& sus = run.summary.suspicions;
  json list = json::array();
  for (const auto& x : sus) list.push_back({{"kind", x.kind}, {"count", x.count}, {"t_first", x.t_first}, {"detail", x.detail}});
  c.details = {{"suspicions", list}, {"sliding_entries", run.summary.stats.sliding_entries},
               {"arrivals", run.summary.stats.arrivals}, {"side_cycles", run.summary.stats.side_cycles}};
  c.measured = q(static_cast<double>(sus.size()), sus.empty() ? "none" : fmt::format("{} kind{}", sus.size(), sus.size() == 1 ? "" : "s"));
  c.bound = q(0.0, "none");
  if (sus.empty()) {
    c.status = Status::Pass;
    c.evidence = fmt::format("{} sliding entries, {} finite-time arrivals held, every mode change consistent",
                             run.summary.stats.sliding_entries, run.summary.stats.arrivals);
    c.explanation = "The solver found a consistent mode at every event and solved every sliding set it held.";
    return c;
  }
  c.status = Status::Fail;
  c.evidence = run.summary.suspicion_report();
  const std::string first = sus.front().kind;
  c.explanation = first == "sliding_unsolved" ? "A sliding set whose fields point into its surfaces had no consistent weights: the run crossed where it should slide, and its numbers cannot be trusted."
                : first == "side_cycle" ? "The modes found no fixed point at an event and a guard ended the cycle: the run's branch choice there is arbitrary."
                : first == "unlocated_burst" ? "A burst of branch changes without located crossings: the modes followed round-off, not the field."
                : first == "sliding_coupled" ? "Several switches slid at once through a piecewise input that couples their signs: the sliding motion depends on how their chattering correlates, which no continuous model determines; the run assumes independent chattering."
                : first == "rate_by_difference" ? "A surface without an exact rate slid: its weights come from difference quotients, accurate to about 1e-10 relative rather than to the tolerances."
                : "The solver found a reason not to trust the run.";
  return c;
}

}  // namespace settle::verify
